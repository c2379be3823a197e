//! `coordinator`: expert data, training, evaluation, the paper's figures, weights pushes.

use anyhow::Context;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use world_sim::Scenario;

#[derive(Parser)]
#[command(
    version,
    about = "Expert data, training, evaluation and the paper's figures"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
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
        /// Feature set: paper (the paper's 60 values) or rich.
        #[arg(long, default_value = "rich", value_parser = parse_feature_set)]
        features: models::FeatureSet,
        /// Graph shift operator: binary, mean or symmetric.
        #[arg(long, default_value = "symmetric", value_parser = parse_gso)]
        gso: models::GsoRule,
        /// Filter taps K (K - 1 exchanges with neighbours per layer).
        #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=8))]
        taps: u32,
        /// Train on at most this many instances of the training split.
        #[arg(long)]
        max_train: Option<usize>,
        /// Score at most this many validation instances per epoch.
        #[arg(long, default_value_t = 4000)]
        max_validation: usize,
        /// Also write the per-epoch reports as JSON.
        #[arg(long)]
        history: Option<PathBuf>,
    },
    /// Compare the GNN with the classical planners on random instances.
    Eval(EvalArgs),
    /// Send a weights bundle to a running team; report whether it switched or rejected it.
    Push {
        /// The bundle to push.
        #[arg(long)]
        weights: PathBuf,
        /// The running team's run name.
        #[arg(long)]
        run: wire::RunName,
        /// The version to announce (default: one above the newest the team knows).
        #[arg(long)]
        version: Option<u32>,
        /// Push the file even if it does not parse as a bundle (to exercise the robots'
        /// own validation).
        #[arg(long)]
        unchecked: bool,
        /// Give up waiting for the team's answer after this long.
        #[arg(long, default_value_t = 10_000)]
        timeout_ms: u64,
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
    },
}

#[derive(clap::Args)]
struct EvalArgs {
    /// A weights bundle written by `coordinator train` (default: the shipped bundle).
    #[arg(long)]
    weights: Option<PathBuf>,
    /// A preset name (paper, paper-text) or a scenario TOML file.
    #[arg(long, default_value = "paper")]
    scenario: String,
    /// Team sizes, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "20,30,40,50,100")]
    robots: Vec<usize>,
    #[arg(long, default_value_t = 1000)]
    trials: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Classical planners to compare with (default: greedy, decent, myopic, random, and opt
    /// when every team has at most 10 robots).
    #[arg(long, value_delimiter = ',')]
    planners: Option<Vec<String>>,
    /// Also write the report as JSON (the schema of `world-sim compare --json`).
    #[arg(long)]
    json: Option<PathBuf>,
}

impl EvalArgs {
    fn into_spec(self) -> anyhow::Result<coordinator::cli::EvalSpec> {
        let planners = match self.planners {
            Some(names) => names
                .iter()
                .map(|n| n.parse::<tracking::planner::Planner>())
                .collect::<Result<Vec<_>, _>>()?,
            None => coordinator::cli::default_planners(&self.robots),
        };
        Ok(coordinator::cli::EvalSpec {
            weights: self.weights,
            scenario: self.scenario,
            robots: self.robots,
            trials: self.trials,
            seed: self.seed,
            planners,
            json: self.json,
        })
    }
}

fn parse_feature_set(s: &str) -> Result<models::FeatureSet, String> {
    models::FeatureSet::from_name(s)
        .ok_or_else(|| format!("unknown feature set `{s}` (expected paper or rich)"))
}

fn parse_gso(s: &str) -> Result<models::GsoRule, String> {
    models::GsoRule::from_name(s)
        .ok_or_else(|| format!("unknown shift operator `{s}` (expected binary, mean or symmetric)"))
}

fn main() -> ExitCode {
    wire::quiet_iceoryx_log();
    support::logging::init("info");
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Dataset {
            scenario,
            robots,
            instances,
            seed,
            out,
            threads,
        } => {
            let scenario = Scenario::resolve(&scenario)?;
            let threads = threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let start = std::time::Instant::now();
            let manifest = coordinator::dataset::generate(
                &scenario,
                robots as usize,
                instances as usize,
                seed,
                &out,
                threads,
            )
            .with_context(|| format!("generating the data set in {}", out.display()))?;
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
        Command::Push {
            weights,
            run,
            version,
            unchecked,
            timeout_ms,
        } => {
            let bytes = std::fs::read(&weights)
                .with_context(|| format!("reading {}", weights.display()))?;
            if !unchecked {
                models::Bundle::from_bytes(&bytes)
                    .with_context(|| format!("{} is not a valid bundle", weights.display()))?;
            }
            let outcome = coordinator::push::push(
                &run,
                &bytes,
                version,
                std::time::Duration::from_millis(timeout_ms),
            )?;
            match outcome {
                coordinator::push::PushOutcome::Switched { version, step } => {
                    println!("run {run}: the team uses weights version {version} from step {step}");
                    Ok(())
                }
                coordinator::push::PushOutcome::Rejected { version, robots } => anyhow::bail!(
                    "run {run}: robots {robots:?} rejected weights version {version}; the team keeps its weights"
                ),
            }
        }
        Command::Eval(args) => {
            let report = coordinator::cli::eval(&args.into_spec()?)?;
            print!("{}", report.table());
            Ok(())
        }
        Command::Figures {
            out,
            weights,
            trials,
            seed,
            table,
        } => coordinator::cli::figures(&out, weights.as_deref(), trials, seed, &table),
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
            max_train,
            max_validation,
            history,
        } => {
            anyhow::ensure!(epochs >= 1, "--epochs must be at least 1");
            anyhow::ensure!(batch >= 1, "--batch must be at least 1");
            let dataset = coordinator::dataset::Dataset::load(&data)
                .with_context(|| format!("reading the data set in {}", data.display()))?;
            let options = coordinator::train::TrainOptions {
                epochs,
                batch,
                learning_rate: lr,
                min_learning_rate: min_lr,
                seed,
                features,
                gso,
                taps: taps as usize,
                max_train,
                max_validation,
            };
            let start = std::time::Instant::now();
            let (mut bundle, reports) = coordinator::train::train(&dataset, &options)?;
            bundle
                .metrics_mut()
                .insert("train_seconds".into(), start.elapsed().as_secs_f64().into());
            bundle.save(&out)?;
            if let Some(path) = history {
                let text = serde_json::to_string_pretty(&reports)?;
                world_sim::instance::write_atomically(&path, text.as_bytes())
                    .with_context(|| format!("writing {}", path.display()))?;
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
    }
}
