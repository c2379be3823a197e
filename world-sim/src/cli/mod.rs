//! The `world-sim` commands: their arguments and what each does, for the binary to parse and
//! call.
//!
//! Bad input (unknown scenario or planner, an empty team, a malformed or inconsistent
//! instance file or record) is a [`CliError`] whose [`CliError::is_bad_input`] is true: the
//! binary ends it with exit code 2, other failures (a file that cannot be written) with 1.

mod compare;
mod episode;
mod instance;
mod serve_args;

use crate::compare::Classical;
use crate::compare::CompareError;
use crate::serve::ServeError;
use crate::{InstanceError, ScenarioError};
use ::episode::recording::RecordingError;
use ::episode::render::{RenderError, RenderOptions, StepRange};
use clap::Subcommand;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

#[derive(Subcommand)]
pub enum Command {
    /// Draw one instance and print it as JSON (or write it to --out).
    ///
    /// It is trial --trial of `compare` with the same scenario, seed and team size.
    Instance {
        /// A preset (paper, paper-text) or a scenario .toml file.
        #[arg(long, default_value = "paper")]
        scenario: String,
        #[arg(long, value_parser = team_size)]
        robots: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[arg(long, default_value_t = 0)]
        trial: usize,
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Solve an instance file with one planner and print the choice as JSON.
    Solve {
        #[arg(long)]
        instance: PathBuf,
        /// optimum, greedy, polished (greedy then local search), decent, myopic or random.
        #[arg(long)]
        planner: Classical,
        /// Seed of the random planner's draws.
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Compare planners on shared random instances, one table per team size.
    Compare {
        #[arg(long, default_value = "paper")]
        scenario: String,
        /// Team sizes, comma separated.
        #[arg(long, value_delimiter = ',', required = true, value_parser = team_size)]
        robots: Vec<usize>,
        /// Instances per team size.
        #[arg(long, default_value_t = 1000, value_parser = at_least_one)]
        trials: usize,
        /// Planners, comma separated.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "optimum,greedy,decent,myopic,random"
        )]
        planners: Vec<Classical>,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Also write the report as JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Run the optimum on teams larger than 16 (exact, but its time grows exponentially).
        #[arg(long)]
        force: bool,
    },
    /// Generate and solve instances with greedy as fast as possible, and report the rate.
    Throughput {
        #[arg(long, default_value = "paper")]
        scenario: String,
        #[arg(long, default_value_t = 20, value_parser = team_size)]
        robots: usize,
        #[arg(long, default_value_t = 120_000, value_parser = at_least_one)]
        instances: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Worker threads; instances are split between them.
        #[arg(long, default_value_t = 2, value_parser = at_least_one)]
        threads: usize,
    },
    /// Play an episode with robot-node processes over iceoryx2 and record every step.
    Serve(crate::serve::ServeArgs),
    /// Draw a recorded episode as an animated GIF and/or one PNG per step.
    ///
    /// Each frame shows the map, the targets (covered this step or not), every robot with the
    /// sweep of its executed primitive, the links within r_c, and the step's coverage against
    /// greedy. The record is `world-sim serve`'s, JSON lines or MCAP, or `launch --record`'s.
    Render {
        /// The episode record: JSON lines or MCAP.
        #[arg(long, value_name = "FILE")]
        record: PathBuf,
        /// Write the animated GIF here.
        #[arg(long, value_name = "FILE.gif", required_unless_present = "png")]
        out: Option<PathBuf>,
        /// Write one PNG per step into this directory (step-00042.png).
        #[arg(long, value_name = "DIR")]
        png: Option<PathBuf>,
        /// Steps to draw: a..b (b excluded), a..=b, a.., ..b, or one step a [default: all].
        #[arg(long, value_name = "a..b")]
        frames: Option<StepRange>,
        /// About how many pixels the map's longer side takes.
        #[arg(long, default_value_t = RenderOptions::default().map_px, value_parser = clap::value_parser!(u32).range(16..=8192))]
        map_px: u32,
        /// How long each GIF frame shows, in milliseconds.
        #[arg(long, default_value_t = RenderOptions::default().frame_ms)]
        frame_ms: u32,
    },
    /// Play an episode in this process with the centralized greedy as the team, and write its
    /// record as `serve` does: an episode to render without starting robot processes.
    Play {
        /// A preset (paper, paper-text) or a scenario .toml file.
        #[arg(long, default_value = "paper")]
        scenario: String,
        #[arg(long, value_parser = team_size)]
        robots: usize,
        #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u64).range(1..))]
        steps: u64,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// The record: JSON lines, or MCAP if the name ends in .mcap.
        #[arg(long, value_name = "FILE")]
        record: PathBuf,
    },
    /// Write a record (JSON lines) as MCAP, one channel per message kind (see docs/recording.md).
    Mcap {
        /// The episode record: JSON lines (or MCAP).
        #[arg(long, value_name = "FILE")]
        record: PathBuf,
        #[arg(long, value_name = "FILE.mcap")]
        out: PathBuf,
    },
}

/// A command that failed; it shows as the error it wraps, causes included.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Compare(#[from] CompareError),
    #[error(transparent)]
    Instance(#[from] InstanceError),
    #[error(transparent)]
    Recording(#[from] RecordingError),
    #[error(transparent)]
    Serve(#[from] ServeError),
    #[error("cannot render {path}")]
    Render {
        path: String,
        #[source]
        source: RenderError,
    },
    #[error(transparent)]
    Write(#[from] support::WriteError),
    #[error("optimum on {robots} robots may take very long (limit {limit} without --force)")]
    OptimumTooLarge { robots: usize, limit: usize },
    #[error("scenario `{scenario}` gives no linked instance of {robots} robots")]
    NoInstance { scenario: String, robots: usize },
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

impl CliError {
    /// Whether what the user gave is at fault (exit code 2) rather than the machine (1): a
    /// file that cannot be written, an episode that fails on the way, is not bad input.
    /// The process's exit code: a serve's own ([`ServeError::exit_code`]), else 2 for bad
    /// input and 1 for a failure while running.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Serve(e) => e.exit_code(),
            e if e.is_bad_input() => 2,
            _ => 1,
        }
    }

    pub fn is_bad_input(&self) -> bool {
        match self {
            CliError::Scenario(_)
            | CliError::Compare(_)
            | CliError::OptimumTooLarge { .. }
            | CliError::NoInstance { .. } => true,
            CliError::Instance(e) => !matches!(e, InstanceError::Write { .. }),
            CliError::Recording(e) => !matches!(e, RecordingError::Write { .. }),
            CliError::Serve(e) => e.is_bad_input(),
            CliError::Render { source, .. } => !matches!(
                source,
                RenderError::Write { .. } | RenderError::Encode { .. } | RenderError::Draw { .. }
            ),
            CliError::Write(_) | CliError::Json(_) => false,
        }
    }
}

/// Runs one command; what it prints goes to stdout, progress to stderr.
pub fn run(command: Command) -> Result<(), CliError> {
    match command {
        Command::Instance {
            scenario,
            robots,
            seed,
            trial,
            out,
        } => instance::instance(&scenario, robots, seed, trial, out.as_deref()),
        Command::Solve {
            instance,
            planner,
            seed,
        } => instance::solve(&instance, planner, seed),
        Command::Compare {
            scenario,
            robots,
            trials,
            planners,
            seed,
            json,
            force,
        } => compare::compare(
            &scenario,
            robots,
            trials,
            &planners,
            seed,
            json.as_deref(),
            force,
        ),
        Command::Throughput {
            scenario,
            robots,
            instances,
            seed,
            threads,
        } => compare::throughput(&scenario, robots, instances, seed, threads),
        Command::Serve(args) => episode::serve(&args),
        Command::Render {
            record,
            out,
            png,
            frames,
            map_px,
            frame_ms,
        } => episode::render(
            &record,
            ::episode::render::Outputs {
                gif: out.as_deref(),
                png_dir: png.as_deref(),
            },
            frames.unwrap_or(StepRange::ALL),
            RenderOptions { map_px, frame_ms },
        ),
        Command::Play {
            scenario,
            robots,
            steps,
            seed,
            record,
        } => episode::play(&scenario, robots, steps, seed, &record),
        Command::Mcap { record, out } => episode::mcap(&record, &out),
    }
}

fn team_size(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(0) => Err("a team needs at least 1 robot, got 0".into()),
        Ok(n) => Ok(n),
        Err(_) => Err(format!("`{s}` is not a team size (a positive integer)")),
    }
}

fn at_least_one(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(0) => Err("must be at least 1, got 0".into()),
        Ok(n) => Ok(n),
        Err(_) => Err(format!("`{s}` is not a positive integer")),
    }
}

/// A progress bar on stderr counting `unit`s (instances, frames).
fn progress_bar(len: u64, unit: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {unit}, eta {{eta}}"
        ))
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar
}
