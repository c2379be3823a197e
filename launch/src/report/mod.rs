//! What a run did: the summary of the record the simulator wrote ([`summary`]), with what
//! supervision saw, as the run's report, printed as a table and written as JSON (atomically,
//! so a reader never sees half a report and a failed write never destroys the previous one);
//! and the figures drawn from reports ([`figures`]). Nothing here starts or stops a process.

pub mod figures;
pub mod floor;
pub mod latencies;
pub mod log_histogram;
mod memory;
pub mod replay;
pub mod safety;
pub mod summary;
mod table;

use crate::plan::TeamConfig;
use crate::run::memory::MemoryReport;
use crate::run::{Death, Outcome};
use serde::{Deserialize, Serialize};
use std::path::Path;
use summary::{RobotFigures, Summary};

/// The JSON report of a run: the plan's settings, the record's [`Summary`] (embedded whole,
/// its keys among the report's own) and what supervision saw. It reads back (`launch
/// report` draws figures from reports), also from an older launch, whose report lacks the
/// fields marked `default`.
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
    pub steps_requested: u64,
    /// The team's policy; see `policies` when robots override it.
    pub policy: String,
    pub policies: Vec<String>,
    pub scenario: String,
    /// `completed`, `interrupted`, `simulator failed` or `start failed`.
    pub end: String,
    /// Why it did not complete, when it did not.
    pub end_reason: Option<String>,
    /// The robots' hop deadline (a robot's own override apart), in microseconds.
    #[serde(default)]
    pub hop_deadline_us: Option<u64>,
    /// world-sim's wake gate (`--wake-limit`), if any: decision latencies measured with it
    /// are not queued behind unrelated robots.
    #[serde(default)]
    pub wake_limit: Option<u32>,
    /// What the run was set up to measure (`--measure`): `team` or `latency`.
    #[serde(default)]
    pub measure: crate::plan::Measure,
    /// The safety rules the robots did not apply (`--safety`; `none`: every rule on).
    #[serde(default)]
    pub safety_rules_off: tracking::Rules,
    /// Start-up: from the launcher starting the first process to step 0's observations
    /// published (every process started, every robot connected to world-sim).
    #[serde(default)]
    pub startup_ms: Option<f64>,
    /// Where world-sim served the team live to Foxglove (`--foxglove`), as `host:port`.
    #[serde(default)]
    pub foxglove_address: Option<String>,
    /// What the record says: coverage, missed deadlines, latencies, weights versions.
    #[serde(flatten)]
    pub summary: Summary,
    pub per_robot: Vec<RobotReport>,
    pub deaths: Vec<Death>,
    pub respawns: usize,
    /// Processes that could not be reaped (always empty unless something is badly wrong).
    pub unreaped: Vec<String>,
    /// Every process's memory while the team ran (see [`crate::run::memory`]).
    #[serde(default)]
    pub memory: MemoryReport,
    /// The floor of the run's decisions on this host ([`floor`]); measured for a team on one
    /// host.
    #[serde(default)]
    pub floor: Option<floor::Floor>,
}

fn one() -> u32 {
    1
}

/// One robot's figures, with the policy it ran.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotReport {
    pub id: u32,
    pub policy: String,
    #[serde(flatten)]
    pub figures: RobotFigures,
}

impl Report {
    /// The report of a run of `config` whose record says `summary`; its per-robot figures
    /// move to [`Report::per_robot`], beside each robot's policy.
    pub fn new(config: &TeamConfig, mut summary: Summary, outcome: &Outcome) -> Report {
        let (end, end_reason) = outcome.end.describe();
        let per_robot = std::mem::take(&mut summary.per_robot)
            .into_iter()
            .map(|(id, figures)| RobotReport {
                id,
                policy: config.policy_of(id).to_string(),
                figures,
            })
            .collect();
        Report {
            run: config.run.to_string(),
            robots: config.robots,
            hosts: config.hosts,
            transport: wire::Hosts::new(config.hosts)
                .unwrap_or(wire::Hosts::ONE)
                .transport(config.robots)
                .to_owned(),
            steps_requested: config.steps,
            policy: config.policy.to_string(),
            policies: config.policies().iter().map(|p| p.to_string()).collect(),
            scenario: config.scenario.clone(),
            end: end.to_owned(),
            end_reason,
            hop_deadline_us: Some(
                config
                    .hop_deadline_us
                    .unwrap_or(robot_node::cli::DEFAULT_HOP_DEADLINE_US),
            ),
            wake_limit: config.wake_limit,
            measure: config.measure,
            safety_rules_off: config.safety_rules.missing(),
            startup_ms: summary
                .first_step_unix_ns
                .filter(|_| outcome.started_unix_ns > 0)
                .map(|t| t.saturating_sub(outcome.started_unix_ns) as f64 / 1e6),
            foxglove_address: outcome.foxglove_address.clone(),
            summary,
            per_robot,
            deaths: outcome.deaths.clone(),
            respawns: outcome.deaths.iter().filter(|d| d.respawned).count(),
            unreaped: outcome.unreaped.clone(),
            memory: outcome.memory.clone(),
            floor: None,
        }
    }

    /// Writes the report as pretty JSON to `path` through a temporary file and a rename.
    pub fn write_atomically(&self, path: &Path) -> std::io::Result<()> {
        let mut text = serde_json::to_vec_pretty(self)?;
        text.push(b'\n');
        Ok(support::write_atomically(path, &text)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::End;
    use nix::sys::signal::Signal;

    const RECORD: &str = r#"{"step": 0, "covered": 9, "greedy_covered": 10, "missing": [], "late": 0, "team_latency_us": 100, "actions": [0, 0], "robots": [{"id": 0, "decision_us": 5, "compute_us": 2, "wait_us": 3, "weights_version": 1, "neighbours": 1, "missed": 0}, {"id": 1, "decision_us": 7, "compute_us": 3, "wait_us": 4, "weights_version": 1, "neighbours": 1, "missed": 0}]}
{"step": 1, "covered": 10, "greedy_covered": 10, "missing": [1], "late": 0, "team_latency_us": 200, "actions": [0, 0], "robots": [{"id": 0, "decision_us": 6, "compute_us": 2, "wait_us": 4, "weights_version": 1, "neighbours": 1, "missed": 0}]}"#;

    fn memory() -> MemoryReport {
        use crate::run::memory::{MemorySample, Sampled};
        use crate::run::memory_usage::MemoryUsage;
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
        let config = crate::inputs::team(&[
            "--robots", "2", "--steps", "5", "--run", "t", "--policy", "decent",
        ]);
        let summary = Summary::from_reader(RECORD.as_bytes(), "r.jsonl").unwrap();
        Report::new(
            &config,
            summary,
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
        let mut without_pss_every = older.clone();
        without_pss_every["memory"] = serde_json::json!({"interval_ms": 1000, "robots": []});
        let back: Report = serde_json::from_value(without_pss_every).unwrap();
        assert_eq!(back.memory.pss_every, 0);
        let back: Report = serde_json::from_value(older).unwrap();
        assert!(back.summary.per_step.is_empty());
        assert_eq!(back.summary.decision_histogram_us, None);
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
