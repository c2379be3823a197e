//! Where a robot's observations come from.
//!
//! A [`Sensor`] is the robot's only view of the world. world-sim's observation service is one
//! ([`crate::ipc::IpcSensor`]); a recorded file is another ([`ReplaySensor`]); a real range
//! sensor and camera would be a third. A sensor only delivers: whatever the source, the robot
//! checks what it delivers ([`crate::Robot::run`], with `tracking::observation::validate`),
//! repairing defects with a warning and skipping unusable observations.

use std::io::BufRead;
use std::time::Instant;
use tracking::rollout::NO_VERSION;
use tracking::{Observation, RobotId};

/// An observation and when this process received it (the start of its decision latency).
#[derive(Clone, Debug, PartialEq)]
pub struct Sensed {
    pub observation: Observation,
    pub received: Instant,
    /// The weights version the team decides with at this step; `NO_VERSION` when the source
    /// announces none (the robot keeps its active weights).
    pub weights_version: u32,
}

/// A sensor that can no longer deliver (not a bad reading, which is skipped).
#[derive(Debug, thiserror::Error)]
pub enum SensorError {
    #[error("reading observations: {0}")]
    Io(#[from] std::io::Error),
    #[error("sensor transport: {0}")]
    Transport(String),
}

/// A source of observations for one robot.
pub trait Sensor {
    /// Blocks until the next observation; `None` when the stream has ended (the episode
    /// stopped, the file ended, the simulator is gone).
    fn next(&mut self) -> Result<Option<Sensed>, SensorError>;
}

impl<S: Sensor + ?Sized> Sensor for Box<S> {
    fn next(&mut self) -> Result<Option<Sensed>, SensorError> {
        (**self).next()
    }
}

/// Observations of one robot read from JSON lines of [`Observation`]s. Lines of other robots
/// are passed over; malformed lines are skipped with a warning.
pub struct ReplaySensor<R> {
    robot: RobotId,
    lines: std::io::Lines<R>,
    line: usize,
}

impl<R: BufRead> ReplaySensor<R> {
    pub fn new(robot: RobotId, reader: R) -> ReplaySensor<R> {
        ReplaySensor {
            robot,
            lines: reader.lines(),
            line: 0,
        }
    }
}

impl<R: BufRead> Sensor for ReplaySensor<R> {
    fn next(&mut self) -> Result<Option<Sensed>, SensorError> {
        for line in self.lines.by_ref() {
            let line = line?;
            self.line += 1;
            if line.trim().is_empty() {
                continue;
            }
            let obs: Observation = match serde_json::from_str(&line) {
                Ok(obs) => obs,
                Err(e) => {
                    tracing::warn!(line = self.line, "replay line skipped: {e}");
                    continue;
                }
            };
            if obs.robot == self.robot {
                return Ok(Some(Sensed {
                    observation: obs,
                    received: Instant::now(),
                    weights_version: NO_VERSION,
                }));
            }
        }
        Ok(None)
    }
}

/// Observations from an iterator, for tests and in-process evaluation.
pub struct ScriptedSensor<I> {
    observations: I,
}

impl<I: Iterator<Item = Observation>> ScriptedSensor<I> {
    pub fn new(observations: I) -> ScriptedSensor<I> {
        ScriptedSensor { observations }
    }
}

impl<I: Iterator<Item = Observation>> Sensor for ScriptedSensor<I> {
    fn next(&mut self) -> Result<Option<Sensed>, SensorError> {
        Ok(self.observations.next().map(|observation| Sensed {
            observation,
            received: Instant::now(),
            weights_version: NO_VERSION,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;
    use tracking::{SensedRobot, SensedTarget};

    fn obs(robot: RobotId, step: u64) -> Observation {
        Observation {
            step,
            robot,
            robots: vec![SensedRobot {
                id: 9,
                offset: Vector2::new(3.0, 4.0),
            }],
            targets: vec![SensedTarget {
                id: 1,
                offset: Vector2::new(1.0, 1.0),
                primitives: 1,
            }],
        }
    }

    #[test]
    fn replay_skips_bad_lines_and_other_robots() {
        let mut text = String::new();
        for o in [obs(2, 0), obs(3, 1), obs(2, 2), obs(2, 1), obs(2, 5)] {
            text.push_str(&serde_json::to_string(&o).unwrap());
            text.push('\n');
        }
        text.push_str("{not json\n");
        let mut bad = obs(2, 6);
        bad.targets[0].primitives = 0;
        text.push_str(&serde_json::to_string(&bad).unwrap());
        let mut sensor = ReplaySensor::new(2, std::io::Cursor::new(text));
        let mut steps = Vec::new();
        while let Some(s) = sensor.next().unwrap() {
            steps.push((s.observation.step, s.observation.targets.len()));
        }
        // Old steps and bad masks are the robot's to reject and repair (see robot.rs).
        assert_eq!(steps, vec![(0, 1), (2, 1), (1, 1), (5, 1), (6, 1)]);
    }
}
