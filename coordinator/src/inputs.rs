//! A team's network inputs from a world: every robot's features and the shift operator.
//!
//! Features come from each robot's own observation through the one extraction function in
//! `models`, exactly as a robot process computes them; the graph is the world's
//! communication graph, which each robot also finds from its own range readings.

use models::{FeatureConfig, GsoRule};
use tracking::graph::CommGraph;
use world_sim::World;

/// One team's inputs, row-major.
#[derive(Clone, Debug)]
pub struct TeamInputs {
    /// `[N, F]` features.
    pub features: Vec<f32>,
    pub graph: CommGraph,
}

impl TeamInputs {
    /// The inputs of `world`'s team at step 0.
    pub fn of(world: &World, features: &FeatureConfig) -> TeamInputs {
        TeamInputs::from_observations(&world.observations(0), world.graph(), features)
    }

    /// The inputs of a team whose robots observed `observations`, linked by `graph`.
    pub fn from_observations(
        observations: &[tracking::Observation],
        graph: CommGraph,
        features: &FeatureConfig,
    ) -> TeamInputs {
        let width = features.width();
        let mut values = vec![0.0; observations.len() * width];
        for (obs, row) in observations.iter().zip(values.chunks_exact_mut(width)) {
            features.extract_into(obs, row);
        }
        TeamInputs {
            features: values,
            graph,
        }
    }

    /// The dense shift operator `[N, N]` by `rule`.
    pub fn gso(&self, rule: GsoRule) -> Vec<f32> {
        rule.dense(&self.graph)
    }
}

/// The feature geometry of a scenario: what a robot's features are normalized by (the map's
/// size does not enter the features).
pub fn feature_config(scenario: &world_sim::Scenario, set: models::FeatureSet) -> FeatureConfig {
    FeatureConfig::for_robots(set, &scenario.robot_config(1))
}
