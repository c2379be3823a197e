//! `world-sim`: draw instances, solve them, compare the classical planners, serve and play
//! episodes, and render their records.
//!
//! Bad input (unknown scenario or planner, an empty team, a malformed or inconsistent
//! instance file) ends with one line on stderr and exit code 2; other failures (a file that
//! cannot be written) with exit code 1.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;
use tracking::planner::{Planner, greedy};
use world_sim::compare::{
    Case, Classical, CompareSpec, Policy, compare, draw_instance, policy_rng_key,
};
use world_sim::instance::write_atomically;
use world_sim::recording;
use world_sim::render::{Outputs, RenderOptions, StepRange};
use world_sim::{Instance, Scenario};

#[derive(Parser)]
#[command(
    version,
    about = "World simulator and classical planners for multi-robot target tracking"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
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
        /// opt, greedy, decent, myopic or random.
        #[arg(long)]
        planner: Planner,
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
            default_value = "opt,greedy,decent,myopic,random"
        )]
        planners: Vec<Planner>,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Also write the report as JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Run opt on teams larger than 16 (exact, but its time grows exponentially).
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
    Serve(world_sim::serve::ServeArgs),
    /// Draw a recorded episode as an animated GIF and/or one PNG per step.
    ///
    /// Each frame shows the map, the targets (covered this step or not), every robot with the
    /// sweep of its executed primitive, the links within r_c, and the step's coverage against
    /// greedy. The record is `world-sim serve`'s JSON lines or `launch --record FILE.mcap`.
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

/// Largest team `compare` runs opt on without `--force`: measured on `paper`, opt's median
/// per instance is about 6 ms at N = 14 and 25 ms at N = 16, and it grows by about 4x per
/// two robots, so 1000 trials at N = 20 already take hours.
const OPT_LIMIT: usize = 16;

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

/// An error caused by what the user gave us: exit code 2.
///
/// It shows as the error it wraps, causes included, so the message is the same as without it.
#[derive(Debug)]
struct BadInput(anyhow::Error);

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for BadInput {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.source()
    }
}

fn bad_input(e: impl Into<anyhow::Error>) -> anyhow::Error {
    BadInput(e.into()).into()
}

fn main() -> ExitCode {
    wire::quiet_iceoryx_log();
    support::logging::init("warn");
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("{}", one_line(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&chain(&e)));
            ExitCode::from(if e.is::<BadInput>() { 2 } else { 1 })
        }
    }
}

/// The error and its causes joined by ": ", leaving out a cause whose text the message before
/// it already shows (several library errors print their source themselves).
fn chain(e: &anyhow::Error) -> String {
    let mut shown = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !shown.contains(&text) {
            if !shown.is_empty() {
                shown.push_str(": ");
            }
            shown.push_str(&text);
        }
    }
    shown
}

/// Clap's message without its usage block, on one line.
fn one_line(message: &str) -> String {
    message
        .lines()
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

fn run(command: Command) -> Result<()> {
    match command {
        Command::Instance {
            scenario,
            robots,
            seed,
            trial,
            out,
        } => instance(&scenario, robots, seed, trial, out.as_deref()),
        Command::Solve {
            instance,
            planner,
            seed,
        } => solve(&instance, planner, seed),
        Command::Compare {
            scenario,
            robots,
            trials,
            planners,
            seed,
            json,
            force,
        } => run_compare(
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
        } => throughput(&scenario, robots, instances, seed, threads),
        Command::Serve(args) => serve(&args),
        Command::Render {
            record,
            out,
            png,
            frames,
            map_px,
            frame_ms,
        } => render(
            &record,
            Outputs {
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
        } => play(&scenario, robots, steps, seed, &record),
        Command::Mcap { record, out } => {
            let steps = recording::read(&record).map_err(bad_input)?;
            recording::write_mcap(&steps, &out)?;
            println!(
                "{}",
                serde_json::json!({"steps": steps.len(), "out": out.display().to_string()})
            );
            Ok(())
        }
    }
}

fn play(scenario: &str, robots: usize, steps: u64, seed: u64, record: &Path) -> Result<()> {
    let s = resolve(scenario)?;
    let mut episode = world_sim::serve::Episode::new(&s, robots, seed).ok_or_else(|| {
        bad_input(anyhow::anyhow!(
            "scenario `{scenario}` gives no linked instance of {robots} robots"
        ))
    })?;
    let lines = world_sim::serve::greedy_record(&mut episode, steps)?;
    if recording::is_mcap_path(record) {
        recording::write_mcap(&lines, record)?;
    } else {
        let mut text = String::new();
        for line in &lines {
            text.push_str(&serde_json::to_string(line)?);
            text.push('\n');
        }
        write_atomically(record, text.as_bytes())
            .with_context(|| format!("cannot write {}", record.display()))?;
    }
    let covered: usize = lines.iter().map(|l| l.covered).sum();
    let greedy: usize = lines.iter().map(|l| l.greedy_covered).sum();
    println!(
        "{}",
        serde_json::json!({"steps": lines.len(), "covered": covered, "greedy_covered": greedy, "record": record.display().to_string()})
    );
    Ok(())
}

fn render(
    record: &Path,
    outputs: Outputs<'_>,
    frames: StepRange,
    options: RenderOptions,
) -> Result<()> {
    use world_sim::render::RenderError;
    let steps = recording::read(record).map_err(bad_input)?;
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} frames, eta {eta}")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    let rendered = world_sim::render::render(&steps, frames, outputs, options, |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();
    let rendered = rendered.map_err(|e| {
        let shown = format!("cannot render {}", record.display());
        match e {
            RenderError::Write { .. } | RenderError::Encode { .. } | RenderError::Draw { .. } => {
                anyhow::Error::from(e).context(shown)
            }
            e => bad_input(anyhow::Error::from(e).context(shown)),
        }
    })?;
    println!(
        "{}",
        serde_json::json!({
            "frames": rendered.frames,
            "width": rendered.size.0,
            "height": rendered.size.1,
            "gif": outputs.gif.map(|p| p.display().to_string()),
            "png": rendered.pngs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        })
    );
    Ok(())
}

fn serve(args: &world_sim::serve::ServeArgs) -> Result<()> {
    use world_sim::serve::ServeError;
    let summary = world_sim::serve::run_serve(args).map_err(|e| match e {
        ServeError::Scenario(_) | ServeError::NoInstance { .. } | ServeError::AlreadyServed(_) => {
            bad_input(e)
        }
        e => e.into(),
    })?;
    println!(
        "{}",
        serde_json::json!({
            "steps": summary.steps,
            "covered": summary.covered,
            "greedy_covered": summary.greedy_covered,
            "coverage_ratio": summary.ratio(),
            "missing": summary.missing,
        })
    );
    Ok(())
}

fn resolve(scenario: &str) -> Result<Scenario> {
    Scenario::resolve(scenario).map_err(bad_input)
}

fn instance(
    scenario: &str,
    robots: usize,
    seed: u64,
    trial: usize,
    out: Option<&Path>,
) -> Result<()> {
    let s = resolve(scenario)?;
    let world = draw_instance(&s, seed, robots, trial).map_err(bad_input)?;
    let file = Instance::from_world(scenario, &world);
    match out {
        Some(path) => file.save(path)?,
        None => println!("{}", serde_json::to_string(&file)?),
    }
    Ok(())
}

#[derive(Serialize)]
struct Solution<'a> {
    planner: &'a str,
    actions: Vec<usize>,
    covered: usize,
    seconds: f64,
}

fn solve(path: &Path, planner: Planner, seed: u64) -> Result<()> {
    let (file, scenario) = Instance::load(path).map_err(bad_input)?;
    let world = file.world(&scenario);
    let table = world.coverage_table();
    let graph = world.graph();
    // The random planner draws as on trial 0 of `compare --seed S` at this team size.
    let case = Case {
        world: &world,
        table: &table,
        graph: &graph,
        rng_key: policy_rng_key(seed, world.robots.len(), 0),
    };
    let decision = Classical(planner).decide(&case);
    let solution = Solution {
        planner: planner.name(),
        actions: decision.actions.iter().map(|p| p.index()).collect(),
        covered: table.objective(&decision.actions),
        seconds: decision.time.as_secs_f64(),
    };
    println!("{}", serde_json::to_string(&solution)?);
    Ok(())
}

fn run_compare(
    scenario: &str,
    robots: Vec<usize>,
    trials: usize,
    planners: &[Planner],
    seed: u64,
    json: Option<&Path>,
    force: bool,
) -> Result<()> {
    let s = resolve(scenario)?;
    if let Some(&n) = robots.iter().find(|&&n| n > OPT_LIMIT)
        && planners.contains(&Planner::Opt)
        && !force
    {
        return Err(bad_input(anyhow::anyhow!(
            "opt on {n} robots may take very long (limit {OPT_LIMIT} without --force)"
        )));
    }
    let spec = CompareSpec {
        scenario: s,
        scenario_name: scenario.to_owned(),
        robots,
        trials,
        seed,
    };
    let mut classical: Vec<Classical> = planners.iter().map(|&p| Classical(p)).collect();
    let mut policies: Vec<&mut dyn Policy> =
        classical.iter_mut().map(|p| p as &mut dyn Policy).collect();
    let bar = ProgressBar::new((spec.robots.len() * trials) as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} instances, eta {eta}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    let report = compare(&spec, &mut policies, |done, _| {
        bar.set_position(done as u64)
    })
    .map_err(bad_input)?;
    bar.finish_and_clear();
    print!("{}", report.table());
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&report)?;
        write_atomically(path, text.as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))?;
        tracing::info!(path = %path.display(), "report written");
    }
    Ok(())
}

#[derive(Serialize)]
struct Throughput {
    scenario: String,
    robots: usize,
    instances: usize,
    threads: usize,
    seconds: f64,
    instances_per_second: f64,
    mean_covered: f64,
}

fn throughput(
    scenario: &str,
    robots: usize,
    instances: usize,
    seed: u64,
    threads: usize,
) -> Result<()> {
    let s = resolve(scenario)?;
    let start = Instant::now();
    let per_thread: Vec<Result<usize, world_sim::compare::CompareError>> =
        std::thread::scope(|scope| {
            let workers: Vec<_> = (0..threads)
                .map(|t| {
                    let s = &s;
                    scope.spawn(move || {
                        let mut covered = 0;
                        for trial in (t..instances).step_by(threads) {
                            let world = draw_instance(s, seed, robots, trial)?;
                            let table = world.coverage_table();
                            covered += table.objective(&greedy(&table));
                        }
                        Ok(covered)
                    })
                })
                .collect();
            workers
                .into_iter()
                .map(|w| w.join().expect("a worker does not panic"))
                .collect()
        });
    let seconds = start.elapsed().as_secs_f64();
    let mut covered = 0;
    for c in per_thread {
        covered += c.map_err(bad_input)?;
    }
    let report = Throughput {
        scenario: scenario.to_owned(),
        robots,
        instances,
        threads,
        seconds,
        instances_per_second: instances as f64 / seconds,
        mean_covered: covered as f64 / instances as f64,
    };
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}
