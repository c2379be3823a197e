//! One robot's loop: sense, decide (talking to neighbours), act, and measure each step.

use crate::actuator::{ActionReport, Actuator, ActuatorError};
use crate::neighbourhood::Neighbourhood;
use crate::policy::{Decision, Policy, neighbours};
use crate::sensor::{Sensor, SensorError};
use std::time::Duration;
use tracking::{Primitive, RobotId};

/// What ends a robot's loop early.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    #[error(transparent)]
    Sensor(#[from] SensorError),
    #[error(transparent)]
    Actuator(#[from] ActuatorError),
}

/// How a robot's episode went.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RunSummary {
    pub steps: u64,
    /// Steps where the policy failed and the robot stayed in place.
    pub policy_errors: u64,
}

/// A robot: a sensor, a policy talking through a neighbourhood, and an actuator.
pub struct Robot<S, A> {
    pub id: RobotId,
    pub sensor: S,
    pub actuator: A,
    pub policy: Box<dyn Policy>,
    pub hood: Neighbourhood,
    /// The range within which other robots are neighbours.
    pub communication_range: f32,
    /// Fault injection: an extra delay at the start of every decision.
    pub slow: Option<Duration>,
}

impl<S: Sensor, A: Actuator> Robot<S, A> {
    /// Runs until the sensor's stream ends. A failed decision is reported and replaced by
    /// staying in place, so one bad step never stops the robot.
    pub fn run(&mut self) -> Result<RunSummary, RobotError> {
        let mut summary = RunSummary::default();
        while let Some(sensed) = self.sensor.next()? {
            let obs = &sensed.observation;
            self.hood.begin_step(obs.step);
            if let Some(delay) = self.slow {
                std::thread::sleep(delay);
            }
            let decision = match self.policy.decide(obs, &mut self.hood) {
                Ok(d) => d,
                Err(e) => {
                    tracing::warn!(robot = self.id, step = obs.step, "staying in place: {e}");
                    summary.policy_errors += 1;
                    Decision::of(Primitive::Stay)
                }
            };
            let timing = self.hood.timing();
            let decision_time = sensed.received.elapsed();
            let report = ActionReport {
                step: obs.step,
                robot: self.id,
                primitive: decision.primitive,
                decision: decision_time,
                compute: decision_time.saturating_sub(timing.wait + timing.send),
                wait: timing.wait,
                weights_version: decision.weights_version,
                neighbours: neighbours(obs, self.communication_range).len() as u32,
                missed: timing.missed,
            };
            self.actuator.act(&report)?;
            summary.steps += 1;
            let peers: Vec<RobotId> = obs.robots.iter().map(|r| r.id).collect();
            if let Err(e) = self.hood.prepare(&peers) {
                tracing::warn!(robot = self.id, "could not prepare links: {e}");
            }
        }
        Ok(summary)
    }
}
