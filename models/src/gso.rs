//! The graph shift operator `S`: how much robot `i` weighs neighbour `j`'s vector.
//!
//! A rule is usable at run time only if robot `i` can compute `s_ij` from what it knows: its
//! own degree (it counts its neighbours) and what `j` puts in its message (`j`'s degree, and
//! its vector, from which [`GsoRule::Attention`] computes a learned weight). The public code's scaling by the adjacency's largest eigenvalue needs the whole team's graph,
//! so it is not offered. The diagonal is zero: the filter's tap `S^0 = I` carries the robot's
//! own vector.

use serde::{Deserialize, Serialize};
use tracking::graph::CommGraph;

/// A locally computable graph shift operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GsoRule {
    /// `s_ij = 1` for neighbours: sums, so magnitudes grow with the degree.
    Binary,
    /// `s_ij = 1 / d_i`: the mean of the neighbours' vectors. Needs only the own degree.
    Mean,
    /// `s_ij = 1 / sqrt(d_i d_j)`: the symmetric normalization, spectral radius at most 1.
    /// Needs the neighbour's degree, which it sends with its vector.
    Symmetric,
    /// Learned attention over the neighbours: per filter,
    /// `s_ij = softmax_j(leaky_relu(a . x_i + c . x_j))` over `i`'s neighbours, with `a` and
    /// `c` learned and `x` the filter's input, which is what every neighbour sends at the
    /// filter's first hop. The weights depend on what the robots know, not only on the
    /// graph; [`GsoRule::dense`] and [`GsoRule::weight`] give the mask (1 for a neighbour)
    /// the network computes them on.
    Attention,
}

/// Slope of the leaky ReLU of [`GsoRule::Attention`]'s scores for negative values.
pub const ATTENTION_SLOPE: f32 = 0.2;

impl GsoRule {
    /// Every rule, for command lines and tests.
    pub const ALL: [GsoRule; 4] = [
        GsoRule::Binary,
        GsoRule::Mean,
        GsoRule::Symmetric,
        GsoRule::Attention,
    ];

    /// Weight robot `i` (degree `own_degree`) gives neighbour `j` (degree
    /// `neighbour_degree`). Degrees of linked robots are at least 1; a zero is treated as 1
    /// so that a malformed message cannot produce an infinity.
    pub fn weight(self, own_degree: u32, neighbour_degree: u32) -> f32 {
        match self {
            GsoRule::Binary | GsoRule::Attention => 1.0,
            GsoRule::Mean => 1.0 / own_degree.max(1) as f32,
            GsoRule::Symmetric => {
                1.0 / ((own_degree.max(1) as f32) * (neighbour_degree.max(1) as f32)).sqrt()
            }
        }
    }

    /// The dense `N x N` operator of a team, row-major (`s[i * n + j]`), from its neighbour
    /// lists, with the same weights each robot computes for itself (for a learned rule, the
    /// mask of neighbours).
    pub fn dense(self, graph: &CommGraph) -> Vec<f32> {
        let n = graph.len();
        let mut s = vec![0.0; n * n];
        for i in 0..n {
            let di = graph.neighbours(i).len() as u32;
            for &j in graph.neighbours(i) {
                let dj = graph.neighbours(j as usize).len() as u32;
                s[i * n + j as usize] = self.weight(di, dj);
            }
        }
        s
    }

    /// Whether the network learns the weights (per filter, from the vectors exchanged).
    pub fn is_learned(self) -> bool {
        self == GsoRule::Attention
    }

    /// Lower-case name, as in manifests and on command lines.
    pub fn name(self) -> &'static str {
        match self {
            GsoRule::Binary => "binary",
            GsoRule::Mean => "mean",
            GsoRule::Symmetric => "symmetric",
            GsoRule::Attention => "attention",
        }
    }

    /// The rule called `name`.
    pub fn from_name(name: &str) -> Option<GsoRule> {
        GsoRule::ALL.into_iter().find(|r| r.name() == name)
    }
}

impl std::fmt::Display for GsoRule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path() -> CommGraph {
        // 0 - 1 - 2, and 3 alone.
        CommGraph::from_neighbours(vec![vec![1], vec![0, 2], vec![1], vec![]])
    }

    #[test]
    fn dense_matches_rules() {
        let g = path();
        let b = GsoRule::Binary.dense(&g);
        assert_eq!(&b[..8], &[0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0]);
        let m = GsoRule::Mean.dense(&g);
        assert_eq!(&m[4..8], &[0.5, 0.0, 0.5, 0.0]);
        assert_eq!(m[1], 1.0);
        let s = GsoRule::Symmetric.dense(&g);
        let r = 1.0 / 2f32.sqrt();
        assert_eq!((s[1], s[4], s[6], s[9]), (r, r, r, r));
        assert!(s[12..].iter().all(|&v| v == 0.0));
    }

    #[test]
    fn symmetric_rule_is_symmetric_and_mean_rows_sum_to_one() {
        let g = CommGraph::from_neighbours(vec![vec![1, 2, 3], vec![0], vec![0, 3], vec![0, 2]]);
        let n = g.len();
        let s = GsoRule::Symmetric.dense(&g);
        let m = GsoRule::Mean.dense(&g);
        for i in 0..n {
            for j in 0..n {
                assert_eq!(s[i * n + j], s[j * n + i]);
            }
            let row: f32 = m[i * n..(i + 1) * n].iter().sum();
            assert!((row - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn zero_degrees_stay_finite() {
        for rule in GsoRule::ALL {
            assert!(rule.weight(0, 0).is_finite());
            assert_eq!(GsoRule::from_name(rule.name()), Some(rule));
        }
    }
}
