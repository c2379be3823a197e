//! Sensor logs: each robot's readings as it received them, a line per step, like a rosbag of
//! one robot's sensors. `robot-node --record-sensors FILE` writes one; `robot-node --replay
//! FILE` (and `launch --replay-sensors DIR`) plays it back.
//!
//! A line is a [`Detections`] object (`step`, `robot`, `pose`, `robots`, `targets`) with two
//! optional fields: `weights_version`, the version the team was told to decide with at that
//! step, and `pushed`, a bundle pushed to the robot and taken after that step's decision,
//! whose bytes are a file beside the log (`<log stem>.weights-<version>.bundle`). The schema
//! is in `docs/sensors.md`.

use crate::weights::PushedWeights;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use tracking::Reading;

/// One line of a sensor log: the reading as received (its weights version absent when none
/// was announced), and a push taken after it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorLogLine {
    #[serde(flatten)]
    pub reading: Reading,
    /// A bundle taken after this step's decision.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pushed: Option<LoggedPush>,
}

/// A pushed bundle, as a sensor log refers to it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LoggedPush {
    pub version: u32,
    /// The bundle's file, relative to the log's directory.
    pub bundle: String,
    /// The team key's signature of the bundle, as hex, if it was signed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub signature: Option<String>,
    /// The step the push said the team switches at, if it named one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub switch_at: Option<u64>,
}

/// A sensor log that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("writing the sensor log {}: {source}", path.display())]
pub struct SensorLogError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

/// Writes a robot's sensor log, a whole line at a time, so that a reader never sees half a
/// line and a robot killed mid-run loses only the step it was on.
pub struct SensorLogWriter {
    path: PathBuf,
    file: std::fs::File,
}

impl SensorLogWriter {
    /// Opens the log at `path`, created if missing, to append to it.
    pub fn create(path: &Path) -> Result<SensorLogWriter, SensorLogError> {
        let error = |source| SensorLogError {
            path: path.to_owned(),
            source,
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(error)?;
        }
        // Appended to: a respawned robot goes on with the log it started.
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(error)?;
        Ok(SensorLogWriter {
            path: path.to_owned(),
            file,
        })
    }

    /// Appends `reading` (as received), and `pushed` if a bundle was taken after it (its
    /// bytes go to their own file first).
    pub fn write(
        &mut self,
        reading: Reading,
        pushed: Option<&PushedWeights>,
    ) -> Result<(), SensorLogError> {
        let error = |source| SensorLogError {
            path: self.path.clone(),
            source,
        };
        let pushed = match pushed {
            Some(p) => {
                let bundle = bundle_file_name(&self.path, p.version);
                let at = self.path.with_file_name(&bundle);
                support::write_atomically(&at, &p.bytes).map_err(|e| SensorLogError {
                    path: at.clone(),
                    source: e.into(),
                })?;
                Some(LoggedPush {
                    version: p.version,
                    bundle,
                    signature: p.signature.map(hex::encode),
                    switch_at: p.switch_at,
                })
            }
            None => None,
        };
        let line = SensorLogLine { reading, pushed };
        let mut text = serde_json::to_string(&line).expect("a sensor log line serializes");
        text.push('\n');
        self.file.write_all(text.as_bytes()).map_err(error)
    }
}

/// How many lines of `path` are readings of robot `robot`: what a replay checks before it
/// starts (0 is a log it cannot play).
pub fn valid_lines(path: &Path, robot: tracking::RobotId) -> std::io::Result<usize> {
    let file = std::io::BufReader::new(std::fs::File::open(path)?);
    let mut valid = 0;
    for line in std::io::BufRead::lines(file) {
        let line = line?;
        if serde_json::from_str::<SensorLogLine>(&line)
            .is_ok_and(|l| l.reading.detections.robot == robot)
        {
            valid += 1;
        }
    }
    Ok(valid)
}

/// The name of the file beside the log `log` holding version `version`'s bundle.
fn bundle_file_name(log: &Path, version: u32) -> String {
    let stem = log
        .file_stem()
        .map_or_else(|| "sensors".into(), |s| s.to_string_lossy().into_owned());
    format!("{stem}.weights-{version}.bundle")
}
