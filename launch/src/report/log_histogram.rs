//! Log-spaced histograms: a latency distribution small enough to keep in a report, with
//! the same relative resolution at 50 µs as at 50 ms. Binned from the run's HDR histogram
//! ([`Latencies`]), whose buckets (0.1 %) are far finer than these bins (12 %).

use crate::report::latencies::Latencies;
use serde::{Deserialize, Serialize};

/// Counts of values in bins of equal width on a log scale.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogHistogram {
    /// Bins per factor of ten.
    pub bins_per_decade: u32,
    /// Bin `i` holds values in `[10^((first_bin + i) / bins_per_decade),
    /// 10^((first_bin + i + 1) / bins_per_decade))`.
    pub first_bin: i32,
    pub counts: Vec<u64>,
}

/// Resolution of the reported histograms: about 12 % per bin.
pub const BINS_PER_DECADE: u32 = 20;

/// Values below this are counted in its bin (a latency of 0 has no logarithm).
const SMALLEST: f64 = 1e-3;

impl LogHistogram {
    /// The histogram of `latencies` from the lowest to the highest non-empty bin; `None` when
    /// there are none.
    pub fn of(latencies: &Latencies) -> Option<LogHistogram> {
        let bins_per_decade = BINS_PER_DECADE;
        let bin = |v: f64| (v.max(SMALLEST).log10() * f64::from(bins_per_decade)).floor() as i32;
        let bins: Vec<(i32, u64)> = latencies.recorded().map(|(v, n)| (bin(v), n)).collect();
        // Ascending values, so ascending bins.
        let (lo, hi) = (bins.first()?.0, bins.last()?.0);
        let mut counts = vec![0u64; (hi - lo + 1) as usize];
        for (b, n) in bins {
            counts[(b - lo) as usize] += n;
        }
        Some(LogHistogram {
            bins_per_decade,
            first_bin: lo,
            counts,
        })
    }

    /// The lower and upper edge of bin `i`.
    pub fn edges(&self, i: usize) -> (f64, f64) {
        let edge = |k: i32| 10f64.powf(f64::from(k) / f64::from(self.bins_per_decade));
        let k = self.first_bin + i as i32;
        (edge(k), edge(k + 1))
    }

    /// Number of values counted.
    pub fn count(&self) -> u64 {
        self.counts.iter().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn latencies(values: &[f64]) -> Latencies {
        let mut latencies = Latencies::default();
        for &v in values {
            latencies.record(v);
        }
        latencies
    }

    #[test]
    fn values_land_in_the_bin_whose_edges_hold_them() {
        let values = [1.0, 1.1, 10.0, 95.0, 1000.0, 0.0];
        let h = LogHistogram::of(&latencies(&values)).unwrap();
        assert_eq!(h.count(), 6);
        for v in values {
            let i = (0..h.counts.len())
                .find(|&i| {
                    let (lo, hi) = h.edges(i);
                    v.max(SMALLEST) >= lo * (1.0 - 1e-12) && v.max(SMALLEST) < hi
                })
                .unwrap_or_else(|| panic!("{v} in no bin"));
            assert!(h.counts[i] > 0);
        }
        // 1.0 and 1.1 share the bin [1, 10^(1/20) = 1.122).
        assert_eq!(h.edges(0).0, 10f64.powf(-3.0));
        let one = (-h.first_bin) as usize;
        assert_eq!(h.counts[one], 2);
        assert_eq!(*h.counts.last().unwrap(), 1);
    }

    #[test]
    fn no_values_no_histogram() {
        assert_eq!(LogHistogram::of(&latencies(&[])), None);
        assert_eq!(LogHistogram::of(&latencies(&[f64::NAN])), None);
    }
}
