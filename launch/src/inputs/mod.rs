//! The inputs layer: what the user asked, as flags ([`LaunchArgs`]) and a launch file
//! ([`launch_file`]), merged once into the plan ([`TeamConfig`]) by [`plan`]. Only this layer
//! knows flags and files; the layers below read the plan.

mod flags;
mod hosts;
pub mod launch_file;
mod merge;

use crate::plan::{ConfigError, TeamConfig};
use launch_file::{LaunchFile, LaunchFileError};

pub use flags::LaunchArgs;
pub use merge::merge;

/// What the user asked that cannot be launched.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    #[error(transparent)]
    File(#[from] LaunchFileError),
    #[error(transparent)]
    Plan(#[from] ConfigError),
}

/// The plan of `args`: flags over the launch file (if `--file`) over the defaults, checked
/// (bundles, addresses, keys) before any process starts.
pub fn plan(args: &LaunchArgs) -> Result<TeamConfig, InputError> {
    let file = match &args.file {
        Some(path) => LaunchFile::load(path)?,
        None => LaunchFile::default(),
    };
    let config = merge(args, file)?;
    config.check()?;
    Ok(config)
}

/// The flags of a `launch` command line, for tests.
#[cfg(test)]
pub(crate) fn flags(line: &[&str]) -> LaunchArgs {
    use clap::Parser;
    #[derive(Parser)]
    struct Flags {
        #[command(flatten)]
        launch: LaunchArgs,
    }
    Flags::parse_from(std::iter::once("launch").chain(line.iter().copied())).launch
}

/// The plan of a `launch` command line without a launch file, for tests.
#[cfg(test)]
pub(crate) fn team(line: &[&str]) -> TeamConfig {
    merge(&flags(line), LaunchFile::default()).expect("a valid command line")
}
