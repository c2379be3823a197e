//! Where a robot's readings come from.
//!
//! A [`Sensor`] is the robot's only view of the world: it delivers [`Detections`], what
//! hardware reports (the robot's pose, the robots and targets it detects). world-sim's
//! observation service is one sensor ([`crate::ipc::IpcSensor`]); a sensor log is another
//! ([`ReplaySensor`], the format of [`log`]); a real range sensor, camera and localization
//! would be a third. A sensor only delivers: whatever the source, the robot checks and
//! perceives what it delivers ([`crate::Robot::run`], with `tracking::observation::validate`),
//! repairing defects with a warning and skipping unusable readings.

pub mod log;

use crate::weights::{PushedWeights, WeightsInbox, WeightsInboxError};
use log::SensorLogLine;
use std::cell::RefCell;
use std::collections::VecDeque;
use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::Instant;
use tracking::{Detections, Reading, RobotId};

/// A robot's reading of one step and when this process received it (the start of its
/// decision latency).
#[derive(Clone, Debug, PartialEq)]
pub struct Sensed {
    pub reading: Reading,
    pub received: Instant,
}

impl Sensed {
    /// `detections` received now, with no weights version announced.
    pub fn now(detections: Detections) -> Sensed {
        Sensed::at(
            Reading {
                detections,
                ..Reading::default()
            },
            Instant::now(),
        )
    }

    /// `reading`, received at `received`.
    pub fn at(reading: Reading, received: Instant) -> Sensed {
        Sensed { reading, received }
    }
}

/// A sensor that can no longer deliver (not a bad reading, which is skipped).
#[derive(Debug, thiserror::Error)]
pub enum SensorError {
    #[error("reading {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("sensor transport: {0}")]
    Transport(#[from] wire::WireError),
    /// The process was asked to stop (SIGINT, SIGTERM): the robot ends, and the process
    /// exits 128 + `signal`, as the project's exit-code rule says.
    #[error("stopped by signal {signal}")]
    Stopped { signal: i32 },
}

/// A source of readings for one robot.
pub trait Sensor {
    /// Blocks until the next reading; `None` when the stream has ended (the episode
    /// stopped, the file ended, the simulator is gone).
    fn next(&mut self) -> Result<Option<Sensed>, SensorError>;
}

impl<S: Sensor + ?Sized> Sensor for Box<S> {
    fn next(&mut self) -> Result<Option<Sensed>, SensorError> {
        (**self).next()
    }
}

/// One robot's readings played back from a sensor log ([`log`]): each line's detections,
/// the weights version it announced, and the bundles pushed then, handed to the robot
/// through [`ReplaySensor::pushed_weights`]. Malformed lines, other robots' lines and
/// bundles that cannot be read are skipped with a warning naming the file and line.
pub struct ReplaySensor<R> {
    robot: RobotId,
    path: PathBuf,
    lines: std::io::Lines<R>,
    line: usize,
    other_robots: usize,
    pushed: Rc<RefCell<VecDeque<PushedWeights>>>,
}

impl<R: BufRead> ReplaySensor<R> {
    /// Robot `robot`'s readings in `reader`, the log at `path` (which names it in warnings
    /// and locates its bundles).
    pub fn new(robot: RobotId, path: &Path, reader: R) -> ReplaySensor<R> {
        ReplaySensor {
            robot,
            path: path.to_owned(),
            lines: reader.lines(),
            line: 0,
            other_robots: 0,
            pushed: Rc::default(),
        }
    }

    /// The inbox of the bundles the log says were pushed, each delivered after the step it
    /// was taken at, as when it was recorded.
    pub fn pushed_weights(&self) -> ReplayedWeights {
        ReplayedWeights(Rc::clone(&self.pushed))
    }

    /// The bundle a line names, read from beside the log.
    fn load_push(&self, push: &log::LoggedPush) -> Option<PushedWeights> {
        if Path::new(&push.bundle).file_name() != Some(std::ffi::OsStr::new(&push.bundle)) {
            tracing::warn!(
                "{}:{}: pushed bundle {} skipped: not a file name beside the log",
                self.path.display(),
                self.line,
                push.bundle
            );
            return None;
        }
        let at = self.path.with_file_name(&push.bundle);
        let bytes = match std::fs::read(&at) {
            Ok(bytes) => bytes,
            Err(e) => {
                tracing::warn!(
                    "{}:{}: pushed bundle {} skipped: {e}",
                    self.path.display(),
                    self.line,
                    at.display()
                );
                return None;
            }
        };
        let signature = match push.signature.as_deref().map(decode_signature) {
            Some(Some(signature)) => Some(signature),
            Some(None) => {
                tracing::warn!(
                    "{}:{}: the signature is not 128 hex digits: bundle taken unsigned",
                    self.path.display(),
                    self.line
                );
                None
            }
            None => None,
        };
        Some(PushedWeights {
            version: push.version,
            bytes,
            signature,
            switch_at: push.switch_at,
        })
    }
}

fn decode_signature(text: &str) -> Option<[u8; 64]> {
    let mut out = [0u8; 64];
    hex::decode_to_slice(text, &mut out).ok().map(|()| out)
}

impl<R: BufRead> Sensor for ReplaySensor<R> {
    fn next(&mut self) -> Result<Option<Sensed>, SensorError> {
        while let Some(line) = self.lines.next() {
            let line = line.map_err(|source| SensorError::Io {
                path: self.path.clone(),
                source,
            })?;
            self.line += 1;
            if line.trim().is_empty() {
                continue;
            }
            let logged: SensorLogLine = match serde_json::from_str(&line) {
                Ok(logged) => logged,
                Err(e) => {
                    tracing::warn!("{}:{}: line skipped: {e}", self.path.display(), self.line);
                    continue;
                }
            };
            let robot = logged.reading.detections.robot;
            if robot != self.robot {
                if self.other_robots == 0 {
                    tracing::warn!(
                        "{}:{}: a line of robot {}, this is robot {}: skipped (and any more)",
                        self.path.display(),
                        self.line,
                        robot,
                        self.robot
                    );
                }
                self.other_robots += 1;
                continue;
            }
            if let Some(pushed) = logged.pushed.as_ref().and_then(|p| self.load_push(p)) {
                self.pushed.borrow_mut().push_back(pushed);
            }
            return Ok(Some(Sensed::at(logged.reading, Instant::now())));
        }
        Ok(None)
    }
}

/// The bundles a sensor log says were pushed, in order ([`ReplaySensor::pushed_weights`]).
pub struct ReplayedWeights(Rc<RefCell<VecDeque<PushedWeights>>>);

impl WeightsInbox for ReplayedWeights {
    fn poll(&mut self) -> Result<Option<PushedWeights>, WeightsInboxError> {
        Ok(self.0.borrow_mut().pop_front())
    }
}

/// Readings from an iterator, for tests and in-process evaluation.
pub struct ScriptedSensor<I> {
    readings: I,
}

impl<I: Iterator<Item = Detections>> ScriptedSensor<I> {
    pub fn new(readings: I) -> ScriptedSensor<I> {
        ScriptedSensor { readings }
    }
}

impl<I: Iterator<Item = Detections>> Sensor for ScriptedSensor<I> {
    fn next(&mut self) -> Result<Option<Sensed>, SensorError> {
        Ok(self.readings.next().map(Sensed::now))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;
    use tracking::{DetectedTarget, SensedRobot};

    fn reading(robot: RobotId, step: u64) -> Detections {
        Detections {
            step,
            robot,
            pose: Vector2::new(10.0, 20.0),
            robots: vec![SensedRobot {
                id: 9,
                offset: Vector2::new(3.0, 4.0),
            }],
            targets: vec![DetectedTarget {
                id: 1,
                offset: Vector2::new(1.0, 1.0),
            }],
        }
    }

    #[test]
    fn replay_skips_bad_lines_and_other_robots() {
        let mut text = String::new();
        for d in [
            reading(2, 0),
            reading(3, 1),
            reading(2, 2),
            reading(2, 1),
            reading(2, 5),
        ] {
            text.push_str(&serde_json::to_string(&d).unwrap());
            text.push('\n');
        }
        text.push_str("{not json\n");
        text.push_str(r#"{"step": 6, "robot": 2, "pose": [1, 2], "robots": [], "targets": [], "weights_version": 4}"#);
        let path = Path::new("robot-2.jsonl");
        let mut sensor = ReplaySensor::new(2, path, std::io::Cursor::new(text));
        let mut steps = Vec::new();
        while let Some(s) = sensor.next().unwrap() {
            steps.push((s.reading.detections.step, s.reading.weights_version));
        }
        // Old steps are the robot's to reject (see robot.rs); a version is replayed as told.
        assert_eq!(steps, vec![(0, 0), (2, 0), (1, 0), (5, 0), (6, 4)]);
        assert_eq!(sensor.other_robots, 1);
    }
}
