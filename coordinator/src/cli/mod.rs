//! The `coordinator` commands: their arguments and what each does, for the binary to parse
//! and call.

use crate::dataset::DatasetError;
use crate::eval::EvalError;
use crate::expert::Expert;
use crate::paper::PaperError;
use crate::push::PushError;
use crate::train::{TrainError, TrainOptions};
use crate::{WriteFileError, write_file};
use clap::Subcommand;

mod eval;
mod push;

pub use eval::EvalArgs;

use models::BundleError;
pub use push::PushArgs;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tracking::planner::NotAPlanner;
use world_sim::{Scenario, ScenarioError};

#[derive(Subcommand)]
pub enum Command {
    /// Generate a data set of random instances labelled by the greedy expert.
    Dataset {
        /// A preset name (paper, paper-text) or a scenario TOML file.
        #[arg(long, default_value = "paper")]
        scenario: String,
        #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=1000))]
        robots: u32,
        #[arg(long, default_value_t = 120_000, value_parser = clap::value_parser!(u64).range(1..=100_000_000))]
        instances: u64,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// A new directory for the data set.
        #[arg(long)]
        out: PathBuf,
        /// Generator threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Train a GNN to imitate the expert on a data set and write its weights bundle.
    Train {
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
    },
    /// Compare the GNN with the classical planners on random instances.
    Eval(EvalArgs),
    /// Send a weights bundle to a running team; report whether it switched or rejected it.
    Push(PushArgs),
    /// Make a team key: NAME.key (secret, for `push --key`) and NAME.pub (for every robot's
    /// `--team-key`, or `launch --team-key`).
    Keygen {
        /// The key's path without extension, e.g. `team` for team.key and team.pub.
        #[arg(long)]
        out: PathBuf,
    },
    /// Regenerate the paper's Fig. 4 (SVG) and, given bundles trained on N = 20..50, Table I.
    Figures {
        #[arg(long, default_value = "docs/figures")]
        out: PathBuf,
        /// The GNN bundle of Fig. 4.
        #[arg(long)]
        weights: Option<PathBuf>,
        #[arg(long, default_value_t = 1000)]
        trials: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Table I: bundles trained on each team size, as `N=FILE`, comma separated
        /// (e.g. `20=n20.bundle,30=n30.bundle`).
        #[arg(long, value_delimiter = ',')]
        table: Vec<String>,
        /// Only redraw Fig. 4 from the fig4-small.json and fig4-large.json in --out.
        #[arg(long, conflicts_with_all = ["weights", "table"])]
        redraw: bool,
    },
}

/// A command that failed; it shows as its context, then each cause.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("generating the data set in {}", path.display())]
    Generate {
        path: PathBuf,
        #[source]
        source: DatasetError,
    },
    #[error("reading the data set in {}", path.display())]
    ReadDataset {
        path: PathBuf,
        #[source]
        source: DatasetError,
    },
    #[error("reading {}", path.display())]
    ReadWeights {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{} is not a valid bundle", path.display())]
    NotABundle {
        path: PathBuf,
        #[source]
        source: BundleError,
    },
    #[error(transparent)]
    Push(#[from] PushError),
    #[error(transparent)]
    Key(#[from] models::signing::SigningError),
    #[error(
        "run {run}: robots {robots:?} rejected weights version {version}; the team keeps its weights"
    )]
    Rejected {
        run: String,
        robots: Vec<u32>,
        version: u32,
    },
    #[error(transparent)]
    Planner(#[from] NotAPlanner),
    #[error(transparent)]
    Eval(#[from] EvalError),
    #[error(transparent)]
    Paper(#[from] PaperError),
    #[error("--epochs must be at least 1")]
    NoEpochs,
    #[error("--batch must be at least 1")]
    NoBatch,
    #[error("--mlp/--filters: {0}")]
    Architecture(models::WeightsError),
    #[error(transparent)]
    Train(#[from] TrainError),
    #[error(transparent)]
    Dagger(#[from] crate::dagger::DaggerError),
    #[error(transparent)]
    Bundle(#[from] BundleError),
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    #[error(transparent)]
    Write(#[from] WriteFileError),
}

impl CliError {
    /// Whether the arguments or the files they name are at fault (exit code 2) rather than
    /// something that failed while running (1): one rule for every binary of the project.
    pub fn is_bad_input(&self) -> bool {
        use models::signing::SigningError as S;
        match self {
            CliError::Scenario(_)
            | CliError::ReadDataset { .. }
            | CliError::ReadWeights { .. }
            | CliError::NotABundle { .. }
            | CliError::Planner(_)
            | CliError::NoEpochs
            | CliError::NoBatch
            | CliError::Architecture(_) => true,
            CliError::Key(e) => matches!(e, S::Read { .. } | S::NotAKey { .. }),
            CliError::Push(PushError::Wire(e)) => e.is_bad_input(),
            CliError::Push(e) => matches!(e, PushError::NoRun(_) | PushError::TooLarge(_)),
            CliError::Paper(PaperError::ReadReport { .. } | PaperError::BadReport { .. }) => true,
            CliError::Eval(e) | CliError::Paper(PaperError::Eval(e)) => {
                !matches!(e, EvalError::Json(_))
            }
            CliError::Train(e) | CliError::Dagger(crate::dagger::DaggerError::Train(e)) => {
                matches!(
                    e,
                    TrainError::NoTrainingInstances
                        | TrainError::NoValidationInstances
                        | TrainError::Temperature(_)
                        | TrainError::Schedule(_)
                )
            }
            CliError::Dagger(_)
            | CliError::Generate { .. }
            | CliError::Rejected { .. }
            | CliError::Paper(_)
            | CliError::Bundle(_)
            | CliError::Json(_)
            | CliError::Write(_) => false,
        }
    }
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

fn parse_temperature(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(t) if t > 0.0 && t.is_finite() => Ok(t),
        _ => Err(format!("`{s}` is not a temperature above zero")),
    }
}

/// Runs one command; what it prints goes to stdout, progress to stderr.
pub fn run(command: Command) -> Result<(), CliError> {
    match command {
        Command::Dataset {
            scenario,
            robots,
            instances,
            seed,
            out,
            threads,
        } => dataset(&scenario, robots, instances, seed, &out, threads),
        Command::Push(args) => push::push(&args),
        Command::Keygen { out } => push::keygen(&out),
        Command::Eval(args) => {
            let report = crate::eval::eval(&args.into_spec()?)?;
            print!("{}", report.table());
            Ok(())
        }
        Command::Figures { out, redraw, .. } if redraw => Ok(crate::paper::redraw_fig4(&out)?),
        Command::Figures {
            out,
            weights,
            trials,
            seed,
            table,
            ..
        } => Ok(crate::paper::figures(
            &out,
            weights.as_deref(),
            trials,
            seed,
            &table,
        )?),
        Command::Train {
            data,
            out,
            epochs,
            batch,
            lr,
            min_lr,
            seed,
            features,
            gso,
            taps,
            mlp,
            filters,
            max_train,
            max_validation,
            history,
            dagger,
            dagger_episodes,
            dagger_steps,
            soft_labels,
            claims,
            expert,
        } => {
            let options = TrainOptions {
                epochs,
                batch,
                learning_rate: lr,
                min_learning_rate: min_lr,
                seed,
                features,
                gso,
                taps: taps as usize,
                mlp,
                filters,
                max_train,
                max_validation,
                soft_labels,
                claims: claims.map(|w| w as usize),
                expert,
            };
            let dagger = (dagger > 0).then_some(crate::dagger::DaggerOptions {
                rounds: dagger,
                episodes: dagger_episodes,
                steps: dagger_steps,
                seed,
            });
            train(&data, &out, &options, dagger.as_ref(), history.as_deref())
        }
    }
}

/// `coordinator dataset`: generates the data set and prints what it wrote.
fn dataset(
    scenario: &str,
    robots: u32,
    instances: u64,
    seed: u64,
    out: &Path,
    threads: Option<usize>,
) -> Result<(), CliError> {
    let scenario = Scenario::resolve(scenario)?;
    let threads = threads.unwrap_or_else(support::cores);
    let start = Instant::now();
    let manifest = crate::dataset::generate(
        &scenario,
        robots as usize,
        instances as usize,
        seed,
        out,
        threads,
    )
    .map_err(|source| CliError::Generate {
        path: out.to_path_buf(),
        source,
    })?;
    println!(
        "{} instances of {} at N = {} in {:.1} s: {} ({:.1} MB)",
        manifest.instances,
        manifest.scenario.name,
        manifest.robots,
        start.elapsed().as_secs_f64(),
        out.display(),
        manifest.bytes as f64 / 1e6
    );
    Ok(())
}

/// `coordinator train`: trains on the data set in `data`, writes the bundle to `out` and the
/// epochs' reports to `history`.
fn train(
    data: &Path,
    out: &Path,
    options: &TrainOptions,
    dagger: Option<&crate::dagger::DaggerOptions>,
    history: Option<&Path>,
) -> Result<(), CliError> {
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
    let dataset = crate::dataset::Dataset::load(data).map_err(|source| CliError::ReadDataset {
        path: data.to_path_buf(),
        source,
    })?;
    let start = Instant::now();
    let (mut bundle, reports) = match dagger {
        None => {
            let (bundle, reports) = crate::train::train(&dataset, options)?;
            (bundle, serde_json::to_value(reports)?)
        }
        Some(dagger) => {
            let (bundle, rounds) = crate::dagger::dagger(&dataset, options, dagger)?;
            (bundle, serde_json::to_value(rounds)?)
        }
    };
    bundle
        .metrics_mut()
        .insert("train_seconds".into(), start.elapsed().as_secs_f64().into());
    bundle.save(out)?;
    if let Some(path) = history {
        write_file(path, serde_json::to_string_pretty(&reports)?.as_bytes())?;
    }
    println!(
        "wrote {} (validation coverage ratio {:.4}, {:.0} s)",
        out.display(),
        bundle.manifest().metrics["validation_ratio"]
            .as_f64()
            .unwrap_or(f64::NAN),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
