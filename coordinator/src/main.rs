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
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        .with_writer(std::io::stderr)
        .init();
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
    }
}
