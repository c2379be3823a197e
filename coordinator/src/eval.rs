//! The GNN as a contestant in the classical comparison.
//!
//! Evaluation runs the per-robot staged inference, the code each robot process runs, over
//! every robot's own features; `world_sim::compare` supplies the instances, the planners and
//! the tables, so the GNN's rows are computed exactly as every other row.

use crate::team::TeamInputs;
use models::{Bundle, FeatureConfig, StagedModel, argmax, simulate_team};
use std::sync::Arc;
use std::time::Instant;
use world_sim::compare::{Case, Decision, Policy};

/// The staged GNN as a [`Policy`].
///
/// Its time is one robot's share of the team's compute (feature extraction, MLP, combining
/// neighbours' vectors, head), the team's total divided by N: robots decide in parallel.
/// Waiting on the radio is not included; the runtime measures that.
pub struct GnnPolicy {
    name: String,
    model: Arc<StagedModel>,
    features: FeatureConfig,
}

impl GnnPolicy {
    pub fn new(name: impl Into<String>, bundle: &Bundle) -> GnnPolicy {
        GnnPolicy {
            name: name.into(),
            model: Arc::new(StagedModel::new(bundle)),
            features: bundle.manifest().features,
        }
    }
}

impl Policy for GnnPolicy {
    fn name(&self) -> &str {
        &self.name
    }

    fn decide(&mut self, case: &Case<'_>) -> Decision {
        let observations = case.world.observations(0);
        let start = Instant::now();
        let team = TeamInputs::from_observations(&observations, case.graph.clone(), &self.features);
        let logits = simulate_team(&self.model, &team.features, &team.graph)
            .expect("features have the model's width");
        let elapsed = start.elapsed();
        let robots = logits.len().max(1) as u32;
        Decision {
            actions: logits.iter().map(|l| argmax(l)).collect(),
            time: elapsed / robots,
        }
    }
}
