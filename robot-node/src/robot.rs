//! One robot's loop: sense, decide (talking to neighbours), act, and measure each step.

use crate::actuator::{Actuator, ActuatorError};
use crate::neighbourhood::Neighbourhood;
use crate::policy::{Decision, Policy, neighbours};
use crate::sensor::{Sensed, Sensor, SensorError};
use crate::weights::WeightsInbox;
use std::io::Write;
use std::time::Duration;
use tracking::observation::ObservationGuard;
use tracking::{ActionReport, Primitive, RobotConfig, RobotId};

/// What ends a robot's loop early.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    #[error(transparent)]
    Sensor(#[from] SensorError),
    #[error(transparent)]
    Actuator(#[from] ActuatorError),
    #[error("writing the decision log: {0}")]
    Decisions(std::io::Error),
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
    /// Its ranges, motion, camera and area.
    pub config: RobotConfig,
    /// Fault injection: an extra delay at the start of every decision.
    pub slow: Option<Duration>,
    /// Pushed weights, if this robot listens for them.
    pub weights: Option<Box<dyn WeightsInbox>>,
    /// A JSON line per decision (step, primitive, weights version, logits), for checking a
    /// policy offline.
    pub decisions: Option<Box<dyn Write>>,
}

impl<S: Sensor, A: Actuator> Robot<S, A> {
    /// Runs until the sensor's stream ends. Every observation, whatever the sensor, is
    /// admitted first: another robot's or an old step's is skipped, defects are repaired
    /// (both with a warning). A failed decision is reported and replaced by staying in place,
    /// so one bad step never stops the robot.
    pub fn run(&mut self) -> Result<RunSummary, RobotError> {
        let mut summary = RunSummary::default();
        let mut guard = ObservationGuard::new(self.id);
        while let Some(mut sensed) = self.sensor.next()? {
            if !admit(&mut guard, &mut sensed) {
                continue;
            }
            let obs = &sensed.observation;
            self.hood.begin_step(obs.step);
            if let Err(e) = self.policy.use_weights(sensed.weights_version) {
                tracing::warn!(robot = self.id, step = obs.step, "{e}");
            }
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
            let weights = self.policy.weights();
            let decision_time = sensed.received.elapsed();
            let report = ActionReport {
                step: obs.step,
                robot: self.id,
                primitive: decision.primitive,
                decision: decision_time,
                compute: decision_time.saturating_sub(timing.wait + timing.send),
                wait: timing.wait,
                weights_version: decision.weights_version,
                staged_version: weights.staged,
                rejected_version: weights.rejected,
                neighbours: neighbours(obs, self.config.communication_range).len() as u32,
                missed: timing.missed,
                sent: timing.sent,
            };
            self.actuator.act(&report)?;
            if let Some(out) = self.decisions.as_mut() {
                let line = serde_json::json!({
                    "step": obs.step,
                    "robot": self.id,
                    "primitive": decision.primitive.index(),
                    "weights_version": decision.weights_version,
                    "logits": decision.logits,
                });
                writeln!(out, "{line}")
                    .and_then(|()| out.flush())
                    .map_err(RobotError::Decisions)?;
            }
            summary.steps += 1;
            if let Some(kind) = self.policy.message_kind() {
                let peers: Vec<RobotId> = obs.robots.iter().map(|r| r.id).collect();
                if let Err(e) = self.hood.prepare(&peers, kind) {
                    tracing::warn!(robot = self.id, "could not prepare links: {e}");
                }
            }
            self.take_pushed_weights();
        }
        Ok(summary)
    }

    /// Hands newly pushed weights to the policy, which validates and holds them.
    fn take_pushed_weights(&mut self) {
        let Some(inbox) = self.weights.as_mut() else {
            return;
        };
        match inbox.poll() {
            Ok(Some(pushed)) => match self.policy.offer_weights(&pushed) {
                Ok(()) => tracing::info!(
                    robot = self.id,
                    version = pushed.version,
                    "weights validated, waiting for the team's switch"
                ),
                Err(e) => tracing::warn!(robot = self.id, "{e}"),
            },
            Ok(None) => {}
            Err(e) => tracing::warn!(robot = self.id, "{e}"),
        }
    }
}

/// Whether `sensed` may be used; repairs it in place, with a warning per defect.
fn admit(guard: &mut ObservationGuard, sensed: &mut Sensed) -> bool {
    let obs = &mut sensed.observation;
    match guard.admit(obs) {
        Ok(repairs) => {
            for repair in repairs {
                tracing::warn!(
                    robot = obs.robot,
                    step = obs.step,
                    "observation repaired: {repair}"
                );
            }
            true
        }
        Err(why) => {
            tracing::warn!(
                robot = obs.robot,
                step = obs.step,
                "observation skipped: {why}"
            );
            false
        }
    }
}
