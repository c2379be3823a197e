//! `coordinator train`'s arguments, turned into what [`crate::train`] and [`crate::dagger`]
//! run.

use super::CliError;
use crate::dagger::DaggerOptions;
use crate::expert::Expert;
use crate::train::TrainOptions;
use crate::write_file;
use std::path::PathBuf;
use std::time::Instant;

/// What `coordinator train` learns from, the network it trains and how.
#[derive(clap::Args)]
pub struct TrainArgs {
    /// A data set directory written by `coordinator dataset`.
    #[arg(long)]
    data: PathBuf,
    /// The weights bundle to write (an existing file is replaced only on success).
    #[arg(long)]
    out: PathBuf,
    #[arg(long, default_value_t = 30)]
    epochs: usize,
    /// Teams per batch.
    #[arg(long, default_value_t = 64)]
    batch: usize,
    #[arg(long, default_value_t = 5e-3)]
    lr: f64,
    #[arg(long, default_value_t = 1e-6)]
    min_lr: f64,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Feature set: paper (the paper's 60 values), rich (116) or contest (147, the
    /// shipped bundles').
    #[arg(long, default_value = "contest", value_parser = parse_feature_set)]
    features: models::FeatureSet,
    /// Graph shift operator: binary, mean, symmetric or attention (learned weights).
    #[arg(long, default_value = "symmetric", value_parser = parse_gso)]
    gso: models::GsoRule,
    /// Filter taps K (K - 1 exchanges with neighbours per layer).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=8))]
    taps: u32,
    /// Widths of the per-robot MLP's layers, e.g. `64,32,16` [default: the paper's 32,16,8].
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    mlp: Option<Vec<usize>>,
    /// Output widths of the graph filters, e.g. `64,256` [default: the paper's 32,128].
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    filters: Option<Vec<usize>>,
    /// Train on at most this many instances of the training split.
    #[arg(long)]
    max_train: Option<usize>,
    /// Score at most this many validation instances per epoch.
    #[arg(long, default_value_t = 4000)]
    max_validation: usize,
    /// Also write the per-epoch reports as JSON (with --dagger, the rounds' reports).
    #[arg(long)]
    history: Option<PathBuf>,
    /// Then this many DAgger rounds: play episodes with the network, label the visited
    /// states with the expert, add them to the training split and train again.
    #[arg(long, value_name = "ROUNDS", default_value_t = 0)]
    dagger: usize,
    /// Episodes per DAgger round, at the data set's team size.
    #[arg(long, value_name = "E", default_value_t = 20)]
    dagger_episodes: usize,
    /// Steps per DAgger episode.
    #[arg(long, value_name = "T", default_value_t = 200)]
    dagger_steps: u64,
    /// Learn towards each robot's marginal targets at this temperature (every primitive
    /// weighted by what it adds with the other robots at the expert's choices) instead of
    /// the expert's one label.
    #[arg(long, value_name = "T", value_parser = parse_temperature)]
    soft_labels: Option<f32>,
    /// Add the claims round with a head of this hidden width: after the filters, robots
    /// send their provisional choice and the targets they could cover, and each corrects
    /// its choice by what its neighbours will cover (one more exchange).
    #[arg(long, value_name = "WIDTH", value_parser = clap::value_parser!(u32).range(1..=4096))]
    claims: Option<u32>,
    /// Learn greedy's labels, or greedy's improved by local search (`polished`: every
    /// robot in turn to its best move with the others held); coverage ratios stay against greedy.
    #[arg(long, value_enum, default_value_t = Expert::Greedy)]
    expert: Expert,
    /// Also learn the team's coverage, with this weight: the share of greedy's targets the
    /// team would miss if every robot drew from its softmax (`coordinator/src/coverage_loss.rs`).
    #[arg(long, value_name = "WEIGHT", value_parser = parse_weight, allow_negative_numbers = true)]
    coverage_loss: Option<f32>,
}

impl TrainArgs {
    /// What to train, and how many DAgger rounds after it.
    fn options(&self) -> (TrainOptions, Option<DaggerOptions>) {
        let options = TrainOptions {
            epochs: self.epochs,
            batch: self.batch,
            learning_rate: self.lr,
            min_learning_rate: self.min_lr,
            seed: self.seed,
            features: self.features,
            gso: self.gso,
            taps: self.taps as usize,
            mlp: self.mlp.clone(),
            filters: self.filters.clone(),
            max_train: self.max_train,
            max_validation: self.max_validation,
            soft_labels: self.soft_labels,
            claims: self.claims.map(|w| w as usize),
            expert: self.expert,
            coverage_loss: self.coverage_loss,
        };
        let dagger = (self.dagger > 0).then_some(DaggerOptions {
            rounds: self.dagger,
            episodes: self.dagger_episodes,
            steps: self.dagger_steps,
            seed: self.seed,
        });
        (options, dagger)
    }
}

/// Trains on the data set in `--data`, writes the bundle to `--out` and the epochs' reports
/// to `--history`.
pub(super) fn train(args: &TrainArgs) -> Result<(), CliError> {
    let (options, dagger) = args.options();
    if options.epochs < 1 {
        return Err(CliError::NoEpochs);
    }
    if options.batch < 1 {
        return Err(CliError::NoBatch);
    }
    options
        .architecture()
        .validate()
        .map_err(CliError::Architecture)?;
    let dataset =
        crate::dataset::Dataset::load(&args.data).map_err(|source| CliError::ReadDataset {
            path: args.data.clone(),
            source,
        })?;
    let start = Instant::now();
    let (mut bundle, reports) = match &dagger {
        None => {
            let (bundle, reports) = crate::train::train(&dataset, &options)?;
            (bundle, serde_json::to_value(reports)?)
        }
        Some(dagger) => {
            let (bundle, rounds) = crate::dagger::dagger(&dataset, &options, dagger)?;
            (bundle, serde_json::to_value(rounds)?)
        }
    };
    bundle
        .metrics_mut()
        .insert("train_seconds".into(), start.elapsed().as_secs_f64().into());
    bundle.save(&args.out)?;
    if let Some(path) = &args.history {
        write_file(path, serde_json::to_string_pretty(&reports)?.as_bytes())?;
    }
    println!(
        "wrote {} (validation coverage ratio {:.4}, {:.0} s)",
        args.out.display(),
        bundle.manifest().metrics["validation_ratio"]
            .as_f64()
            .unwrap_or(f64::NAN),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

fn parse_feature_set(s: &str) -> Result<models::FeatureSet, String> {
    models::FeatureSet::from_name(s)
        .ok_or_else(|| format!("unknown feature set `{s}` (expected paper, rich or contest)"))
}

fn parse_gso(s: &str) -> Result<models::GsoRule, String> {
    models::GsoRule::from_name(s).ok_or_else(|| {
        format!("unknown shift operator `{s}` (expected binary, mean, symmetric or attention)")
    })
}

fn parse_weight(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(w) if w >= 0.0 && w.is_finite() => Ok(w),
        _ => Err(format!("`{s}` is not a weight of zero or more")),
    }
}

fn parse_temperature(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(t) if t > 0.0 && t.is_finite() => Ok(t),
        _ => Err(format!("`{s}` is not a temperature above zero")),
    }
}
