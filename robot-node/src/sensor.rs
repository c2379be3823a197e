//! Where a robot's observations come from.
//!
//! A [`Sensor`] is the robot's only view of the world. world-sim's observation service is one
//! ([`crate::ipc::IpcSensor`]); a recorded file is another ([`ReplaySensor`]); a real range
//! sensor and camera would be a third. Whatever the source, what reaches the policy has been
//! checked: defects are repaired with a warning, unusable observations skipped.

use std::io::BufRead;
use std::time::Instant;
use tracking::wire::{ObservationGuard, sanitize_observation};
use tracking::{Observation, RobotId};

/// An observation and when this process received it (the start of its decision latency).
#[derive(Clone, Debug, PartialEq)]
pub struct Sensed {
    pub observation: Observation,
    pub received: Instant,
    /// The weights version the team decides with at this step; 0 for the initial weights.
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

/// Checks an observation from any source: repairs it, or says to skip it.
pub(crate) fn admit(
    guard: &mut ObservationGuard,
    run: u64,
    mut obs: Observation,
    source: &str,
) -> Option<Observation> {
    if let Err(why) = guard.admit(run, obs.robot, obs.step) {
        tracing::warn!(source, "observation skipped: {why}");
        return None;
    }
    for repair in sanitize_observation(&mut obs) {
        tracing::warn!(source, step = obs.step, "observation repaired: {repair}");
    }
    Some(obs)
}

/// Observations of one robot read from JSON lines of [`Observation`]s. Lines of other robots
/// are passed over; malformed lines are skipped with a warning.
pub struct ReplaySensor<R> {
    robot: RobotId,
    lines: std::io::Lines<R>,
    line: usize,
    guard: ObservationGuard,
}

impl<R: BufRead> ReplaySensor<R> {
    pub fn new(robot: RobotId, reader: R) -> ReplaySensor<R> {
        ReplaySensor {
            robot,
            lines: reader.lines(),
            line: 0,
            guard: ObservationGuard::new(0, robot),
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
            if obs.robot != self.robot {
                continue;
            }
            if let Some(observation) = admit(&mut self.guard, 0, obs, "replay") {
                return Ok(Some(Sensed {
                    observation,
                    received: Instant::now(),
                    weights_version: 0,
                }));
            }
        }
        Ok(None)
    }
}

/// Observations from an iterator, for tests and in-process evaluation.
pub struct ScriptedSensor<I> {
    observations: I,
    guard: ObservationGuard,
}

impl<I: Iterator<Item = Observation>> ScriptedSensor<I> {
    pub fn new(robot: RobotId, observations: I) -> ScriptedSensor<I> {
        ScriptedSensor {
            observations,
            guard: ObservationGuard::new(0, robot),
        }
    }
}

impl<I: Iterator<Item = Observation>> Sensor for ScriptedSensor<I> {
    fn next(&mut self) -> Result<Option<Sensed>, SensorError> {
        for obs in self.observations.by_ref() {
            if let Some(observation) = admit(&mut self.guard, 0, obs, "script") {
                return Ok(Some(Sensed {
                    observation,
                    received: Instant::now(),
                    weights_version: 0,
                }));
            }
        }
        Ok(None)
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
    fn replay_skips_bad_lines_other_robots_and_old_steps() {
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
        assert_eq!(steps, vec![(0, 1), (2, 1), (5, 1), (6, 0)]);
    }
}
