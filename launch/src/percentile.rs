//! Nearest-rank percentiles: every reported figure is a value that was actually measured,
//! never an interpolation between two.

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

/// The latency figures reported for one measure.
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
    pub fn of(mut values: Vec<f64>) -> Option<Quantiles> {
        values.sort_by(f64::total_cmp);
        Some(Quantiles {
            p50: nearest_rank(&values, 50.0)?,
            p90: nearest_rank(&values, 90.0)?,
            p99: nearest_rank(&values, 99.0)?,
            max: *values.last()?,
            count: values.len(),
        })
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
        assert_eq!(q.p50, 20.0);
        assert_eq!(q.p90, 40.0);
        assert_eq!(q.p99, 40.0);
        assert_eq!(q.max, 40.0);
        assert_eq!(q.count, 4);
    }

    #[test]
    #[should_panic(expected = "outside")]
    fn percentile_above_100_is_a_bug() {
        nearest_rank(&[1.0], 101.0);
    }
}
