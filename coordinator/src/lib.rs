//! Expert data, training, evaluation, the paper's figures, and weights pushes to a running
//! team.

pub mod cli;
mod coverage_loss;
pub mod dagger;
pub mod dataset;
pub mod eval;
pub mod expert;
pub mod figures;
pub mod inputs;
pub mod paper;
pub mod push;
pub mod soft_labels;
mod split;
pub mod train;

use std::path::{Path, PathBuf};

/// A report or table the coordinator could not write.
#[derive(Debug, thiserror::Error)]
#[error("writing {}", path.display())]
pub struct WriteFileError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

/// Writes `bytes` to `path` atomically ([`support::write_atomically`]).
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), WriteFileError> {
    support::write_atomically(path, bytes).map_err(|e| WriteFileError {
        path: path.to_path_buf(),
        source: e.into(),
    })
}
