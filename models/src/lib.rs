//! The learned policy of the team: what a robot feeds the network, the network, its weights,
//! and the per-robot inference a robot process runs.
//!
//! - [`features`]: an [`Observation`](tracking::Observation) -> a fixed-length vector, in the
//!   feature set a bundle's manifest names. The data set, the evaluation and the robot process
//!   all call this one function.
//! - [`gso`]: the graph shift operator, computed by each robot from what it knows (its degree
//!   and what a neighbour puts in its message), and its batched form for a whole team.
//! - [`gnn`]: the graph neural network as a burn module, for training and batched evaluation.
//! - [`weights`]: the network's parameters as plain `f32` arrays, the form that is stored,
//!   shipped and used at run time; converted to and from the burn module.
//! - [`bundle`]: weights plus a manifest in one validated, checksummed byte blob.
//! - [`staged`]: one robot's share of a forward pass, driven hop by hop with its neighbours'
//!   messages, in plain Rust so a robot process needs no tensor library.

pub mod bundle;
pub mod features;
pub mod gnn;
pub mod gso;
pub mod staged;
pub mod weights;

pub use bundle::{Bundle, BundleError, FORMAT_VERSION, Manifest, Training};
pub use features::{FeatureConfig, FeatureSet};
pub use gnn::{Gnn, GnnConfig, feature_tensor, gso_tensor};
pub use gso::GsoRule;
pub use staged::{
    Message, Neighbour, RobotInference, StagedError, StagedModel, Step, simulate_team,
};
pub use weights::{Dense, GraphFilterWeights, Weights, WeightsError};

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
