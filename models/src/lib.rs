//! The learned policy of the team: what a robot feeds the network, the network, its weights,
//! and the per-robot inference a robot process runs.
//!
//! - [`features`]: an [`Observation`](tracking::Observation) -> a fixed-length vector, in the
//!   feature set a bundle's manifest names. The data set, the evaluation and the robot process
//!   all call this one function.
//! - [`gso`]: the graph shift operator, computed by each robot from what it knows (its degree
//!   and what a neighbour puts in its message), and its batched form for a whole team.
//! - [`architecture`]: the network's sizes, taps and shift operator.
//! - `gnn` (feature `burn`): the graph neural network as a burn module, for training and
//!   batched evaluation.
//! - [`weights`]: the network's parameters as plain `f32` arrays, the form that is stored,
//!   shipped and used at run time; converted to and from the burn module.
//! - [`bundle`]: weights plus a manifest in one validated, checksummed byte blob.
//! - [`staged`]: one robot's share of a forward pass, driven hop by hop with its neighbours'
//!   messages, in plain Rust so a robot process needs no tensor library: without the `burn`
//!   feature this crate does not depend on burn at all.

pub mod architecture;
pub mod bundle;
pub mod features;
#[cfg(feature = "burn")]
pub mod gnn;
pub mod gso;
pub mod signing;
pub mod staged;
pub mod weights;

pub use architecture::GnnConfig;
pub use bundle::{Bundle, BundleError, FORMAT_VERSION, Manifest, Training};
pub use features::{FeatureConfig, FeatureSet};
#[cfg(feature = "burn")]
pub use gnn::{Gnn, feature_tensor, gso_tensor};
pub use gso::GsoRule;
pub use staged::{RobotInference, StagedError, StagedModel, Step, simulate_team};
pub use weights::{AttentionWeights, Dense, GraphFilterWeights, Weights, WeightsError};

/// Number of network outputs: one logit per motion primitive.
pub const ACTIONS: usize = tracking::Primitive::COUNT;

/// The primitive with the largest logit, ties to the lowest index (as the planners break
/// ties). A NaN never wins.
pub fn argmax(logits: &[f32]) -> tracking::Primitive {
    let mut best = 0;
    for (i, &v) in logits.iter().enumerate().skip(1) {
        if v > logits[best] || (logits[best].is_nan() && !v.is_nan()) {
            best = i;
        }
    }
    tracking::Primitive::from_index(best).unwrap_or(tracking::Primitive::Stay)
}

/// The trained bundle shipped with this build: the `gnn` policy's default. How it was made is
/// in its manifest and in `docs/results.md`.
pub const DEFAULT_BUNDLE: &[u8] = include_bytes!("../weights/default.bundle");

/// [`DEFAULT_BUNDLE`], parsed.
pub fn default_bundle() -> Bundle {
    Bundle::from_bytes(DEFAULT_BUNDLE).expect("the shipped bundle is valid (a test checks it)")
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_shipped_bundle_is_valid_and_trained() {
        let bundle = super::Bundle::from_bytes(super::DEFAULT_BUNDLE).unwrap();
        let manifest = bundle.manifest();
        assert!(
            manifest.training.data_seed.is_some(),
            "{:?}",
            manifest.training
        );
        assert!(manifest.metrics.contains_key("validation_ratio"));
    }
}
