//! Record files: writing an episode and reading it back, as JSON lines or as MCAP, and the
//! JSON Schemas of both ([`schemas`]).
//!
//! The JSON-lines record ([`crate::StepRecord`], one object per line) is what
//! `world-sim serve` writes ([`JsonLines`]); [`RecordLines`] is its one reader, strict or
//! lenient ([`Leniency`]). MCAP ([`mcap_file`]) is the same steps split into one channel per
//! message kind, for robotics tools. [`read`] tells the two apart by the file's first bytes,
//! so every reader of a record accepts both.

mod json_lines;
pub mod mcap_file;

pub use json_lines::{JsonLines, Leniency, RecordLines, parse_json_lines};
pub use mcap_file::{CHANNELS, ChannelSpec, McapRecord, McapWriteError, write_mcap};

use crate::{StepRecord, schema};
use std::path::Path;

/// The name of a JSON-lines line's schema.
pub const LINE_SCHEMA_NAME: &str = "tracking.StepRecord";

/// A schema document: the file name of its copy in `episode/schemas/`, and the schema.
pub struct Document {
    pub file_name: String,
    pub schema: schemars::Schema,
}

/// Every schema of the record: `record.schema.json` for a JSON-lines line, then one per
/// JSON channel of an MCAP record, named after its topic (`/step`: `step.schema.json`).
pub fn schemas() -> Vec<Document> {
    let line = Document {
        file_name: "record.schema.json".to_owned(),
        schema: schema::of::<StepRecord>(LINE_SCHEMA_NAME),
    };
    let channels = CHANNELS
        .iter()
        .map(|c| (c.topic, c.schema()))
        .chain(crate::view::json_channels());
    std::iter::once(line)
        .chain(channels.map(|(topic, schema)| Document {
            file_name: format!("{}.schema.json", topic.trim_start_matches('/')),
            schema,
        }))
        .collect()
}

/// A record file that could not be read or trusted, naming the file (and the line or step).
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error("cannot read record {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("record {path} line {line}: {message}")]
    Line {
        path: String,
        line: usize,
        message: String,
    },
    #[error("record {path}: {message}")]
    Mcap { path: String, message: String },
    #[error("cannot write {path}: {message}")]
    Write { path: String, message: String },
}

/// Whether a record file name asks for MCAP (it ends in `.mcap`, any case).
pub fn is_mcap_path(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
}

/// Reads the steps of the record at `path`, JSON lines (strictly, see [`Leniency::Strict`])
/// or MCAP.
pub fn read(path: &Path) -> Result<Vec<StepRecord>, RecordingError> {
    use std::io::{BufRead, Read};
    let shown = path.display().to_string();
    let read_error = |source| RecordingError::Read {
        path: shown.clone(),
        source,
    };
    let file = std::fs::File::open(path).map_err(read_error)?;
    let mut reader = std::io::BufReader::new(file);
    if reader
        .fill_buf()
        .map_err(read_error)?
        .starts_with(mcap::MAGIC)
    {
        let mut bytes = Vec::new();
        reader.read_to_end(&mut bytes).map_err(read_error)?;
        return mcap_file::read_mcap(&bytes, &shown);
    }
    RecordLines::new(reader, shown, Leniency::Strict).collect()
}
