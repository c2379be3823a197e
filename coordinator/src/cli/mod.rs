//! The `coordinator` commands: their arguments and what each does, for the binary to parse
//! and call.

use crate::WriteFileError;
use crate::dataset::DatasetError;
use crate::eval::EvalError;
use crate::paper::PaperError;
use crate::push::PushError;
use crate::train::TrainError;
use clap::Subcommand;

mod eval;
mod push;
mod train;

pub use eval::EvalArgs;

use models::BundleError;
pub use push::PushArgs;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tracking::planner::NotAPlanner;
pub use train::TrainArgs;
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
    Train(TrainArgs),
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
        Command::Train(args) => train::train(&args),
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
