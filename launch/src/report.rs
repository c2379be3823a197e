//! What a run did: the summary of the record the simulator wrote ([`summary`]), with what
//! supervision saw, as the run's report, printed as a table and written as JSON (atomically,
//! so a reader never sees half a report and a failed write never destroys the previous one);
//! and the figures drawn from reports ([`figures`]). Nothing here starts or stops a process.

pub mod figures;
pub mod latencies;
pub mod log_histogram;
pub mod memory;
pub mod summary;

use crate::config::TeamConfig;
use crate::supervise::{Death, Outcome};
use latencies::Quantiles;
use log_histogram::LogHistogram;
use memory::MemoryReport;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;
use summary::{CleanPart, Messages, StepCoverage, Summary};

/// The JSON report of a run. It reads back (`launch report` draws figures from reports),
/// also from an older launch, whose report lacks the fields marked `default`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub run: String,
    pub robots: u32,
    /// Simulated hosts the team spanned.
    #[serde(default = "one")]
    pub hosts: u32,
    /// `iceoryx2`, `iceoryx2+zenoh` or `zenoh` (see `wire::Hosts::transport`).
    #[serde(default)]
    pub transport: String,
    /// Messages of the run by transport.
    #[serde(default)]
    pub messages: Messages,
    /// Steps recorded.
    pub steps: u64,
    pub steps_requested: u64,
    /// The team's policy; see `policies` when robots override it.
    pub policy: String,
    pub policies: Vec<String>,
    pub scenario: String,
    /// `completed`, `interrupted`, `simulator failed` or `start failed`.
    pub end: String,
    /// Why it did not complete, when it did not.
    pub end_reason: Option<String>,
    pub coverage_ratio: Option<f64>,
    pub covered: u64,
    pub greedy_covered: u64,
    pub missed_actions: u64,
    /// Neighbour messages that missed their hop deadline, over every robot and step, first
    /// contacts apart.
    #[serde(default)]
    pub missed_neighbour_messages: u64,
    /// A pair's first message that missed its hop deadline: the sender may have opened its
    /// link on the spot (at most one per pair).
    #[serde(default)]
    pub first_contact_misses: u64,
    /// The robots' hop deadline (a robot's own override apart), in microseconds.
    #[serde(default)]
    pub hop_deadline_us: Option<u64>,
    /// world-sim's wake gate (`--wake-limit`), if any: decision latencies measured with it
    /// are not queued behind unrelated robots.
    #[serde(default)]
    pub wake_limit: Option<u32>,
    /// Start-up: from the launcher starting the first process to step 0's observations
    /// published (every process started, every robot connected to world-sim).
    #[serde(default)]
    pub startup_ms: Option<f64>,
    /// Where world-sim served the team live to Foxglove (`--foxglove`), as `host:port`.
    #[serde(default)]
    pub foxglove_address: Option<String>,
    /// The deadlines missed from the step after first contact on.
    #[serde(default)]
    pub clean_part: CleanPart,
    pub decision_latency_us: Option<Quantiles>,
    /// `decision_latency_us` of the robot-steps with a neighbour in range, which exchange
    /// with it. On a host with fewer cores than robots it differs from the steps alone by
    /// the neighbours' queueing, and the share of each moves the overall median.
    #[serde(default)]
    pub decision_latency_with_neighbours_us: Option<Quantiles>,
    /// `decision_latency_us` of the robot-steps without a neighbour in range: no exchange.
    #[serde(default)]
    pub decision_latency_alone_us: Option<Quantiles>,
    pub compute_us: Option<Quantiles>,
    pub wait_us: Option<Quantiles>,
    pub team_step_latency_us: Option<Quantiles>,
    /// Every decision of every robot, log-binned: the distribution `decision_latency_us`
    /// summarizes.
    #[serde(default)]
    pub decision_latency_histogram_us: Option<LogHistogram>,
    /// What the team and the greedy covered at each step.
    #[serde(default)]
    pub per_step: Vec<StepCoverage>,
    pub weights_versions: Vec<u32>,
    pub mixed_version_steps: u64,
    pub per_robot: Vec<RobotReport>,
    pub deaths: Vec<Death>,
    pub respawns: usize,
    pub unreadable_record_lines: u64,
    /// Processes that could not be reaped (always empty unless something is badly wrong).
    pub unreaped: Vec<String>,
    /// Every process's memory while the team ran (see [`memory`]).
    #[serde(default)]
    pub memory: MemoryReport,
}

fn one() -> u32 {
    1
}

/// One robot's medians (and decision p99).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotReport {
    pub id: u32,
    pub policy: String,
    pub steps: usize,
    pub decision_p50_us: Option<f64>,
    #[serde(default)]
    pub decision_p99_us: Option<f64>,
    pub compute_p50_us: Option<f64>,
    pub wait_p50_us: Option<f64>,
}

/// A line per robot death, as the tables print them.
pub(crate) fn write_deaths(out: &mut String, deaths: &[Death]) {
    for d in deaths {
        let _ = writeln!(
            out,
            "robot {} died during step {}: {}{}",
            d.id,
            d.step,
            d.status,
            if d.respawned { ", respawned" } else { "" }
        );
    }
}

impl Report {
    pub fn new(config: &TeamConfig, summary: &Summary, outcome: &Outcome) -> Report {
        let (end, end_reason) = outcome.end.describe();
        Report {
            run: config.run.clone(),
            robots: config.robots,
            hosts: config.hosts,
            transport: wire::Hosts::new(config.hosts)
                .unwrap_or(wire::Hosts::ONE)
                .transport(config.robots)
                .to_owned(),
            messages: summary.messages,
            steps: summary.steps,
            steps_requested: config.steps,
            policy: config.policy.to_string(),
            policies: config.policies().iter().map(|p| p.to_string()).collect(),
            scenario: config.scenario.clone(),
            end: end.to_owned(),
            end_reason,
            coverage_ratio: summary.coverage_ratio,
            covered: summary.covered,
            greedy_covered: summary.greedy_covered,
            missed_actions: summary.missed_actions,
            missed_neighbour_messages: summary.missed_neighbour_messages,
            first_contact_misses: summary.first_contact_misses,
            hop_deadline_us: Some(
                config
                    .hop_deadline_us
                    .unwrap_or(robot_node::cli::DEFAULT_HOP_DEADLINE_US),
            ),
            wake_limit: config.wake_limit,
            startup_ms: summary
                .first_step_unix_ns
                .filter(|_| outcome.started_unix_ns > 0)
                .map(|t| t.saturating_sub(outcome.started_unix_ns) as f64 / 1e6),
            foxglove_address: outcome.foxglove_address.clone(),
            clean_part: summary.clean,
            decision_latency_us: summary.decision_us,
            decision_latency_with_neighbours_us: summary.decision_with_neighbours_us,
            decision_latency_alone_us: summary.decision_alone_us,
            compute_us: summary.compute_us,
            wait_us: summary.wait_us,
            team_step_latency_us: summary.team_step_us,
            decision_latency_histogram_us: summary.decision_histogram_us.clone(),
            per_step: summary.per_step.clone(),
            weights_versions: summary.weights_versions.clone(),
            mixed_version_steps: summary.mixed_version_steps,
            per_robot: summary
                .per_robot
                .iter()
                .map(|(&id, f)| RobotReport {
                    id,
                    policy: config.policy_of(id).to_string(),
                    steps: f.steps,
                    decision_p50_us: f.decision_p50_us,
                    decision_p99_us: f.decision_p99_us,
                    compute_p50_us: f.compute_p50_us,
                    wait_p50_us: f.wait_p50_us,
                })
                .collect(),
            deaths: outcome.deaths.clone(),
            respawns: outcome.deaths.iter().filter(|d| d.respawned).count(),
            unreadable_record_lines: summary.unreadable_lines,
            unreaped: outcome.unreaped.clone(),
            memory: outcome.memory.clone(),
        }
    }

    /// Writes the report as pretty JSON to `path` through a temporary file and a rename.
    pub fn write_atomically(&self, path: &Path) -> std::io::Result<()> {
        let mut text = serde_json::to_vec_pretty(self)?;
        text.push(b'\n');
        Ok(support::write_atomically(path, &text)?)
    }

    /// The human summary printed at the end of a run.
    pub fn table(&self) -> String {
        let mut out = String::new();
        self.write_outcome(&mut out);
        let m = &self.messages;
        let _ = writeln!(
            out,
            "transport       {} over {} host{}: {} messages over iceoryx2, {} over zenoh ({:.1} kB, {} dropped)",
            self.transport,
            self.hosts,
            if self.hosts == 1 { "" } else { "s" },
            m.iceoryx2_sent,
            m.zenoh_sent,
            m.zenoh_bytes as f64 / 1000.0,
            m.zenoh_dropped
        );
        if let Some(ms) = self.startup_ms {
            let _ = writeln!(
                out,
                "start-up        {ms:.0} ms (first process started -> step 0's observations)"
            );
        }
        if let Some(address) = &self.foxglove_address {
            let _ = writeln!(out, "live view       ws://{address} (Foxglove)");
        }
        self.write_latencies(&mut out);
        write_deaths(&mut out, &self.deaths);
        let _ = writeln!(out, "memory          {}", self.memory.line());
        if !self.unreaped.is_empty() {
            let _ = writeln!(out, "NOT REAPED: {}", self.unreaped.join(", "));
        }
        out
    }

    /// The table's first lines: the run, its coverage, its missed deadlines and weights.
    fn write_outcome(&self, out: &mut String) {
        let _ = writeln!(
            out,
            "run {}: {} robots, policy {}, scenario {}, {} of {} steps, {}{}",
            self.run,
            self.robots,
            self.policies.join("+"),
            self.scenario,
            self.steps,
            self.steps_requested,
            self.end,
            self.end_reason
                .as_ref()
                .map(|r| format!(" ({r})"))
                .unwrap_or_default()
        );
        let coverage = match self.coverage_ratio {
            Some(r) => format!(
                "{:.3} of greedy ({} / {} targets)",
                r, self.covered, self.greedy_covered
            ),
            None => "n/a".into(),
        };
        let _ = writeln!(out, "coverage        {coverage}");
        let _ = writeln!(
            out,
            "missed actions  {} ({} from step {} on; {} neighbour messages late, {} first contacts{})",
            self.missed_actions,
            self.clean_part.missed_actions,
            self.clean_part.from_step,
            self.missed_neighbour_messages,
            self.first_contact_misses,
            self.hop_deadline_us
                .map(|us| format!("; hop deadline {} ms", us / 1000))
                .unwrap_or_default()
                + &self
                    .wake_limit
                    .map(|w| format!("; woken {w} deciding at a time"))
                    .unwrap_or_default()
        );
        let versions: Vec<String> = self
            .weights_versions
            .iter()
            .map(|v| v.to_string())
            .collect();
        let _ = writeln!(
            out,
            "weights         {}{}",
            if versions.is_empty() {
                "n/a".into()
            } else {
                versions.join(", ")
            },
            if self.mixed_version_steps > 0 {
                format!(" ({} steps mixed versions)", self.mixed_version_steps)
            } else {
                String::new()
            }
        );
    }

    /// The table's latency figures, one line per measure.
    fn write_latencies(&self, out: &mut String) {
        let _ = writeln!(
            out,
            "latency (us)            {:>10} {:>10} {:>10} {:>10}",
            "p50", "p90", "p99", "max"
        );
        // The share of the robot-steps each kind of decision is: the overall median falls in
        // the more common kind, and the two differ tenfold on a crowded host.
        let share = |q: &Option<Quantiles>| {
            let all = self
                .decision_latency_us
                .as_ref()
                .map_or(0, |d| d.count)
                .max(1);
            q.as_ref().map_or(String::new(), |q| {
                format!(" {:.0} %", 100.0 * q.count as f64 / all as f64)
            })
        };
        let with_neighbours = format!(
            "  with neighbours{}",
            share(&self.decision_latency_with_neighbours_us)
        );
        let alone = format!("  alone{}", share(&self.decision_latency_alone_us));
        for (name, q) in [
            ("decision (per robot)", &self.decision_latency_us),
            (
                with_neighbours.as_str(),
                &self.decision_latency_with_neighbours_us,
            ),
            (alone.as_str(), &self.decision_latency_alone_us),
            ("compute", &self.compute_us),
            ("waiting on neighbours", &self.wait_us),
            ("team step", &self.team_step_latency_us),
        ] {
            let _ = match q {
                Some(q) => writeln!(
                    out,
                    "  {name:<22}{:>10.1} {:>10.1} {:>10.1} {:>10.1}",
                    q.p50, q.p90, q.p99, q.max
                ),
                None => writeln!(out, "  {name:<22}{:>10}", "n/a"),
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::launch_file::LaunchFile;
    use crate::supervise::End;
    use clap::Parser;
    use nix::sys::signal::Signal;

    const RECORD: &str = r#"{"step": 0, "covered": 9, "greedy_covered": 10, "missing": [], "late": 0, "team_latency_us": 100, "actions": [0, 0], "robots": [{"id": 0, "decision_us": 5, "compute_us": 2, "wait_us": 3, "weights_version": 1, "neighbours": 1, "missed": 0}, {"id": 1, "decision_us": 7, "compute_us": 3, "wait_us": 4, "weights_version": 1, "neighbours": 1, "missed": 0}]}
{"step": 1, "covered": 10, "greedy_covered": 10, "missing": [1], "late": 0, "team_latency_us": 200, "actions": [0, 0], "robots": [{"id": 0, "decision_us": 6, "compute_us": 2, "wait_us": 4, "weights_version": 1, "neighbours": 1, "missed": 0}]}"#;

    fn memory() -> MemoryReport {
        use crate::report::memory::{MemorySample, Sampled};
        use crate::supervise::memory_usage::MemoryUsage;
        let mut memory = MemoryReport::new(1000);
        for (step, rss_kb) in [(1, 8192), (2, 9216)] {
            let usage = MemoryUsage {
                rss_kb,
                anon_kb: rss_kb / 2,
                ..MemoryUsage::default()
            };
            memory.record(Sampled::Robot(0), 7, MemorySample { step, usage });
        }
        memory.finish()
    }

    fn report(end: End, deaths: Vec<Death>) -> Report {
        let args = crate::cli::Cli::parse_from([
            "launch", "--robots", "2", "--steps", "5", "--run", "t", "--policy", "decent",
        ])
        .launch;
        let config = TeamConfig::merge(&args, LaunchFile::default()).unwrap();
        let summary = Summary::from_reader(RECORD.as_bytes(), "r.jsonl").unwrap();
        Report::new(
            &config,
            &summary,
            &Outcome {
                end,
                deaths,
                unreaped: vec![],
                memory: memory(),
                started_unix_ns: 0,
                foxglove_address: None,
            },
        )
    }

    #[test]
    fn json_has_the_contract_fields() {
        let r = report(End::Completed, vec![]);
        let json = serde_json::to_value(&r).unwrap();
        assert_eq!(json["robots"], 2);
        assert_eq!(json["steps"], 2);
        assert_eq!(json["policy"], "decent");
        assert_eq!(json["coverage_ratio"], 0.95);
        assert_eq!(json["missed_actions"], 1);
        assert_eq!(json["end"], "completed");
        for key in ["decision_latency_us", "compute_us", "team_step_latency_us"] {
            for q in ["p50", "p90", "p99", "max"] {
                assert!(json[key][q].is_number(), "{key}.{q}");
            }
        }
        let p50 = json["decision_latency_us"]["p50"].as_f64().unwrap();
        crate::report::latencies::assert_within_precision(&[p50], &[6.0]);
        assert_eq!(json["team_step_latency_us"]["max"], 200.0);
        assert_eq!(json["weights_versions"], serde_json::json!([1]));
        assert_eq!(json["per_robot"][1]["decision_p50_us"], 7.0);
        assert_eq!(json["deaths"], serde_json::json!([]));
        assert_eq!(json["clean_part"]["missed_actions"], 1);
        assert_eq!(json["memory"]["robots"][0]["last"]["rss_kb"], 9216);
    }

    #[test]
    fn a_report_reads_back_and_an_older_one_too() {
        let r = report(End::Completed, vec![]);
        let json = serde_json::to_value(&r).unwrap();
        assert_eq!(json["per_step"][1]["covered"], 10);
        assert!(json["decision_latency_histogram_us"]["counts"].is_array());
        let back: Report = serde_json::from_value(json.clone()).unwrap();
        assert_eq!(back, r);
        let mut older = json;
        for key in [
            "per_step",
            "decision_latency_histogram_us",
            "clean_part",
            "missed_neighbour_messages",
            "memory",
        ] {
            older.as_object_mut().unwrap().remove(key);
        }
        let back: Report = serde_json::from_value(older).unwrap();
        assert!(back.per_step.is_empty());
        assert_eq!(back.decision_latency_histogram_us, None);
        assert_eq!(back.memory, MemoryReport::default());
    }

    #[test]
    fn deaths_and_interruptions_are_reported() {
        let death = Death {
            id: 1,
            status: "signal 9 (SIGKILL)".into(),
            step: 1,
            respawned: true,
        };
        let r = report(
            End::Interrupted {
                signal: Signal::SIGINT,
            },
            vec![death],
        );
        assert_eq!(r.end, "interrupted");
        assert_eq!(r.respawns, 1);
        let table = r.table();
        assert!(table.contains("robot 1 died during step 1: signal 9 (SIGKILL), respawned"));
        assert!(table.contains("interrupted (got SIGINT)"), "{table}");
        let json = serde_json::to_value(&r).unwrap();
        assert_eq!(json["deaths"][0]["id"], 1);
        assert_eq!(json["deaths"][0]["respawned"], true);
    }

    #[test]
    fn table_shows_the_figures() {
        let table = report(End::Completed, vec![]).table();
        assert!(
            table.contains("0.950 of greedy (19 / 20 targets)"),
            "{table}"
        );
        assert!(
            table.contains(
                "missed actions  1 (1 from step 1 on; 0 neighbour messages late, 0 first contacts; hop deadline 50 ms)"
            ),
            "{table}"
        );
        assert!(
            table.contains("memory          robots (median) 8.0→9.0 MB RSS; largest private growth +512 kB (robot 0)"),
            "{table}"
        );
        assert!(table.contains("decision (per robot)"), "{table}");
        assert!(table.contains("with neighbours 100 %"), "{table}");
        assert!(
            table
                .lines()
                .any(|l| l.trim_start().starts_with("alone") && l.ends_with("n/a")),
            "{table}"
        );
    }

    #[test]
    fn write_is_atomic_and_replaces() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("report.json");
        std::fs::write(&path, "old").unwrap();
        let r = report(End::Completed, vec![]);
        r.write_atomically(&path).unwrap();
        let back: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(back["run"], "t");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["report.json"], "no temporary file left");
    }

    #[test]
    fn write_into_a_missing_folder_fails() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("missing-dir").join("report.json");
        assert!(
            report(End::Completed, vec![])
                .write_atomically(&path)
                .is_err()
        );
    }
}
