//! What a replayed team did, as a table and a JSON report: the actions recorded, those
//! missing or late, and the robots' decision times. There is no world, so no coverage.

use crate::plan::{ClockedSensors, TeamConfig};
use crate::report::latencies::Quantiles;
use crate::run::recorder::RecorderSummary;
use crate::run::{Death, Outcome};
use serde::Serialize;
use std::fmt::Write as _;

/// The report of a team that replayed its sensor logs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReplayReport {
    /// Always `replay`: no world-sim ran.
    pub mode: &'static str,
    pub run: String,
    pub robots: u32,
    pub policies: Vec<String>,
    /// Where the readings came from: the directory of sensor logs, or `ROS 2 domain D at
    /// ROUTER`.
    pub sensors: String,
    pub period_ms: u64,
    /// Steps recorded, of the steps the logs hold.
    pub steps: u64,
    pub steps_requested: u64,
    pub end: String,
    pub end_reason: Option<String>,
    /// Actions that did not arrive in time, from step 1 on.
    pub missed_actions: u64,
    /// Actions that arrived after their step was recorded.
    pub late_actions: u64,
    pub decision_latency_us: Option<Quantiles>,
    pub deaths: Vec<Death>,
}

impl ReplayReport {
    pub fn new(config: &TeamConfig, seen: &RecorderSummary, outcome: &Outcome) -> ReplayReport {
        let (end, end_reason) = outcome.end.describe();
        let replay = config.replay.as_ref().expect("a replay launch");
        ReplayReport {
            mode: match replay.sensors {
                ClockedSensors::Logs(_) => "replay",
                ClockedSensors::Ros2 { .. } => "ros2",
            },
            run: config.run.to_string(),
            robots: config.robots,
            policies: config
                .policies()
                .iter()
                .map(|p| p.name().to_owned())
                .collect(),
            sensors: match &replay.sensors {
                ClockedSensors::Logs(logs) => logs.dir.display().to_string(),
                ClockedSensors::Ros2 { router, domain } => {
                    format!("ROS 2 domain {domain} at {router}")
                }
            },
            period_ms: replay.period_ms,
            steps: seen.steps,
            steps_requested: config.steps,
            end: end.to_owned(),
            end_reason,
            missed_actions: seen.missing_after_first,
            late_actions: seen.late,
            decision_latency_us: Quantiles::of(seen.decisions_us.iter().copied()),
            deaths: outcome.deaths.clone(),
        }
    }

    /// The report as the launcher prints it.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "run {}: {} robots, policy {}, {} {} on a {} ms team clock, {} of {} steps, {}",
            self.run,
            self.robots,
            self.policies.join("+"),
            if self.mode == "ros2" {
                "driven over"
            } else {
                "replaying"
            },
            self.sensors,
            self.period_ms,
            self.steps,
            self.steps_requested,
            super::table::ended(&self.end, &self.end_reason)
        );
        let _ = writeln!(
            out,
            "missed actions  {} from step 1 on ({} late)",
            self.missed_actions, self.late_actions
        );
        if let Some(q) = &self.decision_latency_us {
            let _ = writeln!(
                out,
                "decision (us)   p50 {:.0}  p90 {:.0}  p99 {:.0}  max {:.0}",
                q.p50, q.p90, q.p99, q.max
            );
        }
        super::table::write_deaths(&mut out, &self.deaths);
        out
    }

    pub fn json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a report serializes") + "\n"
    }
}
