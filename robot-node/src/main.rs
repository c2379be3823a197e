//! `robot-node`: one robot of a run, as its own process.
//!
//! Exit codes: 0 when the episode ended (world-sim said stop, disappeared, or the replay
//! ended), 2 for bad arguments, 1 for any other failure.

use anyhow::{Context, Result, bail};
use clap::Parser;
use robot_node::ipc::{self, IpcRobot};
use robot_node::policy::{Decent, Myopic, Random};
use robot_node::{
    Actuator, Neighbourhood, Policy, PolicyKind, Radio, ReplaySensor, Robot, Sensor,
    actuator::JsonLinesActuator,
};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;
use tracking::RobotId;
use tracking::wire::RunName;

#[derive(Parser, Debug)]
#[command(version, about = "One robot of a multi-robot target tracking team")]
struct Cli {
    /// The run this robot belongs to (isolates its iceoryx2 services).
    #[arg(long)]
    run: RunName,
    /// This robot's id, 0..N.
    #[arg(long)]
    id: RobotId,
    /// gnn, decent, myopic or random.
    #[arg(long)]
    policy: PolicyKind,
    /// Weights bundle of the gnn policy.
    #[arg(long)]
    weights: Option<PathBuf>,
    /// Robots within this distance are neighbours (the paper's r_c).
    #[arg(long, default_value_t = 10.0)]
    communication_range: f32,
    /// How long to wait for the neighbours' messages of one exchange.
    #[arg(long, default_value_t = 50_000)]
    hop_deadline_us: u64,
    /// Fault injection: delay every decision by this much.
    #[arg(long)]
    slow_us: Option<u64>,
    /// Seed of the random policy (each robot draws its own stream from it).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Read observations from this JSON-lines file instead of world-sim, and print actions
    /// as JSON lines.
    #[arg(long)]
    replay: Option<PathBuf>,
    /// How long to wait for world-sim to appear.
    #[arg(long, default_value_t = 30_000)]
    startup_grace_ms: u64,
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("robot-node: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn policy(cli: &Cli) -> Result<Box<dyn Policy>> {
    Ok(match cli.policy {
        PolicyKind::Decent => Box::new(Decent {
            range: cli.communication_range,
        }),
        PolicyKind::Myopic => Box::new(Myopic),
        PolicyKind::Random => Box::new(Random::new(cli.seed, cli.id)),
        PolicyKind::Gnn => bail!("the gnn policy is not available in this build"),
    })
}

fn run(cli: Cli) -> Result<()> {
    let policy = policy(&cli)?;
    let hop_deadline = Duration::from_micros(cli.hop_deadline_us);
    match &cli.replay {
        Some(path) => {
            let file =
                std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
            let radio = ipc::connect_radio(&cli.run, cli.id)?;
            drive(
                &cli,
                ReplaySensor::new(cli.id, std::io::BufReader::new(file)),
                radio,
                JsonLinesActuator(std::io::stdout().lock()),
                policy,
                hop_deadline,
            )
        }
        None => {
            let IpcRobot {
                sensor,
                radio,
                actuator,
            } = ipc::connect(
                &cli.run,
                cli.id,
                Duration::from_millis(cli.startup_grace_ms),
            )?;
            drive(&cli, sensor, radio, actuator, policy, hop_deadline)
        }
    }
}

fn drive(
    cli: &Cli,
    sensor: impl Sensor,
    radio: impl Radio + 'static,
    actuator: impl Actuator,
    policy: Box<dyn Policy>,
    hop_deadline: Duration,
) -> Result<()> {
    let mut robot = Robot {
        id: cli.id,
        sensor,
        actuator,
        policy,
        hood: Neighbourhood::new(Box::new(radio), hop_deadline),
        communication_range: cli.communication_range,
        slow: cli.slow_us.map(Duration::from_micros),
    };
    let summary = robot.run()?;
    tracing::info!(
        robot = cli.id,
        steps = summary.steps,
        policy_errors = summary.policy_errors,
        "episode over"
    );
    Ok(())
}
