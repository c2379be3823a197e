//! The learned policy of the team: what a robot feeds the network, the network, its weights,
//! and the per-robot inference a robot process runs.
//!
//! - [`features`]: an [`Observation`](tracking::Observation) -> a fixed-length vector, in the
//!   feature set a bundle's manifest names. The data set, the evaluation and the robot process
//!   all call this one function.
//! - [`gso`]: the graph shift operator, computed by each robot from what it knows (its degree
//!   and what a neighbour puts in its message), and its batched form for a whole team.
//! - [`architecture`]: the network's sizes, taps and shift operator.
//! - [`weights`]: the network's parameters as plain `f32` arrays, the form that is stored,
//!   shipped and used at run time; converted to and from the burn module.
//! - [`bundle`]: weights plus a manifest in one validated, checksummed byte blob.
//! - [`claims`]: the optional claims round, in which robots send what they mean to take and
//!   correct their choice by what their neighbours will cover.
//! - [`staged`]: one robot's share of a forward pass, driven hop by hop with its neighbours'
//!   messages, in plain Rust so a robot process needs no tensor library: without the `burn`
//!   feature this crate does not depend on burn at all.

pub mod architecture;
pub mod bundle;
pub mod claims;
pub mod features;
pub mod gso;
pub mod signing;
pub mod staged;
pub mod weights;

pub use architecture::GnnConfig;
pub use bundle::{Bundle, BundleError, FORMAT_VERSION, Manifest, Training};
pub use features::{FeatureConfig, FeatureSet};
pub use gso::GsoRule;
pub use staged::{RobotInference, StagedError, StagedModel, Step, simulate_team};
pub use weights::{
    AttentionWeights, ClaimsWeights, Dense, GraphFilterWeights, Weights, WeightsError,
};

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

/// The trained bundle shipped with this build for the `paper` preset: the `gnn` policy's
/// default there. How it was made is in its manifest and in `docs/results.md`.
pub const DEFAULT_BUNDLE: &[u8] = include_bytes!("../weights/default.bundle");

/// Every bundle shipped with this build, one per preset geometry (`paper`, `paper-text`):
/// a network reads features built for one camera, move length and pair of ranges, so each
/// preset needs its own.
pub const SHIPPED_BUNDLES: [&[u8]; 2] = [
    DEFAULT_BUNDLE,
    include_bytes!("../weights/paper-text.bundle"),
];

/// [`DEFAULT_BUNDLE`], parsed.
pub fn default_bundle() -> Bundle {
    parse_shipped(DEFAULT_BUNDLE)
}

/// The shipped bundle built for robots configured as `robot`, or [`default_bundle`] when
/// none is (whose check then says what differs).
pub fn shipped_bundle(robot: &tracking::RobotConfig) -> Bundle {
    SHIPPED_BUNDLES
        .into_iter()
        .map(parse_shipped)
        .find(|b| b.manifest().features.check_robots(robot).is_ok())
        .unwrap_or_else(default_bundle)
}

fn parse_shipped(bytes: &[u8]) -> Bundle {
    Bundle::from_bytes(bytes).expect("the shipped bundles are valid (a test checks them)")
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_shipped_bundles_are_valid_and_trained() {
        for bytes in super::SHIPPED_BUNDLES {
            let bundle = super::Bundle::from_bytes(bytes).unwrap();
            let manifest = bundle.manifest();
            assert!(
                manifest.training.data_seed.is_some(),
                "{:?}",
                manifest.training
            );
            assert!(manifest.metrics.contains_key("validation_ratio"));
            // As written by this code: bundles converted by hand (renamed tensors, say)
            // must not differ from what saving them again would give.
            assert_eq!(bundle.to_bytes(), bytes, "{:?}", manifest.training.scenario);
        }
    }

    #[test]
    fn the_bundle_without_the_claims_round_is_valid_and_built_for_the_paper_preset() {
        let bytes = include_bytes!("../weights/paper-two-exchanges.bundle");
        let bundle = super::Bundle::from_bytes(bytes).unwrap();
        let manifest = bundle.manifest();
        assert_eq!(manifest.architecture.claims, None);
        assert_eq!(manifest.architecture.exchanges(), 2);
        let paper = tracking::RobotConfig::PAPER;
        assert_eq!(manifest.features.check_robots(&paper), Ok(()));
    }

    #[test]
    fn each_preset_gets_the_bundle_built_for_its_robots() {
        let paper = tracking::RobotConfig::PAPER;
        assert_eq!(super::shipped_bundle(&paper), super::default_bundle());
        let mut narrow = paper;
        narrow.geometry.half_width = 3;
        let text = super::shipped_bundle(&narrow);
        assert_eq!(text.manifest().training.scenario, "paper-text");
        assert_eq!(text.manifest().features.check_robots(&narrow), Ok(()));
        // Robots no shipped bundle was built for get the default, which their check refuses.
        let mut far = paper;
        far.communication_range = 15.0;
        assert!(
            super::shipped_bundle(&far)
                .manifest()
                .features
                .check_robots(&far)
                .is_err()
        );
    }
}
