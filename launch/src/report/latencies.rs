//! Percentiles. A run's latencies (every decision of every robot, at every step) are summarized
//! through an HDR histogram ([`Latencies`], the maintained `hdrhistogram` crate): it holds a
//! fixed amount of memory per measure however long the run, where keeping every value for
//! exact percentiles grew the launcher by about 1 kB a step for 20 robots. The median of the
//! robots' memory, over one value per robot, stays exact ([`nearest_rank`]).
//!
//! Measured, summarizing a record (the launcher's peak RSS gained): 20 robots x 20,000 steps
//! +24.7 MB with every value kept, +5.1 MB with histograms; 100 robots x 20,000 steps
//! +111 MB, +21 MB. A short run of many robots costs more than before (100 robots x 200
//! steps +1.6 MB, +20 MB: three histograms of about 60 kB per robot), but that is a bound,
//! where the values kept grew with the run's length; the histograms cost less than the
//! values from about 3,500 steps on, whatever the team size.

use hdrhistogram::Histogram;
use serde::{Deserialize, Serialize};

/// The `p`-th percentile (0..=100) of ascending `sorted` by nearest rank: the smallest
/// value such that at least `p` % of the values are at most it. `None` when empty.
pub fn nearest_rank(sorted: &[f64], p: f64) -> Option<f64> {
    assert!((0.0..=100.0).contains(&p), "percentile {p} outside 0..=100");
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    // p * n is exact for the integer percentiles used here, so the ceiling is too.
    let rank = ((p * n as f64) / 100.0).ceil() as usize;
    Some(sorted[rank.clamp(1, n) - 1])
}

/// Significant decimal digits the latency histograms keep. hdrhistogram states that with 3
/// "value quantization within the range will thus be no larger than 1/1,000th (or 0.1%) of
/// any value": a reported percentile is the value at its nearest rank to within
/// [`RELATIVE_PRECISION`]. Values are recorded in nanoseconds, so a latency below 2 µs is kept
/// to the nanosecond and every other one to better than 0.1 %.
pub const SIGNIFICANT_FIGURES: u8 = 3;

/// How far a reported percentile may be from the value at its rank, relative to that value:
/// the histogram's stated precision at [`SIGNIFICANT_FIGURES`].
pub const RELATIVE_PRECISION: f64 = 1e-3;

const NS_PER_US: f64 = 1000.0;

/// One measure's latencies, in microseconds, as a histogram of nanoseconds.
#[derive(Clone, Debug)]
pub struct Latencies {
    /// Values in nanoseconds; resized as larger values come.
    histogram: Histogram<u32>,
    /// The largest value, exactly.
    max_us: f64,
}

impl Default for Latencies {
    fn default() -> Latencies {
        Latencies {
            histogram: Histogram::new(SIGNIFICANT_FIGURES)
                .expect("3 significant figures is within hdrhistogram's 0..=5"),
            max_us: 0.0,
        }
    }
}

impl Latencies {
    /// Adds one value in microseconds; a negative one counts as 0, and one that is not a
    /// number (or infinite) is no measurement and left out.
    pub fn record(&mut self, us: f64) {
        if !us.is_finite() {
            return;
        }
        let us = us.max(0.0);
        // `as` saturates: a value beyond what the histogram can grow to is clamped into it.
        let ns = (us * NS_PER_US).round() as u64;
        if self.histogram.record(ns).is_err() {
            self.histogram.saturating_record(ns);
        }
        self.max_us = self.max_us.max(us);
    }

    /// Number of values recorded.
    pub fn count(&self) -> u64 {
        self.histogram.len()
    }

    /// The value at `quantile` (0..=1) by nearest rank, to within [`RELATIVE_PRECISION`]
    /// (never above the largest value); `None` when there are none.
    pub fn quantile(&self, quantile: f64) -> Option<f64> {
        if self.histogram.is_empty() {
            return None;
        }
        let ns = self.histogram.value_at_quantile(quantile);
        Some((ns as f64 / NS_PER_US).min(self.max_us))
    }

    /// The reported figures; `None` when there are no values.
    pub fn quantiles(&self) -> Option<Quantiles> {
        Some(Quantiles {
            p50: self.quantile(0.50)?,
            p90: self.quantile(0.90)?,
            p99: self.quantile(0.99)?,
            max: self.max_us,
            count: self.count() as usize,
        })
    }

    /// The distinct values recorded, each as the middle of its histogram bucket in
    /// microseconds, with its count; ascending.
    pub fn recorded(&self) -> impl Iterator<Item = (f64, u64)> + '_ {
        self.histogram.iter_recorded().map(|v| {
            let ns = self.histogram.median_equivalent(v.value_iterated_to());
            (ns as f64 / NS_PER_US, u64::from(v.count_at_value()))
        })
    }
}

/// The latency figures reported for one measure (p50, p90 and p99 to within
/// [`RELATIVE_PRECISION`]; `max` exact).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quantiles {
    pub p50: f64,
    pub p90: f64,
    pub p99: f64,
    pub max: f64,
    /// How many values they summarize.
    pub count: usize,
}

impl Quantiles {
    /// Summarizes `values` (any order); `None` when there are none.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Quantiles> {
        let mut latencies = Latencies::default();
        for v in values {
            latencies.record(v);
        }
        latencies.quantiles()
    }
}

/// Asserts that each `reported` percentile is the `measured` value at its rank, to within the
/// histogram's stated precision ([`RELATIVE_PRECISION`]).
#[cfg(test)]
#[track_caller]
pub(crate) fn assert_within_precision(reported: &[f64], measured: &[f64]) {
    assert_eq!(reported.len(), measured.len());
    for (&r, &m) in reported.iter().zip(measured) {
        assert!(
            (r - m).abs() <= RELATIVE_PRECISION * m.abs(),
            "reported {reported:?}, measured {measured:?}: {r} is not {m} to within {RELATIVE_PRECISION}"
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ascending(n: usize) -> Vec<f64> {
        (1..=n).map(|v| v as f64).collect()
    }

    #[test]
    fn empty_has_no_percentile() {
        assert_eq!(nearest_rank(&[], 50.0), None);
        assert_eq!(Quantiles::of(vec![]), None);
    }

    #[test]
    fn single_value_is_every_percentile() {
        for p in [0.0, 1.0, 50.0, 99.0, 100.0] {
            assert_eq!(nearest_rank(&[7.0], p), Some(7.0));
        }
    }

    #[test]
    fn hand_computed_ten_values() {
        // 1..=10: rank = ceil(p/100 * 10).
        let v = ascending(10);
        assert_eq!(nearest_rank(&v, 0.0), Some(1.0));
        assert_eq!(nearest_rank(&v, 10.0), Some(1.0));
        assert_eq!(nearest_rank(&v, 11.0), Some(2.0));
        assert_eq!(nearest_rank(&v, 50.0), Some(5.0));
        assert_eq!(nearest_rank(&v, 90.0), Some(9.0));
        assert_eq!(nearest_rank(&v, 99.0), Some(10.0));
        assert_eq!(nearest_rank(&v, 100.0), Some(10.0));
    }

    #[test]
    fn hand_computed_classic_example() {
        // Wikipedia's nearest-rank example: 15, 20, 35, 40, 50.
        let v = [15.0, 20.0, 35.0, 40.0, 50.0];
        assert_eq!(nearest_rank(&v, 5.0), Some(15.0));
        assert_eq!(nearest_rank(&v, 30.0), Some(20.0));
        assert_eq!(nearest_rank(&v, 40.0), Some(20.0));
        assert_eq!(nearest_rank(&v, 50.0), Some(35.0));
        assert_eq!(nearest_rank(&v, 100.0), Some(50.0));
    }

    #[test]
    fn exact_boundaries_do_not_round_up() {
        // 7 % of 100 values is rank 7 exactly; a float 0.07 * 100 would give 7.000000000000001.
        let v = ascending(100);
        assert_eq!(nearest_rank(&v, 7.0), Some(7.0));
        assert_eq!(nearest_rank(&v, 99.0), Some(99.0));
        assert_eq!(nearest_rank(&ascending(1000), 99.0), Some(990.0));
    }

    #[test]
    fn odd_count_median_is_the_middle() {
        assert_eq!(nearest_rank(&ascending(7), 50.0), Some(4.0));
        assert_eq!(nearest_rank(&ascending(7), 99.0), Some(7.0));
    }

    #[test]
    fn quantiles_sort_their_input() {
        let q = Quantiles::of(vec![30.0, 10.0, 20.0, 40.0]).unwrap();
        assert_within_precision(&[q.p50, q.p90, q.p99], &[20.0, 40.0, 40.0]);
        assert_eq!(q.max, 40.0);
        assert_eq!(q.count, 4);
    }

    #[test]
    #[should_panic(expected = "outside")]
    fn percentile_above_100_is_a_bug() {
        nearest_rank(&[1.0], 101.0);
    }

    #[test]
    fn latencies_are_the_nearest_rank_to_within_the_stated_precision() {
        // Values from 0.5 µs to about 40 ms, spread over the decades latencies take.
        let values: Vec<f64> = (0..20_000)
            .map(|i| 0.5 * 1.0006f64.powi(i) + f64::from(i % 7) * 0.01)
            .collect();
        let mut sorted = values.clone();
        sorted.sort_by(f64::total_cmp);
        let q = Quantiles::of(values).unwrap();
        let exact = [50.0, 90.0, 99.0].map(|p| nearest_rank(&sorted, p).unwrap());
        assert_within_precision(&[q.p50, q.p90, q.p99], &exact);
        assert_eq!(q.max, *sorted.last().unwrap());
        assert_eq!(q.count, 20_000);
    }

    #[test]
    fn sub_microsecond_latencies_keep_their_nanoseconds() {
        let q = Quantiles::of([0.25, 0.5, 1.75]).unwrap();
        assert_eq!((q.p50, q.p99, q.max), (0.5, 1.75, 1.75));
    }
}
