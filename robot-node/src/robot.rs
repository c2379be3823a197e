//! One robot's loop: sense, decide (talking to neighbours), act, and measure each step.

use crate::actuator::{Actuator, ActuatorError};
use crate::neighbourhood::Neighbourhood;
use crate::policy::{Decision, Policy, neighbours};
use crate::sensor::log::SensorLogWriter;
use crate::sensor::{Sensed, Sensor, SensorError};
use crate::weights::{PushedWeights, WeightsInbox};
use std::io::Write;
use std::time::Duration;
use tracking::observation::ObservationGuard;
use tracking::rollout::NO_VERSION;
use tracking::{ActionReport, Detections, Observation, Primitive, RobotConfig, RobotId};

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
    /// The sensor log: every reading as received, with the bundles taken after it.
    pub sensor_log: Option<SensorLogWriter>,
}

impl<S: Sensor, A: Actuator> Robot<S, A> {
    /// Runs until the sensor's stream ends. Every reading, whatever the sensor, is admitted
    /// and perceived first: another robot's or an old step's is skipped, defects are
    /// repaired (both with a warning). A failed decision is reported and replaced by staying in place,
    /// so one bad step never stops the robot.
    pub fn run(&mut self) -> Result<RunSummary, RobotError> {
        let mut summary = RunSummary::default();
        let mut guard = ObservationGuard::new(self.id, self.config);
        // A version a push said to switch to at a step, for a team without world-sim.
        let mut scheduled: Option<(u32, u64)> = None;
        // The bundle taken last, until the robot decides with it and hands it to its inbox.
        let mut taken: Option<PushedWeights> = None;
        while let Some(sensed) = self.sensor.next()? {
            let received_as = self.sensor_log.is_some().then(|| sensed.clone());
            let Sensed {
                detections,
                received,
                weights_version,
            } = sensed;
            let Some(obs) = admit(&mut guard, detections) else {
                self.log_sensors(received_as.as_ref(), None);
                continue;
            };
            let obs = &obs;
            self.hood.begin_step(obs.step);
            // A robot joining a running team (respawned) gets the team's current bundle as it
            // subscribes: staged before its first decision, it decides with the team's
            // version at once. Later pushes are taken after the decision, off its path.
            let pushed_early = match summary.steps {
                0 => self.take_pushed_weights(),
                _ => None,
            };
            schedule(
                &mut scheduled,
                pushed_early.as_ref(),
                obs.step,
                self.id,
                Joining::Yes,
            );
            hold(&mut taken, pushed_early.as_ref());
            // The version world-sim (or a replayed log) announces, unless a push scheduled a
            // newer one from this step on: versions only grow, so a live push into a replay
            // switches the team although the log announces the old one.
            let due = scheduled
                .filter(|&(_, at)| obs.step >= at)
                .map_or(NO_VERSION, |(version, _)| version);
            let weights_version = weights_version.max(due);
            if let Err(e) = self.policy.use_weights(weights_version) {
                tracing::warn!(robot = self.id, step = obs.step, "{e}");
            }
            let active = self.policy.weights().active;
            if let (Some(team), Some(inbox)) = (
                taken.take_if(|t| t.version == active),
                self.weights.as_mut(),
            ) {
                inbox.adopted(&team);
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
            let decision_time = received.elapsed();
            // For the decision log, this robot's own clock, read before the action leaves: when
            // its observation arrived and when it had decided, so that decisions of several
            // robots can be laid side by side in time.
            let decided_unix_ns = self.decisions.is_some().then(support::unix_time_ns);
            let received_unix_ns = decided_unix_ns.map(|decided| {
                decided.saturating_sub(u64::try_from(decision_time.as_nanos()).unwrap_or(u64::MAX))
            });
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
                first_contacts_missed: timing.first_contacts_missed,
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
                    "received_unix_ns": received_unix_ns,
                    "decided_unix_ns": decided_unix_ns,
                });
                writeln!(out, "{line}")
                    .and_then(|()| out.flush())
                    .map_err(RobotError::Decisions)?;
            }
            summary.steps += 1;
            let pushed = match pushed_early {
                Some(early) => Some(early),
                None => {
                    let late = self.take_pushed_weights();
                    schedule(
                        &mut scheduled,
                        late.as_ref(),
                        obs.step + 1,
                        self.id,
                        Joining::No,
                    );
                    hold(&mut taken, late.as_ref());
                    late
                }
            };
            self.log_sensors(received_as.as_ref(), pushed.as_ref().map(|(p, _)| p));
        }
        Ok(summary)
    }

    /// Hands newly pushed weights to the policy, which validates and holds them; returns
    /// them, and whether the policy took them.
    fn take_pushed_weights(&mut self) -> Option<(PushedWeights, bool)> {
        let inbox = self.weights.as_mut()?;
        match inbox.poll() {
            // The team's bundle republished for late joiners: this robot already runs it.
            Ok(Some(pushed)) if pushed.version == self.policy.weights().active => {
                tracing::debug!(robot = self.id, version = pushed.version, "already active");
                None
            }
            Ok(Some(pushed)) => {
                let taken = match self.policy.offer_weights(&pushed) {
                    Ok(()) => {
                        tracing::info!(
                            robot = self.id,
                            version = pushed.version,
                            switch_at = pushed.switch_at,
                            "weights validated, waiting for the team's switch"
                        );
                        true
                    }
                    Err(e) => {
                        tracing::warn!(robot = self.id, "{e}");
                        false
                    }
                };
                Some((pushed, taken))
            }
            Ok(None) => None,
            Err(e) => {
                tracing::warn!(robot = self.id, "{e}");
                None
            }
        }
    }

    /// Appends a step to the sensor log, if there is one; a log that cannot be written is
    /// given up with a warning, and the robot goes on deciding.
    fn log_sensors(&mut self, sensed: Option<&Sensed>, pushed: Option<&PushedWeights>) {
        let (Some(log), Some(sensed)) = (self.sensor_log.as_mut(), sensed) else {
            return;
        };
        if let Err(e) = log.write(sensed, pushed) {
            tracing::warn!(robot = self.id, "{e}; no more sensor log");
            self.sensor_log = None;
        }
    }
}

/// Whether a push is taken before the robot's first decision: a robot joining a running
/// team is given the team's bundle, whose switch step has passed by design.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Joining {
    Yes,
    No,
}

/// Schedules the switch a taken push names, for a team without world-sim; `next` is the
/// first step it can still apply to.
fn schedule(
    scheduled: &mut Option<(u32, u64)>,
    pushed: Option<&(PushedWeights, bool)>,
    next: u64,
    robot: RobotId,
    joining: Joining,
) {
    let Some((pushed, true)) = pushed else {
        return;
    };
    let Some(at) = pushed.switch_at else {
        return;
    };
    if at < next && joining == Joining::No {
        tracing::warn!(
            robot,
            version = pushed.version,
            "the push's switch step {at} has passed: switching at step {next}, later than a team that took it in time"
        );
    }
    *scheduled = Some((pushed.version, at));
}

/// Keeps a bundle the policy took, to hand over once the robot decides with it.
fn hold(taken: &mut Option<PushedWeights>, pushed: Option<&(PushedWeights, bool)>) {
    if let Some((pushed, true)) = pushed {
        *taken = Some(pushed.clone());
    }
}

/// The observation `detections` make, if they may be used, with a warning per defect
/// repaired.
fn admit(guard: &mut ObservationGuard, detections: Detections) -> Option<Observation> {
    let (robot, step) = (detections.robot, detections.step);
    match guard.admit(detections) {
        Ok((observation, repairs)) => {
            for repair in repairs {
                tracing::warn!(robot, step, "detections repaired: {repair}");
            }
            Some(observation)
        }
        Err(why) => {
            tracing::warn!(robot, step, "detections skipped: {why}");
            None
        }
    }
}
