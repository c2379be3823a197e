//! The numbers of a comparison: per (team size, policy) rows, their average over sizes, the
//! JSON report and its plain-text tables.

use super::policy::Policy;
use serde::{Deserialize, Serialize};

/// What a comparison's rows were measured on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Independent random instances, one decision each (reports without `mode` are these).
    #[default]
    Static,
    /// Whole episodes, each policy on the states its own moves lead to.
    Episode,
}

/// One (team size, policy) row of a comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    #[serde(default)]
    pub mode: Mode,
    pub robots: usize,
    pub planner: String,
    /// Instances, or episodes in [`Mode::Episode`].
    pub trials: usize,
    pub mean_covered: f64,
    /// Sample standard deviation of the targets covered.
    pub std_covered: f64,
    /// Half-width of the 95 % confidence interval of `mean_covered`.
    pub ci95_covered: f64,
    /// `mean_covered` over greedy's mean on the same instances (in [`Mode::Episode`], the
    /// ratio of sums over the states the policy visited: `mean_covered` is per step).
    pub ratio_to_greedy: f64,
    /// In [`Mode::Episode`], the 95 % half-width of the per-episode ratios' mean.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ratio_ci95: Option<f64>,
    /// Per decision (per step in [`Mode::Episode`]).
    pub mean_seconds: f64,
    pub median_seconds: f64,
    pub max_seconds: f64,
}

/// A policy's rows averaged over the team sizes, the paper's small-scale figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AverageRow {
    #[serde(default)]
    pub mode: Mode,
    pub planner: String,
    /// The team sizes averaged over.
    pub robots: Vec<usize>,
    /// Mean over team sizes of `mean_covered`.
    pub mean_covered: f64,
    /// 95 % half-width of that mean (independent instances across sizes).
    pub ci95_covered: f64,
    /// This row's `mean_covered` over greedy's.
    pub ratio_to_greedy: f64,
    /// Mean over team sizes of `mean_seconds`.
    pub mean_seconds: f64,
}

/// A whole comparison: the JSON written by `world-sim compare --json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub scenario: String,
    pub trials: usize,
    pub seed: u64,
    /// Steps per episode in [`Mode::Episode`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<u64>,
    /// One row per (team size, policy), sizes in the order asked, policies in the order given.
    pub rows: Vec<Row>,
    /// One row per policy, over all team sizes.
    pub average: Vec<AverageRow>,
}

/// Running sums of one policy at one team size.
#[derive(Default)]
pub(super) struct Tally {
    pub(super) covered: Vec<f64>,
    pub(super) seconds: Vec<f64>,
}

impl Tally {
    fn mean(&self) -> f64 {
        self.covered.iter().sum::<f64>() / self.covered.len() as f64
    }

    fn std(&self) -> f64 {
        let n = self.covered.len();
        if n < 2 {
            return 0.0;
        }
        let m = self.mean();
        (self.covered.iter().map(|c| (c - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    }

    pub(super) fn row(mut self, robots: usize, planner: &str, greedy_mean: f64) -> Row {
        let trials = self.covered.len();
        let (mean, std) = (self.mean(), self.std());
        self.seconds.sort_by(f64::total_cmp);
        Row {
            mode: Mode::Static,
            robots,
            planner: planner.to_owned(),
            trials,
            mean_covered: mean,
            std_covered: std,
            ci95_covered: 1.96 * std / (trials as f64).sqrt(),
            ratio_to_greedy: ratio(mean, greedy_mean),
            ratio_ci95: None,
            mean_seconds: self.seconds.iter().sum::<f64>() / self.seconds.len().max(1) as f64,
            median_seconds: median(&self.seconds),
            max_seconds: self.seconds.last().copied().unwrap_or(0.0),
        }
    }
}

pub(super) fn ratio(x: f64, reference: f64) -> f64 {
    if reference == 0.0 {
        if x == 0.0 { 1.0 } else { f64::INFINITY }
    } else {
        x / reference
    }
}

fn median(sorted: &[f64]) -> f64 {
    match sorted.len() {
        0 => 0.0,
        n if n % 2 == 1 => sorted[n / 2],
        n => (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0,
    }
}

/// `greedy_means[k]`: greedy's mean at team size `sizes[k]`.
pub(super) fn average_rows(
    sizes: &[usize],
    greedy_means: &[f64],
    policies: &[&mut dyn Policy],
    rows: &[Row],
) -> Vec<AverageRow> {
    let k = sizes.len() as f64;
    let greedy_average = greedy_means.iter().sum::<f64>() / k;
    policies
        .iter()
        .map(|p| {
            let mine: Vec<&Row> = rows.iter().filter(|r| r.planner == p.name()).collect();
            let mean = mine.iter().map(|r| r.mean_covered).sum::<f64>() / k;
            let var_of_mean = mine
                .iter()
                .map(|r| (r.ci95_covered / 1.96).powi(2))
                .sum::<f64>()
                / (k * k);
            AverageRow {
                mode: Mode::Static,
                planner: p.name().to_owned(),
                robots: sizes.to_vec(),
                mean_covered: mean,
                ci95_covered: 1.96 * var_of_mean.sqrt(),
                ratio_to_greedy: ratio(mean, greedy_average),
                mean_seconds: mine.iter().map(|r| r.mean_seconds).sum::<f64>() / k,
            }
        })
        .collect()
}

impl Report {
    /// The report as plain-text tables: one per team size, then the average over sizes.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut out = String::new();
        let header = format!(
            "{:<10} {:>18} {:>9} {:>12} {:>12}\n",
            "planner", "covered (±95%)", "/greedy", "mean time", "median time"
        );
        let mut sizes: Vec<usize> = Vec::new();
        for r in &self.rows {
            if !sizes.contains(&r.robots) {
                sizes.push(r.robots);
            }
        }
        for n in &sizes {
            let what = match self.steps {
                Some(steps) => format!("{} episodes of {steps} steps", self.trials),
                None => format!("{} instances", self.trials),
            };
            let _ = writeln!(out, "N = {n}, {what} ({})", self.scenario);
            out.push_str(&header);
            for r in self.rows.iter().filter(|r| r.robots == *n) {
                let _ = writeln!(
                    out,
                    "{} {:>12} {:>12}",
                    quality(
                        &r.planner,
                        r.mean_covered,
                        r.ci95_covered,
                        r.ratio_to_greedy
                    ),
                    seconds(r.mean_seconds),
                    seconds(r.median_seconds)
                );
            }
            out.push('\n');
        }
        let shown: Vec<String> = sizes.iter().map(usize::to_string).collect();
        let _ = writeln!(out, "average over N = {}", shown.join(", "));
        let _ = writeln!(
            out,
            "{:<10} {:>18} {:>9} {:>12}",
            "planner", "covered (±95%)", "/greedy", "mean time"
        );
        for a in &self.average {
            let _ = writeln!(
                out,
                "{} {:>12}",
                quality(
                    &a.planner,
                    a.mean_covered,
                    a.ci95_covered,
                    a.ratio_to_greedy
                ),
                seconds(a.mean_seconds)
            );
        }
        out
    }
}

/// A table line's planner, covered (± its 95 % half-width) and ratio to greedy columns.
fn quality(planner: &str, mean: f64, ci95: f64, ratio: f64) -> String {
    format!(
        "{:<10} {:>18} {:>9.3}",
        planner,
        format!("{mean:.2} ± {ci95:.2}"),
        ratio
    )
}

/// A duration in seconds, in the unit that keeps three significant digits readable.
fn seconds(s: f64) -> String {
    if s >= 1.0 {
        format!("{s:.3} s")
    } else if s >= 1e-3 {
        format!("{:.3} ms", s * 1e3)
    } else {
        format!("{:.2} µs", s * 1e6)
    }
}
