//! The memory part of the report's table: one line of what supervision sampled
//! ([`MemoryReport`]).

use crate::report::latencies::nearest_rank;
use crate::run::memory::{MemoryReport, MemoryTrack};
use std::fmt::Write as _;

impl MemoryReport {
    /// The one summary line: RSS first→last of world-sim, of the median robot and of the
    /// launcher, and the largest private growth.
    pub fn line(&self) -> String {
        if let Some(reason) = &self.not_sampled {
            return format!("not sampled ({reason})");
        }
        let first_last =
            |first: u64, last: u64| format!("{}→{}", megabytes(first), megabytes(last));
        let mut parts = Vec::new();
        if let Some(t) = &self.world_sim {
            parts.push(format!(
                "world-sim {}",
                first_last(t.first.usage.rss_kb, t.last.usage.rss_kb)
            ));
        }
        if !self.robots.is_empty() {
            let median = |pick: fn(&MemoryTrack) -> u64| {
                let mut values: Vec<f64> =
                    self.robots.iter().map(|r| pick(&r.track) as f64).collect();
                values.sort_by(f64::total_cmp);
                nearest_rank(&values, 50.0).map_or(0, |v| v as u64)
            };
            let first = median(|t| t.first.usage.rss_kb);
            let last = median(|t| t.last.usage.rss_kb);
            parts.push(format!("robots (median) {}", first_last(first, last)));
        }
        if let Some(t) = &self.launcher {
            let peak = self
                .launcher_peak_kb
                .map(|kb| format!(" (peak {})", megabytes(kb)))
                .unwrap_or_default();
            let first_last = first_last(t.first.usage.rss_kb, t.last.usage.rss_kb);
            parts.push(format!("launcher {first_last}{peak}"));
        }
        let mut out = format!("{} MB RSS", parts.join(", "));
        if let Some((at, growth)) = self.largest_private_growth() {
            let _ = write!(out, "; largest private growth {growth:+} kB ({at})");
        }
        out
    }
}

/// kB as MB with one decimal.
fn megabytes(kb: u64) -> String {
    format!("{:.1}", kb as f64 / 1024.0)
}
