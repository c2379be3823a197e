//! The robot process's command line and entry point, in the library so that another binary
//! (the launcher) can host a robot process without a separate executable.

mod args;
mod clocked;
mod robot_config;
mod safety_args;

pub use robot_config::RobotConfigArgs;
pub use safety_args::SafetyArgs;

use crate::ipc::{self, IpcError, IpcRobot};
use crate::policy::{Decent, Gnn, Myopic, Random};
use crate::sensor::log::SensorLogWriter;
use crate::weights::WeightsInbox;
use crate::{
    Actuator, Neighbourhood, Policy, Radio, Robot, RobotError, RunSummary, Sensor, SensorError,
};
use std::path::PathBuf;
use std::time::Duration;
use tracking::{PolicyKind, RobotId};
use wire::zenoh::{ZenohEndpoints, open_session};
use wire::{Hosts, RunName};

/// How long a robot waits for its neighbours' messages of one exchange, unless told.
pub const DEFAULT_HOP_DEADLINE_US: u64 = 50_000;

/// Arguments of `robot-node`.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct RobotArgs {
    /// The run this robot belongs to (isolates its iceoryx2 services).
    #[arg(long)]
    pub run: RunName,
    /// This robot's id, 0..N.
    #[arg(long)]
    pub id: RobotId,
    /// gnn, decent, myopic or random.
    #[arg(long, value_parser = crate::policy::robot_policy)]
    pub policy: PolicyKind,
    /// Weights bundle of the gnn policy (default: the bundle shipped with this build).
    #[arg(long)]
    pub weights: Option<PathBuf>,
    /// The team's public key (`coordinator keygen`): pushed bundles must be signed with it.
    #[arg(long, value_name = "FILE")]
    pub team_key: Option<PathBuf>,
    #[command(flatten)]
    pub robot: RobotConfigArgs,
    #[command(flatten)]
    pub safety: SafetyArgs,
    /// Team size: links to robots 0..N are opened before the first step, so that none is
    /// opened during the episode (without it, links open as robots come into sensing range).
    #[arg(long, value_name = "N")]
    pub team: Option<u32>,
    /// How long to wait for the neighbours' messages of one exchange.
    #[arg(long, default_value_t = DEFAULT_HOP_DEADLINE_US)]
    pub hop_deadline_us: u64,
    /// Fault injection: delay every decision by this much.
    #[arg(long)]
    pub slow_us: Option<u64>,
    /// Seed of the random policy (each robot draws its own stream from it).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Read this robot's readings from a sensor log (`--record-sensors`) instead of
    /// world-sim. Back to back, actions printed as JSON lines; on the team clock
    /// (--clock-epoch-ms, --clock-period-ms), step k at slot k, talking to the team and
    /// sending actions to the run's action service.
    #[arg(long, value_name = "FILE")]
    pub replay: Option<PathBuf>,
    /// Write this robot's sensor log: every reading as received, a JSON line per step, with
    /// the weights versions announced and the bundles pushed (see docs/sensors.md).
    #[arg(long, value_name = "FILE")]
    pub record_sensors: Option<PathBuf>,
    #[command(flatten)]
    pub clock: crate::team_clock::TeamClockArgs,
    /// Append a JSON line per decision (step, primitive, weights version, logits, and when
    /// the observation arrived and the decision was made, in Unix nanoseconds) here.
    #[arg(long)]
    pub decisions: Option<PathBuf>,
    /// How long to wait for world-sim to appear.
    #[arg(long, default_value_t = 30_000)]
    pub startup_grace_ms: u64,
    /// The team spans this many hosts: robot j lives on host j % K, world-sim on host 0.
    /// Robots of one host talk over its iceoryx2 domain, of different hosts over zenoh
    /// (which needs the zenoh flags below).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub hosts: u32,
    #[command(flatten)]
    pub zenoh: ZenohEndpoints,
    #[command(flatten)]
    pub faults: crate::net::LinkFaultArgs,
    #[command(flatten)]
    pub ros2: crate::ros2::Ros2Args,
}

/// Why a robot process could not run its episode.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error(transparent)]
    Ipc(#[from] IpcError),
    #[error(transparent)]
    Net(#[from] crate::net::NetError),
    #[error(transparent)]
    Zenoh(#[from] wire::WireError),
    #[error("{0}")]
    Arguments(&'static str),
    #[error(transparent)]
    TeamKey(#[from] models::signing::SigningError),
    #[error(transparent)]
    Robot(#[from] RobotError),
    #[error("the sensor log {path} holds no valid line of robot {robot}")]
    EmptyReplay { path: PathBuf, robot: RobotId },
    #[error(transparent)]
    Clock(#[from] crate::team_clock::ClockError),
    #[error(
        "the team clock numbers the steps of a robot without world-sim: it needs --replay (or a sensor of your own, see examples/custom_sensor.rs)"
    )]
    ClockWithWorld,
    #[error(transparent)]
    SensorLog(#[from] crate::sensor::log::SensorLogError),
    #[error("reading the sensor log {path}: {source}")]
    Replay {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("creating the decision log {path}: {source}")]
    DecisionLog {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("writing the decision log {path}: {source}")]
    WriteDecisions {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("loading the weights {path}: {source}")]
    Weights {
        path: PathBuf,
        source: models::BundleError,
    },
    #[error("policy {0} needs the whole team's coverage sets: a robot cannot run it")]
    Centralized(PolicyKind),
    #[error("the weights {path}: {source}")]
    OtherRobots {
        path: String,
        source: crate::policy::UnfitBundle,
    },
}

impl NodeError {
    /// The process's exit code for this error (the README's rule): 2 when the arguments or
    /// their files are at fault, 128 + n when signal n stopped the robot, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            e if e.is_bad_input() => 2,
            NodeError::Robot(RobotError::Sensor(SensorError::Stopped { signal })) => {
                u8::try_from(128 + signal).unwrap_or(1)
            }
            _ => 1,
        }
    }

    /// Whether the arguments, not the run, are at fault.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            NodeError::Replay { .. }
                | NodeError::EmptyReplay { .. }
                | NodeError::Weights { .. }
                | NodeError::DecisionLog { .. }
                | NodeError::OtherRobots { .. }
                | NodeError::Centralized(_)
                | NodeError::Arguments(_)
                | NodeError::TeamKey(_)
                | NodeError::Clock(_)
                | NodeError::ClockWithWorld
                | NodeError::SensorLog(_)
                | NodeError::Zenoh(wire::WireError::NoTls(_))
        )
    }
}

fn policy(args: &RobotArgs) -> Result<Box<dyn Policy>, NodeError> {
    let config = args.robot.config();
    Ok(match args.policy {
        PolicyKind::Decent => Box::new(Decent { robot: config }),
        PolicyKind::Myopic => Box::new(Myopic),
        PolicyKind::Optimum | PolicyKind::Greedy | PolicyKind::Polished => {
            return Err(NodeError::Centralized(args.policy));
        }
        PolicyKind::Random => Box::new(Random::new(args.seed, args.id)),
        PolicyKind::Gnn => {
            let bundle = match &args.weights {
                Some(path) => models::Bundle::load(path).map_err(|source| NodeError::Weights {
                    path: path.clone(),
                    source,
                })?,
                None => models::shipped_bundle(&config),
            };
            let gnn = Gnn::new(&bundle, &config).map_err(|source| NodeError::OtherRobots {
                path: args.weights.as_ref().map_or_else(
                    || "shipped with this build".to_owned(),
                    |p| p.display().to_string(),
                ),
                source,
            })?;
            match &args.team_key {
                Some(path) => {
                    Box::new(gnn.with_team_key(models::signing::TeamPublicKey::load(path)?))
                }
                None => Box::new(gnn),
            }
        }
    })
}

/// The links to open at start-up: to the whole team, if the robot knows it and talks.
fn links(args: &RobotArgs, policy: &dyn Policy) -> Option<ipc::Links> {
    Some(ipc::Links {
        peers: (0..args.team?).collect(),
        kind: policy.message_kind()?,
    })
}

/// Runs robot `args.id` until its episode ends, then tidies its host's iceoryx2 domain if it
/// was the last of it.
pub fn run_robot(args: &RobotArgs) -> Result<RunSummary, NodeError> {
    let summary = play(args);
    let hosts = Hosts::new(args.hosts).unwrap_or(Hosts::ONE);
    if let Err(e) = wire::tidy_domain(&hosts.domain_of(&args.run, args.id)) {
        tracing::debug!("could not tidy the host's iceoryx2 domain: {e}");
    }
    summary
}

fn play(args: &RobotArgs) -> Result<RunSummary, NodeError> {
    let policy = policy(args)?;
    if args.ros2.ros2 {
        return clocked::ros2(args, policy);
    }
    let hosts = Hosts::joined_by(args.hosts, &args.zenoh).map_err(NodeError::Arguments)?;
    if hosts.count() == 1 && !args.faults.faults().is_none() {
        return Err(NodeError::Arguments(
            "the link faults (--link-loss, --link-delay-ms, --partition) act between hosts: they need --hosts above 1",
        ));
    }
    if args.clock.epoch_ms.is_some() && args.replay.is_none() {
        return Err(NodeError::ClockWithWorld);
    }
    if hosts.count() > 1 && args.replay.is_none() {
        let session = open_session(&args.zenoh)?;
        let placement = crate::net::Placement {
            hosts,
            faults: args.faults.faults(),
            seed: args.seed,
        };
        let robot = crate::net::connect(
            &args.run,
            args.id,
            placement,
            session,
            links(args, policy.as_ref()).as_ref(),
            Duration::from_millis(args.startup_grace_ms),
        )?;
        return drive(
            args,
            robot.sensor,
            robot.radio,
            robot.actuator,
            policy,
            Some(robot.weights),
        );
    }
    match &args.replay {
        Some(path) => clocked::replay(args, path, policy),
        None => {
            let IpcRobot {
                sensor,
                radio,
                actuator,
                weights,
            } = ipc::connect(
                &args.run,
                args.id,
                links(args, policy.as_ref()).as_ref(),
                Duration::from_millis(args.startup_grace_ms),
            )?;
            drive(
                args,
                sensor,
                radio,
                actuator,
                policy,
                Some(Box::new(weights)),
            )
        }
    }
}

fn drive(
    args: &RobotArgs,
    sensor: impl Sensor,
    radio: impl Radio + 'static,
    actuator: impl Actuator,
    policy: Box<dyn Policy>,
    weights: Option<Box<dyn WeightsInbox>>,
) -> Result<RunSummary, NodeError> {
    let decisions = match &args.decisions {
        Some(path) => {
            let file = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(path)
                .map_err(|source| NodeError::DecisionLog {
                    path: path.clone(),
                    source,
                })?;
            Some(crate::DecisionLog::new(std::io::BufWriter::new(file)))
        }
        None => None,
    };
    let sensor_log = match &args.record_sensors {
        Some(path) => Some(SensorLogWriter::create(path)?),
        None => None,
    };
    let safety = args.safety.stage(args.robot.config());
    let mut hood = Neighbourhood::new(Box::new(radio), Duration::from_micros(args.hop_deadline_us))
        .with_lost_links(safety.lost_link_steps());
    if let Some(clock) = args.clock.clock()? {
        hood = hood.with_team_clock(clock);
    }
    let mut robot = Robot {
        id: args.id,
        sensor,
        actuator,
        policy,
        hood,
        config: args.robot.config(),
        safety,
        slow: args.slow_us.map(Duration::from_micros),
        weights,
        decisions,
        sensor_log,
    };
    let summary = robot.run().map_err(|e| match (e, &args.decisions) {
        (RobotError::Decisions(source), Some(path)) => NodeError::WriteDecisions {
            path: path.clone(),
            source,
        },
        (e, _) => NodeError::Robot(e),
    })?;
    tracing::info!(
        robot = args.id,
        steps = summary.steps,
        policy_errors = summary.policy_errors,
        "episode over"
    );
    Ok(summary)
}
