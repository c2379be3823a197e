//! The network's architecture: every size, the number of taps and the shift operator. Kept
//! apart from the burn module so a robot process can validate and run a bundle without burn.

use crate::FeatureSet;
use crate::gso::GsoRule;
use crate::weights::{Weights, WeightsError};
use serde::{Deserialize, Serialize};

/// The architecture: every size, the number of taps and the shift operator.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GnnConfig {
    /// Feature vector length.
    pub input: usize,
    /// Widths of the per-robot MLP's layers.
    pub mlp: Vec<usize>,
    /// Output widths of the graph filters.
    pub filters: Vec<usize>,
    /// `K`: taps per filter, `S^0 .. S^{K-1}`; `K - 1` exchanges with neighbours per filter.
    pub taps: usize,
    /// How neighbours' vectors are weighted.
    pub gso: GsoRule,
    /// Hidden width of the claims head, when the network has the claims round
    /// ([`crate::claims`]): one more exchange, in which robots send what they mean to take.
    /// Read as `intent` too, its name in bundles saved before 2026-12-25.
    #[serde(default, skip_serializing_if = "Option::is_none", alias = "intent")]
    pub claims: Option<usize>,
}

impl GnnConfig {
    /// The paper's sizes (MLP 32-16-8, filters 32 and 128, `K = 2`) for `input` features,
    /// with the symmetric degree-normalized operator.
    pub fn paper(input: usize) -> GnnConfig {
        GnnConfig {
            input,
            mlp: vec![32, 16, 8],
            filters: vec![32, 128],
            taps: 2,
            gso: GsoRule::Symmetric,
            claims: None,
        }
    }

    /// The paper's sizes for the feature set `set`.
    pub fn for_features(set: FeatureSet) -> GnnConfig {
        GnnConfig::paper(set.width())
    }

    /// Checks that every size and the tap count are at least 1.
    pub fn validate(&self) -> Result<(), WeightsError> {
        let zero = |what: String| Err(WeightsError::ZeroSize { what });
        if self.input == 0 {
            return zero("input".into());
        }
        if self.taps == 0 {
            return zero("taps".into());
        }
        for (i, &w) in self.mlp.iter().enumerate() {
            if w == 0 {
                return zero(format!("mlp layer {i}"));
            }
        }
        for (i, &w) in self.filters.iter().enumerate() {
            if w == 0 {
                return zero(format!("filter {i}"));
            }
        }
        if self.claims == Some(0) {
            return zero("claims head".into());
        }
        Ok(())
    }

    /// Number of scalar parameters.
    pub fn parameter_count(&self) -> usize {
        Weights::layout(self)
            .iter()
            .map(|(_, s)| s.iter().product::<usize>())
            .sum()
    }

    /// Length of the longest vector a robot sends its neighbours in the filters' exchanges:
    /// the input of a filter (0 with `K = 1`, when nothing is exchanged). A claims message
    /// is as long as the targets its sender sees.
    pub fn widest_message(&self) -> usize {
        if self.taps < 2 {
            return 0;
        }
        (0..self.filters.len())
            .map(|l| self.filter_input(l))
            .max()
            .unwrap_or(0)
    }

    /// Exchanges with neighbours per decision: `filters * (K - 1)`, plus one for the claims
    /// round.
    pub fn exchanges(&self) -> usize {
        self.filters.len() * self.taps.saturating_sub(1) + usize::from(self.claims.is_some())
    }

    /// Width of the vector entering the head: the last filter's output.
    pub fn head_input(&self) -> usize {
        self.filter_input(self.filters.len())
    }

    /// Width of the vector entering filter `l`.
    pub fn filter_input(&self, l: usize) -> usize {
        match l {
            0 => self.mlp.last().copied().unwrap_or(self.input),
            _ => self.filters[l - 1],
        }
    }
}
