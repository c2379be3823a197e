//! What a run did, computed from world-sim's per-step record (one JSON object per line).
//!
//! The record is the single source of the figures: it is flushed per step, so the same code
//! summarizes a finished run, an interrupted one and one whose simulator crashed. It is read
//! with the record's own reader and type ([`episode::recording::RecordLines`],
//! [`StepRecord`]), leniently: a line that is not a step (the one a crash cut, say) is left
//! out and counted, and one line at a time, so a long run's record is never all in memory.

use crate::report::latencies::{Latencies, Quantiles};
use crate::report::log_histogram::LogHistogram;
use crate::report::safety::SafetySummary;
use episode::StepRecord;
use episode::recording::{Leniency, RecordLines, RecordingError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::BufRead;
use std::path::Path;

pub use crate::plan::CLEAN_FROM_STEP;

/// The deadlines missed in the clean part of a run (steps from [`CLEAN_FROM_STEP`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CleanPart {
    pub from_step: u64,
    /// Steps recorded from `from_step` on.
    pub steps: u64,
    /// Actions that missed the step deadline there.
    pub missed_actions: u64,
    /// Neighbour messages that missed their hop deadline there, first contacts apart.
    pub missed_neighbour_messages: u64,
}

/// The figures of a run, as the report's JSON names them (the report embeds them whole).
/// A report from an older launch lacks the fields marked `default`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Steps recorded.
    pub steps: u64,
    pub covered: u64,
    pub greedy_covered: u64,
    /// `covered / greedy_covered` summed over steps; `None` if greedy covered nothing.
    pub coverage_ratio: Option<f64>,
    pub missed_actions: u64,
    /// Neighbour messages that missed their hop deadline, over every robot and step, first
    /// contacts apart.
    #[serde(default)]
    pub missed_neighbour_messages: u64,
    /// A pair's first message that missed its hop deadline: the sender may have opened its
    /// link on the spot (at most one per pair).
    #[serde(default)]
    pub first_contact_misses: u64,
    /// When step 0's observations were published, in nanoseconds since the Unix epoch: the
    /// report gives the start-up it ends instead.
    #[serde(skip)]
    pub first_step_unix_ns: Option<u64>,
    /// The deadlines missed from the step after first contact on.
    #[serde(default, rename = "clean_part")]
    pub clean: CleanPart,
    #[serde(rename = "decision_latency_us")]
    pub decision_us: Option<Quantiles>,
    /// `decision_us` of the robot-steps with a neighbour in range, which exchange with it.
    /// On a host with fewer cores than robots it differs from the steps alone by the
    /// neighbours' queueing, and the share of each moves the overall median.
    #[serde(default, rename = "decision_latency_with_neighbours_us")]
    pub decision_with_neighbours_us: Option<Quantiles>,
    /// `decision_us` of the robot-steps without a neighbour in range: no exchange.
    #[serde(default, rename = "decision_latency_alone_us")]
    pub decision_alone_us: Option<Quantiles>,
    pub compute_us: Option<Quantiles>,
    pub wait_us: Option<Quantiles>,
    /// Of each decision, the time the robot's thread queued for a CPU behind this host's
    /// other processes (Linux's schedstat): what a robot's own computer would not add.
    #[serde(default)]
    pub runnable_us: Option<Quantiles>,
    /// Each decision less its queueing for a CPU: nearer what the robot would see on its own
    /// computer (its neighbours' queueing still shows in its wait).
    #[serde(default, rename = "decision_less_queueing_us")]
    pub decision_less_queueing_us: Option<Quantiles>,
    #[serde(rename = "team_step_latency_us")]
    pub team_step_us: Option<Quantiles>,
    /// Every decision of every robot, log-binned: the distribution `decision_us` summarizes.
    #[serde(default, rename = "decision_latency_histogram_us")]
    pub decision_histogram_us: Option<LogHistogram>,
    /// What the team and the greedy covered, step by step.
    #[serde(default)]
    pub per_step: Vec<StepCoverage>,
    /// Each robot's figures; the report lists them with each robot's policy instead.
    #[serde(skip)]
    pub per_robot: BTreeMap<u32, RobotFigures>,
    /// Distinct weights versions, in the order they first appear.
    pub weights_versions: Vec<u32>,
    /// Steps in which robots reported more than one weights version.
    pub mixed_version_steps: u64,
    /// Lines that were not a step record (a line cut by a crash, for instance).
    #[serde(rename = "unreadable_record_lines")]
    pub unreadable_lines: u64,
    /// Every message of the run by transport: world-sim's observations and the actions it
    /// received, and the robots' neighbour messages.
    #[serde(default)]
    pub messages: Messages,
    /// What the safety layer replaced, and how close robots came.
    #[serde(default)]
    pub safety: SafetySummary,
}

/// Messages by transport, one per message and recipient; a message the network lost is
/// counted in `zenoh_sent` and in `zenoh_dropped`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Messages {
    pub iceoryx2_sent: u64,
    pub zenoh_sent: u64,
    pub zenoh_dropped: u64,
    /// The payload bytes of `zenoh_sent` (before zenoh's framing and TCP/IP headers).
    #[serde(default)]
    pub zenoh_bytes: u64,
}

impl Messages {
    fn add(&mut self, sent: tracking::MessagesSent) {
        self.iceoryx2_sent += u64::from(sent.local);
        self.zenoh_sent += u64::from(sent.network);
        self.zenoh_dropped += u64::from(sent.network_dropped);
        self.zenoh_bytes += u64::from(sent.network_bytes);
    }
}

/// One step's coverage: the team's and the centralized greedy's on the same state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct StepCoverage {
    pub step: u64,
    pub covered: u64,
    pub greedy_covered: u64,
}

/// One robot's medians (and decision p99).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RobotFigures {
    pub steps: usize,
    pub decision_p50_us: Option<f64>,
    #[serde(default)]
    pub decision_p99_us: Option<f64>,
    pub compute_p50_us: Option<f64>,
    pub wait_p50_us: Option<f64>,
}

impl Summary {
    /// Summarizes the record at `path`; a missing record is an empty run.
    pub fn from_file(path: &Path) -> Result<Summary, RecordingError> {
        let origin = path.display().to_string();
        let file = match std::fs::File::open(path) {
            Ok(file) => file,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Summary::default()),
            Err(source) => {
                return Err(RecordingError::Read {
                    path: origin,
                    source,
                });
            }
        };
        Summary::from_reader(std::io::BufReader::new(file), &origin)
    }

    /// Summarizes the record read from `reader` (`origin` names it in warnings and errors),
    /// one line at a time; lines that are not a step are left out and counted. Only a failed
    /// read is an error.
    pub fn from_reader(reader: impl BufRead, origin: &str) -> Result<Summary, RecordingError> {
        let mut lines = RecordLines::new(reader, origin, Leniency::SkipBad);
        let mut failed = None;
        let steps = lines
            .by_ref()
            .map_while(|step| step.map_err(|e| failed = Some(e)).ok());
        let mut summary = Summary::from_records(steps);
        if let Some(e) = failed {
            return Err(e);
        }
        summary.unreadable_lines = lines.skipped();
        Ok(summary)
    }

    /// Summarizes parsed steps, one at a time.
    pub fn from_records(records: impl IntoIterator<Item = StepRecord>) -> Summary {
        let mut accumulator = Accumulator::new();
        for record in records {
            accumulator.add(&record);
        }
        accumulator.finish()
    }
}

/// A summary being built, step by step: the counts so far and the histograms of every timing
/// the figures summarize (a fixed size however long the run).
#[derive(Default)]
struct Accumulator {
    summary: Summary,
    decision: Latencies,
    decision_with_neighbours: Latencies,
    decision_alone: Latencies,
    compute: Latencies,
    wait: Latencies,
    runnable: Latencies,
    decision_less_queueing: Latencies,
    team: Latencies,
    /// Each robot's decision, compute and wait times.
    by_robot: BTreeMap<u32, [Latencies; 3]>,
}

impl Accumulator {
    fn new() -> Accumulator {
        let clean = CleanPart {
            from_step: CLEAN_FROM_STEP,
            ..CleanPart::default()
        };
        let summary = Summary {
            clean,
            ..Summary::default()
        };
        Accumulator {
            summary,
            ..Accumulator::default()
        }
    }

    fn add(&mut self, r: &StepRecord) {
        let s = &mut self.summary;
        s.steps += 1;
        if r.step == 0 && r.time_unix_ns > 0 {
            s.first_step_unix_ns = Some(r.time_unix_ns);
        }
        let coverage = StepCoverage {
            step: r.step,
            covered: r.covered as u64,
            greedy_covered: r.greedy_covered as u64,
        };
        s.per_step.push(coverage);
        s.covered += coverage.covered;
        s.greedy_covered += coverage.greedy_covered;
        let missed_actions = r.missing.len() as u64;
        let missed_messages: u64 = r.robots.iter().map(|robot| u64::from(robot.missed)).sum();
        s.missed_actions += missed_actions;
        s.missed_neighbour_messages += missed_messages;
        s.first_contact_misses += r
            .robots
            .iter()
            .map(|robot| u64::from(robot.first_contacts_missed))
            .sum::<u64>();
        if r.step >= CLEAN_FROM_STEP {
            s.clean.steps += 1;
            s.clean.missed_actions += missed_actions;
            s.clean.missed_neighbour_messages += missed_messages;
        }
        s.messages.add(r.messages);
        s.safety.add(r);
        for robot in &r.robots {
            s.messages.add(robot.sent);
        }
        self.team.record(r.team_latency_us);
        self.add_robots(r);
    }

    /// The timings and weights versions of the robots that answered at step `r`.
    fn add_robots(&mut self, r: &StepRecord) {
        let mut versions_this_step: Vec<u32> = vec![];
        for robot in &r.robots {
            let mine = self.by_robot.entry(robot.id).or_default();
            for (all, own, value) in [
                (&mut self.decision, 0, robot.decision_us),
                (&mut self.compute, 1, robot.compute_us),
                (&mut self.wait, 2, robot.wait_us),
            ] {
                all.record(value);
                mine[own].record(value);
            }
            self.runnable.record(robot.runnable_us);
            self.decision_less_queueing
                .record((robot.decision_us - robot.runnable_us).max(0.0));
            match robot.neighbours {
                0 => &mut self.decision_alone,
                _ => &mut self.decision_with_neighbours,
            }
            .record(robot.decision_us);
            let version = robot.weights_version;
            if !versions_this_step.contains(&version) {
                versions_this_step.push(version);
            }
            if !self.summary.weights_versions.contains(&version) {
                self.summary.weights_versions.push(version);
            }
        }
        if versions_this_step.len() > 1 {
            self.summary.mixed_version_steps += 1;
        }
    }

    fn finish(self) -> Summary {
        let mut s = self.summary;
        s.coverage_ratio =
            (s.greedy_covered > 0).then(|| s.covered as f64 / s.greedy_covered as f64);
        s.decision_histogram_us = LogHistogram::of(&self.decision);
        s.decision_us = self.decision.quantiles();
        s.decision_with_neighbours_us = self.decision_with_neighbours.quantiles();
        s.decision_alone_us = self.decision_alone.quantiles();
        s.compute_us = self.compute.quantiles();
        s.wait_us = self.wait.quantiles();
        s.runnable_us = self.runnable.quantiles();
        s.decision_less_queueing_us = self.decision_less_queueing.quantiles();
        s.team_step_us = self.team.quantiles();
        s.per_robot = self
            .by_robot
            .into_iter()
            .map(|(id, [d, c, w])| {
                let figures = RobotFigures {
                    steps: d.count() as usize,
                    decision_p50_us: d.quantile(0.50),
                    decision_p99_us: d.quantile(0.99),
                    compute_p50_us: c.quantile(0.50),
                    wait_p50_us: w.quantile(0.50),
                };
                (id, figures)
            })
            .collect();
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::latencies::assert_within_precision;

    /// Three steps as world-sim writes them (robot 1 missed step 1's deadline), a blank line,
    /// and a fourth cut by a crash.
    const RECORD: &str = r#"{"step": 0, "covered": 40, "greedy_covered": 50, "missing": [], "late": 0, "team_latency_us": 300, "actions": [1, 2], "robots": [{"id": 0, "decision_us": 10, "compute_us": 4, "wait_us": 6, "weights_version": 1, "neighbours": 1, "missed": 2}, {"id": 1, "decision_us": 20, "compute_us": 5, "wait_us": 15, "weights_version": 1, "neighbours": 1, "missed": 0}]}
{"step": 1, "covered": 45, "greedy_covered": 50, "missing": [1], "late": 0, "team_latency_us": 900, "actions": [3, 0], "robots": [{"id": 0, "decision_us": 30, "compute_us": 6, "wait_us": 24, "weights_version": 1, "neighbours": 1, "missed": 3}]}

{"step": 2, "covered": 50, "greedy_covered": 50, "missing": [], "late": 1, "team_latency_us": 600, "actions": [0, 0], "robots": [{"id": 0, "decision_us": 40, "compute_us": 7, "wait_us": 33, "runnable_us": 10, "weights_version": 2, "neighbours": 1, "missed": 0}, {"id": 1, "decision_us": 50, "compute_us": 8, "wait_us": 42, "runnable_us": 45, "weights_version": 2, "neighbours": 1, "missed": 0}]}
{"step": 3, "covered": 4"#;

    fn summarize(text: &str) -> Summary {
        Summary::from_reader(text.as_bytes(), "r.jsonl").unwrap()
    }

    #[test]
    fn handwritten_record() {
        let s = summarize(RECORD);
        assert_eq!(s.steps, 3);
        assert_eq!((s.covered, s.greedy_covered), (135, 150));
        assert_eq!(s.coverage_ratio, Some(0.9));
        assert_eq!(s.missed_actions, 1);
        assert_eq!(s.missed_neighbour_messages, 5);
        assert_eq!(
            s.clean,
            CleanPart {
                from_step: 1,
                steps: 2,
                missed_actions: 1,
                missed_neighbour_messages: 3,
            }
        );
        assert_eq!(s.unreadable_lines, 1, "the cut last line");
        // decisions 10, 20, 30, 40, 50: p50 rank 3, p90 and p99 rank 5.
        let d = s.decision_us.unwrap();
        assert_within_precision(&[d.p50, d.p90, d.p99], &[30.0, 50.0, 50.0]);
        assert_eq!((d.max, d.count), (50.0, 5));
        let c = s.compute_us.unwrap();
        assert_within_precision(&[c.p50], &[6.0]);
        assert_eq!(c.max, 8.0);
        let w = s.wait_us.unwrap();
        assert_within_precision(&[w.p50], &[24.0]);
        assert_eq!(w.max, 42.0);
        // Queued for a CPU 0 (unmeasured), 0, 0, 10, 45; less it, the decisions are 10, 20,
        // 30, 30, 5.
        let r = s.runnable_us.unwrap();
        assert_eq!((r.p50, r.max), (0.0, 45.0));
        let own = s.decision_less_queueing_us.unwrap();
        assert_within_precision(&[own.p50, own.max], &[20.0, 30.0]);
        // team 300, 900, 600: p50 rank 2 of sorted 300, 600, 900.
        let t = s.team_step_us.unwrap();
        assert_within_precision(&[t.p50, t.p90], &[600.0, 900.0]);
        assert_eq!(t.max, 900.0);
        assert_eq!(s.weights_versions, [1, 2]);
        assert_eq!(s.mixed_version_steps, 0);
        // robot 0: 10, 30, 40 -> 30; robot 1: 20, 50 -> 20.
        let robot = |id: u32| &s.per_robot[&id];
        assert_within_precision(&[robot(0).decision_p50_us.unwrap()], &[30.0]);
        assert_eq!(s.per_robot[&0].steps, 3);
        assert_within_precision(&[robot(1).decision_p50_us.unwrap()], &[20.0]);
        assert_eq!(s.per_robot[&1].steps, 2);
        assert_within_precision(&[robot(0).decision_p99_us.unwrap()], &[40.0]);
        let per_step: Vec<(u64, u64, u64)> = s
            .per_step
            .iter()
            .map(|c| (c.step, c.covered, c.greedy_covered))
            .collect();
        assert_eq!(per_step, [(0, 40, 50), (1, 45, 50), (2, 50, 50)]);
        assert_eq!(s.decision_histogram_us.unwrap().count(), 5);
    }

    #[test]
    fn a_step_with_two_versions_is_counted() {
        let line = r#"{"step": 0, "covered": 1, "greedy_covered": 1, "missing": [], "late": 0, "team_latency_us": 1, "actions": [0, 0], "robots": [{"id": 0, "decision_us": 1, "compute_us": 1, "wait_us": 0, "weights_version": 1, "neighbours": 0, "missed": 0}, {"id": 1, "decision_us": 1, "compute_us": 1, "wait_us": 0, "weights_version": 2, "neighbours": 0, "missed": 0}]}"#;
        assert_eq!(summarize(line).mixed_version_steps, 1);
    }

    #[test]
    fn decisions_with_and_without_neighbours_are_summarized_apart() {
        let robot = |id: u32, decision: f64, neighbours: u32| {
            format!(
                r#"{{"id": {id}, "decision_us": {decision}, "compute_us": 1, "wait_us": 0, "weights_version": 1, "neighbours": {neighbours}, "missed": 0}}"#
            )
        };
        let robots = [
            robot(0, 200.0, 1),
            robot(1, 10.0, 0),
            robot(2, 300.0, 2),
            robot(3, 20.0, 0),
            robot(4, 400.0, 1),
        ];
        let line = format!(
            r#"{{"step": 0, "covered": 1, "greedy_covered": 1, "missing": [], "late": 0, "team_latency_us": 1, "actions": [0, 0, 0, 0, 0], "robots": [{}]}}"#,
            robots.join(", ")
        );
        let s = summarize(&line);
        let talking = s.decision_with_neighbours_us.unwrap();
        assert_eq!(talking.count, 3);
        assert_within_precision(&[talking.p50], &[300.0]);
        let alone = s.decision_alone_us.unwrap();
        assert_eq!((alone.count, alone.max), (2, 20.0));
        assert_within_precision(&[alone.p50], &[10.0]);
        assert_within_precision(&[s.decision_us.unwrap().p50], &[200.0]);
    }

    #[test]
    fn empty_record_has_no_figures() {
        let s = summarize("");
        assert_eq!(s.steps, 0);
        assert_eq!(s.coverage_ratio, None);
        assert_eq!(s.decision_us, None);
    }

    #[test]
    fn missing_file_is_an_empty_run() {
        let s = Summary::from_file(Path::new("/nonexistent/record.jsonl")).unwrap();
        assert_eq!(s, Summary::default());
    }
}
