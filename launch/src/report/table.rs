//! The report as the table printed at the end of a run.

use super::Report;
use super::latencies::Quantiles;
use crate::run::Death;
use std::fmt::Write as _;

/// A line per robot death, as the tables print them.
pub(super) fn write_deaths(out: &mut String, deaths: &[Death]) {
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

/// How a run ended, and why when it did not complete: `interrupted (got SIGINT)`.
pub(super) fn ended(end: &str, reason: &Option<String>) -> String {
    match reason {
        Some(reason) => format!("{end} ({reason})"),
        None => end.to_owned(),
    }
}

impl Report {
    /// The human summary printed at the end of a run.
    pub fn table(&self) -> String {
        let mut out = String::new();
        self.write_outcome(&mut out);
        let m = &self.summary.messages;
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
        let s = &self.summary;
        let _ = writeln!(
            out,
            "run {}: {} robots, policy {}, scenario {}, {} of {} steps, {}",
            self.run,
            self.robots,
            self.policies.join("+"),
            self.scenario,
            self.summary.steps,
            self.steps_requested,
            ended(&self.end, &self.end_reason)
        );
        let coverage = match self.summary.coverage_ratio {
            Some(r) => format!(
                "{:.3} of greedy ({} / {} targets)",
                r, self.summary.covered, self.summary.greedy_covered
            ),
            None => "n/a".into(),
        };
        let _ = writeln!(out, "coverage        {coverage}");
        let _ = writeln!(out, "{}", s.safety.line(self.safety_rules_off));
        let _ = writeln!(
            out,
            "missed actions  {} ({} from step {} on; {} neighbour messages late, {} first contacts{})",
            s.missed_actions,
            s.clean.missed_actions,
            s.clean.from_step,
            s.missed_neighbour_messages,
            s.first_contact_misses,
            self.hop_deadline_us
                .map(|us| format!("; hop deadline {} ms", us / 1000))
                .unwrap_or_default()
                + &self
                    .wake_limit
                    .map(|w| format!("; woken {w} deciding at a time"))
                    .unwrap_or_default()
        );
        let versions: Vec<String> = s.weights_versions.iter().map(|v| v.to_string()).collect();
        let _ = writeln!(
            out,
            "weights         {}{}",
            if versions.is_empty() {
                "n/a".into()
            } else {
                versions.join(", ")
            },
            if s.mixed_version_steps > 0 {
                format!(" ({} steps mixed versions)", s.mixed_version_steps)
            } else {
                String::new()
            }
        );
    }

    /// The table's latency figures, one line per measure.
    fn write_latencies(&self, out: &mut String) {
        let s = &self.summary;
        let measuring = match self.measure {
            crate::plan::Measure::Latency => {
                "measuring latency: at most one robot deciding per core"
            }
            crate::plan::Measure::Team => "measuring the team: every robot woken at once",
        };
        let _ = writeln!(
            out,
            "latency (us)            {:>10} {:>10} {:>10} {:>10}   {measuring}",
            "p50", "p90", "p99", "max"
        );
        // The share of the robot-steps each kind of decision is: the overall median falls in
        // the more common kind, and the two differ tenfold on a crowded host.
        let share = |q: &Option<Quantiles>| {
            let all = s.decision_us.as_ref().map_or(0, |d| d.count).max(1);
            q.as_ref().map_or(String::new(), |q| {
                format!(" {:.0} %", 100.0 * q.count as f64 / all as f64)
            })
        };
        let with_neighbours = format!("  with neighbours{}", share(&s.decision_with_neighbours_us));
        let alone = format!("  alone{}", share(&s.decision_alone_us));
        for (name, q) in [
            ("decision (per robot)", &s.decision_us),
            (with_neighbours.as_str(), &s.decision_with_neighbours_us),
            (alone.as_str(), &s.decision_alone_us),
            ("compute", &s.compute_us),
            ("waiting on neighbours", &s.wait_us),
            ("queued for a CPU", &s.runnable_us),
            ("decision less queueing", &s.decision_less_queueing_us),
            ("team step", &s.team_step_us),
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
        if let Some(f) = &self.floor {
            let over = f.with_neighbours_over_floor.map_or(String::new(), |r| {
                format!("; with neighbours p50 {r:.2}x it")
            });
            let _ = writeln!(
                out,
                "  floor {:.1} us: compute {:.1} + {} exchanges x hop {:.1} (an idle receiver, \
                 this host, after the run){over}",
                f.floor_us, f.compute_us, f.exchanges, f.hop_us
            );
        }
    }
}
