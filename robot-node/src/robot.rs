//! One robot's loop: sense, decide (talking to neighbours), act, and measure each step.

use crate::actuator::{Actuator, ActuatorError};
use crate::decision_log::DecisionLog;
use crate::neighbourhood::Neighbourhood;
use crate::policy::{Decision, Policy, neighbours};
use crate::safety::{SafetyStage, StepFacts};
use crate::sensor::log::SensorLogWriter;
use crate::sensor::{Sensor, SensorError};
use crate::weights::{PushedWeights, WeightsInbox};
use std::time::{Duration, Instant};
use tracking::observation::ObservationGuard;
use tracking::rollout::WeightsSchedule;
use tracking::{
    ActionReport, Detections, Observation, Primitive, Reading, RobotConfig, RobotId, Rules,
    SafetyCounts,
};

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
    /// The choices the safety layer replaced, by rule.
    pub safety: SafetyCounts,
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
    /// What stands between the policy's choice and the actuator.
    pub safety: SafetyStage,
    /// Fault injection: an extra delay at the start of every decision.
    pub slow: Option<Duration>,
    /// Pushed weights, if this robot listens for them.
    pub weights: Option<Box<dyn WeightsInbox>>,
    /// A JSON line per decision (step, primitive, weights version, logits), for checking a
    /// policy offline.
    pub decisions: Option<DecisionLog>,
    /// The sensor log: every reading as received, with the bundles taken after it.
    pub sensor_log: Option<SensorLogWriter>,
}

impl<S: Sensor, A: Actuator> Robot<S, A> {
    /// Runs until the sensor's stream ends. Every reading, whatever the sensor, is admitted
    /// and perceived first: another robot's or an old step's is skipped, defects are
    /// repaired (both with a warning). A failed decision is reported and replaced by staying
    /// in place, so one bad step never stops the robot. Which weights it decides with is
    /// `tracking::rollout::WeightsSchedule`'s to say.
    pub fn run(&mut self) -> Result<RunSummary, RobotError> {
        let mut summary = RunSummary::default();
        let mut guard = ObservationGuard::new(self.id, self.config);
        let mut schedule = WeightsSchedule::default();
        // Opened on the thread that decides, whose queueing for a CPU it reads.
        let mut run_queue = support::RunQueueClock::of_this_thread();
        while let Some(sensed) = self.sensor.next()? {
            let logged = self.sensor_log.is_some().then(|| sensed.reading.clone());
            let Reading {
                detections,
                weights_version,
                acquired_step,
            } = sensed.reading;
            let pushed = match admit(&mut guard, detections) {
                Some(obs) => {
                    let step = Step {
                        announced: weights_version,
                        acquired: acquired_step.unwrap_or(obs.step),
                        received: sensed.received,
                    };
                    let queue = run_queue.as_mut();
                    self.step(&obs, step, &mut schedule, &mut summary, queue)?
                }
                None => None,
            };
            self.log_sensors(logged, pushed.as_ref());
        }
        Ok(summary)
    }

    /// Decides and acts on `obs`; returns the bundle taken at this step, if any. `run_queue`
    /// says how long the decision queued for a CPU.
    fn step(
        &mut self,
        obs: &Observation,
        step: Step,
        schedule: &mut WeightsSchedule,
        summary: &mut RunSummary,
        mut run_queue: Option<&mut support::RunQueueClock>,
    ) -> Result<Option<PushedWeights>, RobotError> {
        let queued_before = run_queue.as_mut().and_then(|c| c.waited());
        self.hood.begin_step(obs.step);
        // A robot joining a running team takes the team's bundle before its first decision.
        let early = schedule
            .joining()
            .then(|| self.take_pushed_weights(obs.step, schedule))
            .flatten();
        self.switch_weights(obs.step, schedule.version_at(obs.step, step.announced));
        if let (Some(team), Some(inbox)) = (
            schedule.adopt(self.policy.weights().active),
            self.weights.as_mut(),
        ) {
            inbox.adopted(&team);
        }
        if let Some(delay) = self.slow {
            std::thread::sleep(delay);
        }
        let decision = self.decide(obs, summary);
        let facts = StepFacts {
            obs,
            acquired: step.acquired,
            elapsed: step.received.elapsed(),
            alone: self.hood.timing().alone,
        };
        let (primitive, safety) = self.safety.check(&facts, &decision, &mut self.hood);
        summary.safety.add(safety);
        let mut report = self.report(obs, &decision, (primitive, safety), step.received.elapsed());
        if let (Some(before), Some(now)) = (queued_before, run_queue.and_then(|c| c.waited())) {
            report.runnable = now.saturating_sub(before);
        }
        // This robot's own clock, read before the action leaves.
        let decided_unix_ns = self.decisions.is_some().then(support::unix_time_ns);
        self.actuator.act(&report)?;
        if let (Some(log), Some(decided)) = (self.decisions.as_mut(), decided_unix_ns) {
            log.write(self.id, obs.step, &decision, decided, report.decision)
                .map_err(RobotError::Decisions)?;
        }
        schedule.decided();
        summary.steps += 1;
        Ok(early.or_else(|| self.take_pushed_weights(obs.step, schedule)))
    }

    /// Makes the policy decide with weights `version` from `step` on.
    fn switch_weights(&mut self, step: u64, version: u32) {
        if let Err(e) = self.policy.use_weights(version) {
            tracing::warn!(robot = self.id, step, "{e}");
        }
    }

    /// The policy's decision, or staying in place if it fails.
    fn decide(&mut self, obs: &Observation, summary: &mut RunSummary) -> Decision {
        self.policy.decide(obs, &mut self.hood).unwrap_or_else(|e| {
            tracing::warn!(robot = self.id, step = obs.step, "staying in place: {e}");
            summary.policy_errors += 1;
            Decision::of(Primitive::Stay)
        })
    }

    /// The action report of `decision` on `obs`, flown as `flown` (the primitive and the
    /// safety rules that chose it), `decision_time` after the observation arrived.
    fn report(
        &self,
        obs: &Observation,
        decision: &Decision,
        flown: (Primitive, Rules),
        decision_time: Duration,
    ) -> ActionReport {
        let timing = self.hood.timing();
        let weights = self.policy.weights();
        ActionReport {
            step: obs.step,
            robot: self.id,
            primitive: flown.0,
            safety: flown.1,
            decision: decision_time,
            compute: decision_time.saturating_sub(timing.wait + timing.send),
            wait: timing.wait,
            // Set by the caller, who reads the thread's run-queue clock.
            runnable: Duration::ZERO,
            weights_version: decision.weights_version,
            staged_version: weights.staged,
            rejected_version: weights.rejected,
            neighbours: neighbours(obs, self.config.communication_range).len() as u32,
            missed: timing.missed,
            first_contacts_missed: timing.first_contacts_missed,
            sent: timing.sent,
        }
    }

    /// Hands newly pushed weights to the policy, which validates and holds them, and tells
    /// `schedule` at `step` whether it took them; returns them.
    fn take_pushed_weights(
        &mut self,
        step: u64,
        schedule: &mut WeightsSchedule,
    ) -> Option<PushedWeights> {
        let (pushed, taken) = self.poll_weights(schedule.joining())?;
        if let Err(late) = schedule.offered(&pushed, taken, step) {
            tracing::warn!(robot = self.id, version = late.version, "{late}");
        }
        Some(pushed)
    }

    /// Newly pushed weights offered to the policy, and whether it took them; `joining`
    /// before the robot's first decision.
    fn poll_weights(&mut self, joining: bool) -> Option<(PushedWeights, bool)> {
        let inbox = self.weights.as_mut()?;
        let polled = match joining {
            true => inbox.poll_joining(),
            false => inbox.poll(),
        };
        match polled {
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
    fn log_sensors(&mut self, reading: Option<Reading>, pushed: Option<&PushedWeights>) {
        let (Some(log), Some(reading)) = (self.sensor_log.as_mut(), reading) else {
            return;
        };
        if let Err(e) = log.write(reading, pushed) {
            tracing::warn!(robot = self.id, "{e}; no more sensor log");
            self.sensor_log = None;
        }
    }
}

/// What a step's reading brought besides its detections.
#[derive(Clone, Copy)]
struct Step {
    /// The weights version the source announced.
    announced: u32,
    /// The step the sensor acquired the reading at.
    acquired: u64,
    /// When the reading arrived: the start of the decision latency.
    received: Instant,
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
