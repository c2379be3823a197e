//! DAgger: the network plays whole episodes, the expert labels every state it visited, those
//! states join the training split, and the network is trained again on all of it.
//!
//! Uniformly random instances rarely look like the states a learned team's own moves lead
//! to (robots bunched up, targets swept away); DAgger trains on the latter. Each round
//! plays `episodes` episodes of `steps` steps at the data set's team size with the current
//! network, adds their `episodes x steps` labelled states, and trains from scratch with the
//! same options on the original training split plus every state added so far. The data set
//! on disk is not changed: the episodes are seeded (round `r`, episode `e`: `seed + r *
//! episodes + e`), so the bundle's manifest (`training.notes.dagger`) says how to
//! rebuild the data.

use crate::dataset::{Dataset, Example};
use crate::eval::{GnnPolicy, Messages};
use crate::train::{TrainError, TrainOptions, train};
use models::Bundle;
use serde::Serialize;
use world_sim::compare::{CompareError, play_episode};

/// How DAgger gathers states.
#[derive(Clone, Debug, Serialize)]
pub struct DaggerOptions {
    pub rounds: usize,
    /// Episodes played per round.
    pub episodes: usize,
    /// Steps per episode.
    pub steps: u64,
    pub seed: u64,
}

/// One round's figures.
#[derive(Clone, Debug, Serialize)]
pub struct RoundReport {
    pub round: usize,
    /// The network that played: its coverage over greedy's on the states it visited.
    pub episode_ratio: f64,
    /// States added this round, and the training split's size after it.
    pub added: usize,
    pub training_instances: usize,
    /// The retrained network's best validation ratio (on the data set's own split).
    pub validation_ratio: f64,
}

/// Why DAgger could not run.
#[derive(Debug, thiserror::Error)]
pub enum DaggerError {
    #[error(transparent)]
    Train(#[from] TrainError),
    #[error(transparent)]
    Episode(#[from] CompareError),
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

/// Trains on `data`, then runs `options.rounds` rounds of DAgger; returns the last network
/// and every round's report.
pub fn dagger(
    data: &Dataset,
    train_options: &TrainOptions,
    options: &DaggerOptions,
) -> Result<(Bundle, Vec<RoundReport>), DaggerError> {
    let (mut bundle, _) = train(data, train_options)?;
    let mut data = data.clone();
    let mut rounds = Vec::new();
    for round in 1..=options.rounds {
        let (visited, episode_ratio) = visit(&data, &bundle, options, round)?;
        let added = visited.len();
        data.extra_training.extend(visited);
        tracing::info!(
            round,
            episode_ratio,
            added,
            "DAgger: states of the network's own episodes labelled; training again"
        );
        bundle = train(&data, train_options)?.0;
        rounds.push(RoundReport {
            round,
            episode_ratio,
            added,
            training_instances: data.splits().0.len() + data.extra_training.len(),
            validation_ratio: bundle.manifest().metrics["validation_ratio"]
                .as_f64()
                .unwrap_or(f64::NAN),
        });
    }
    let record = serde_json::json!({ "options": options, "rounds": rounds });
    bundle.training_notes_mut().insert("dagger".into(), record);
    Ok((bundle, rounds))
}

/// Plays round `round`'s episodes with `bundle` at the data set's team size; returns every
/// visited state labelled with the expert, and the network's coverage over greedy's on them.
fn visit(
    data: &Dataset,
    bundle: &Bundle,
    options: &DaggerOptions,
    round: usize,
) -> Result<(Vec<Example>, f64), DaggerError> {
    let (scenario, robots) = (&data.manifest.scenario, data.manifest.robots);
    let mut policy = GnnPolicy::new("gnn", bundle, Messages::Exchanged);
    let mut visited = Vec::new();
    let (mut covered, mut greedy_covered) = (0u64, 0u64);
    for e in 0..options.episodes {
        let seed = options.seed + (round * options.episodes + e) as u64;
        let (c, g) = play_episode(scenario, robots, seed, options.steps, &mut policy, |v| {
            visited.push(Example {
                world: v.case.world.clone(),
                labels: v.greedy.to_vec(),
            })
        })?;
        covered += c;
        greedy_covered += g;
    }
    let ratio = if greedy_covered == 0 {
        1.0
    } else {
        covered as f64 / greedy_covered as f64
    };
    Ok((visited, ratio))
}
