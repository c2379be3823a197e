//! `world-sim serve`: the simulator process of a decentralized run.
//!
//! Per step it hands every robot its observation, collects the actions until the deadline (a
//! missing one counts as staying in place and is reported), scores `f(U)` against the
//! centralized greedy on the same state, moves robots and targets, and appends a line to the
//! record. The loop ([`run_episode`]) is written against a [`Team`], so tests can drive it
//! without processes; [`IpcTeam`] is the team of robot processes over iceoryx2 on one host,
//! [`HostsTeam`] a team spread over hosts (iceoryx2 on world-sim's, zenoh to the others).

mod capacity;
mod episode;
mod greedy_team;
mod hosts;
mod ipc;
mod net;
mod outputs;
mod team;
mod wake_gate;

pub use self::episode::Episode;
pub use greedy_team::{GreedyTeam, greedy_record};
pub use hosts::HostsTeam;
pub use ipc::IpcTeam;
pub use net::ZenohTeam;
pub use outputs::StepSink;
pub(crate) use team::{ActionInbox, collect_until};
pub use team::{Received, Team};

use crate::{Scenario, ScenarioError};
use ::episode::view::{DEFAULT_ADDRESS, LiveView, LiveViewError};
use ::episode::{RobotRecord, StepRecord};
use outputs::RecordFile;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tracking::action::micros;
use tracking::planner::greedy;
use tracking::rollout::TeamSwitch;
use tracking::{Detections, Primitive};
use wire::zenoh::{ZenohEndpoints, open_session};
use wire::{Hosts, MAX_ROBOTS, RunName, WireError};

/// Arguments of `world-sim serve`.
#[derive(clap::Args, Clone, Debug)]
pub struct ServeArgs {
    /// The run to serve (isolates its iceoryx2 services).
    #[arg(long)]
    pub run: RunName,
    /// Team size.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_ROBOTS as i64))]
    pub robots: u32,
    /// Steps to play.
    #[arg(long)]
    pub steps: u64,
    /// A preset (paper, paper-text) or a scenario .toml file.
    #[arg(long, default_value = "paper")]
    pub scenario: String,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// How long a step waits for the robots' actions.
    #[arg(long, default_value_t = 1000)]
    pub deadline_ms: u64,
    /// The team's control period: a step starts at most this often (0: as soon as the last
    /// one is done). A real team runs at a fixed rate; pacing also leaves room to push
    /// weights into a running episode.
    #[arg(long, default_value_t = 0)]
    pub period_ms: u64,
    /// Record every step in this file: JSON lines, or MCAP if it ends in .mcap (the record's
    /// channels and Foxglove's scene, plots and log; see docs/recording.md).
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Serve the team live to Foxglove on this address (port 0: any free port); the bound
    /// address is printed on stderr, and on stdout as {"foxglove_address": ...}.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = DEFAULT_ADDRESS)]
    pub foxglove: Option<SocketAddr>,
    /// Wake the robots one group of talking robots at a time, the next group once fewer than
    /// this many woken robots are still deciding (0: all at once). Set to the host's cores,
    /// a robot's decision latency is what it would be with a core of its own, less queueing
    /// behind unrelated robots; the team step grows by the gaps between groups.
    #[arg(long, default_value_t = 0)]
    pub wake_limit: u32,
    /// How long to wait for every robot to connect before the first step.
    #[arg(long, default_value_t = 30_000)]
    pub startup_timeout_ms: u64,
    /// The team spans this many hosts: robot j lives on host j % K, world-sim on host 0.
    /// Robots of other hosts are reached over zenoh (which needs the zenoh flags below).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub hosts: u32,
    #[command(flatten)]
    pub zenoh: ZenohEndpoints,
}

/// Why serving failed.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Wire(#[from] WireError),
    #[error("scenario `{scenario}` gives no linked instance of {robots} robots")]
    NoInstance { scenario: String, robots: u32 },
    #[error("run `{0}` already has a live world-sim")]
    AlreadyServed(String),
    #[error("writing the record: {0}")]
    Record(#[from] std::io::Error),
    #[error("the record {path}: {source}")]
    RecordFile {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{0}")]
    Hosts(&'static str),
    #[error(transparent)]
    LiveView(#[from] LiveViewError),
    /// SIGINT or SIGTERM ended the episode between two steps; the record holds every step
    /// played.
    #[error("stopped by signal {signal} after the step in progress")]
    Stopped { signal: i32 },
}

impl ServeError {
    /// The process's exit code: 128 + n when signal n stopped the episode, 2 for bad input,
    /// 1 for a failure while running.
    pub fn exit_code(&self) -> u8 {
        match self {
            ServeError::Stopped { signal } => u8::try_from(128 + signal).unwrap_or(1),
            e if e.is_bad_input() => 2,
            _ => 1,
        }
    }

    /// Whether the arguments, not the run, are at fault (exit code 2).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            ServeError::Scenario(_)
                | ServeError::NoInstance { .. }
                | ServeError::AlreadyServed(_)
                | ServeError::Hosts(_)
                | ServeError::LiveView(_)
                | ServeError::Wire(WireError::NoTls(_))
        )
    }
}

pub(crate) fn port_error(what: &str, e: impl std::fmt::Debug) -> ServeError {
    ServeError::Wire(wire::iceoryx(what, e))
}

/// Totals of a served episode.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EpisodeSummary {
    pub steps: u64,
    pub covered: u64,
    pub greedy_covered: u64,
    pub missing: u64,
}

impl EpisodeSummary {
    /// Coverage relative to the centralized greedy on the same states.
    pub fn ratio(&self) -> f64 {
        if self.greedy_covered == 0 {
            1.0
        } else {
            self.covered as f64 / self.greedy_covered as f64
        }
    }
}

/// The least time the first step waits for the robots (see [`Pace::first_deadline`]).
const FIRST_CONTACT: Duration = Duration::from_secs(5);

/// When steps run: each waits at most `deadline` for the actions, and starts at most every
/// `period` (zero: back to back).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pace {
    pub deadline: Duration,
    pub period: Duration,
    /// The first step's deadline. It also covers the team's first contact: every robot maps
    /// the memory of the neighbours it first hears from, which in a team of 100 on two cores
    /// takes most of a second. Its latency is recorded like any other step's.
    pub first_deadline: Duration,
}

/// Plays `steps` steps of `episode` with `team`, handing each step's [`StepRecord`] to every
/// one of `outputs`. The team is told to stop at the end and the outputs are finished, also
/// when a step fails.
pub fn run_episode(
    episode: &mut Episode,
    steps: u64,
    pace: Pace,
    team: &mut impl Team,
    outputs: &mut [&mut dyn StepSink],
) -> Result<EpisodeSummary, ServeError> {
    let mut summary = EpisodeSummary::default();
    let mut weights = TeamSwitch::default();
    let mut played = Ok(());
    let mut next_start = Instant::now();
    for played_steps in 0..steps {
        if let Some(wait) = next_start.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        if let Some(signal) = team.terminated() {
            played = Err(ServeError::Stopped { signal });
            break;
        }
        next_start = Instant::now() + pace.period;
        let deadline = if played_steps == 0 {
            pace.first_deadline
        } else {
            pace.deadline
        };
        played = play_step(episode, deadline, team, &mut weights, outputs, &mut summary);
        if played.is_err() {
            break;
        }
    }
    let stopped = team.stop(episode.step().saturating_sub(1));
    let finished: Result<(), ServeError> = outputs.iter_mut().try_for_each(|o| o.finish());
    played?;
    stopped?;
    finished?;
    Ok(summary)
}

/// Switches the team's weights when every robot that answered `step` holds the same newer
/// pushed version (see `tracking::rollout`), and says when a robot rejected one.
fn switch_weights(weights: &mut TeamSwitch, step: u64, actions: &[Option<Received>]) {
    let reports = || actions.iter().flatten().map(|r| &r.action);
    if let Some(version) = weights.update(reports()) {
        tracing::info!(
            step = step + 1,
            version,
            "every robot holds the pushed weights: the team switches"
        );
    }
    for r in reports().filter(|r| r.rejected_version > weights.version()) {
        tracing::debug!(
            robot = r.robot,
            version = r.rejected_version,
            "pushed weights rejected"
        );
    }
}

/// One step: observe, collect, score, record, move.
fn play_step(
    episode: &mut Episode,
    deadline: Duration,
    team: &mut impl Team,
    weights: &mut TeamSwitch,
    outputs: &mut [&mut dyn StepSink],
    summary: &mut EpisodeSummary,
) -> Result<(), ServeError> {
    let n = episode.world().robots.len();
    let step = episode.step();
    let world = episode.world();
    let table = world.coverage_table();
    let detections: Vec<Detections> = (0..n).map(|i| world.detect(&table, i, step)).collect();
    let mut slots: Vec<Option<Received>> = vec![None; n];
    let time_unix_ns = support::unix_time_ns();
    let messages_before = team.messages();
    let groups = world.graph().components();
    let published = Instant::now();
    team.observe(step, weights.version(), &detections, &groups)?;
    let late = team.collect(step, published + deadline, &mut slots)?;
    let messages = team.messages().since(messages_before);
    let actions: Vec<Primitive> = slots
        .iter()
        .map(|s| s.map_or(Primitive::Stay, |r| r.action.primitive))
        .collect();
    let truth = world.safety_truth(&actions);
    let line = StepRecord {
        step,
        covered: table.objective(&actions),
        greedy_covered: table.objective(&greedy(&table)),
        missing: (0..n as u32)
            .filter(|&i| slots[i as usize].is_none())
            .collect(),
        late,
        team_latency_us: slots
            .iter()
            .flatten()
            .map(|r| r.at.duration_since(published))
            .max()
            .map_or(0.0, micros),
        weights_version: weights.version(),
        messages,
        robots: slots.iter().flatten().map(robot_record).collect(),
        closest_robots: truth.closest_robots,
        too_close: truth.too_close,
        outside: truth.outside,
        actions: actions.iter().map(|&p| p as u8).collect(),
        time_unix_ns,
        world: Some(world.snapshot()),
    };
    if !line.missing.is_empty() {
        tracing::warn!(step, missing = ?line.missing, "actions missed the deadline");
    }
    summary.steps += 1;
    summary.covered += line.covered as u64;
    summary.greedy_covered += line.greedy_covered as u64;
    summary.missing += line.missing.len() as u64;
    for out in outputs.iter_mut() {
        out.step(&line)?;
    }
    switch_weights(weights, step, &slots);
    episode.advance(&actions);
    Ok(())
}

/// What robot `r.action.robot` reported of its decision, as the record keeps it.
fn robot_record(r: &Received) -> RobotRecord {
    let a = &r.action;
    RobotRecord {
        id: a.robot,
        decision_us: micros(a.decision),
        compute_us: micros(a.compute),
        wait_us: micros(a.wait),
        runnable_us: micros(a.runnable),
        weights_version: a.weights_version,
        neighbours: a.neighbours,
        missed: a.missed,
        first_contacts_missed: a.first_contacts_missed,
        staged_version: a.staged_version,
        rejected_version: a.rejected_version,
        sent: a.sent,
        safety: a.safety.iter().collect(),
    }
}

/// `world-sim serve`: opens the run, waits for the robots, plays the episode, stops the team;
/// then tidies its host's iceoryx2 domain if it was the last of it.
pub fn run_serve(args: &ServeArgs) -> Result<EpisodeSummary, ServeError> {
    let summary = serve(args);
    if let Err(e) = wire::tidy_domain(&args.run.on_host(wire::SIM_HOST)) {
        tracing::debug!("could not tidy the host's iceoryx2 domain: {e}");
    }
    summary
}

fn serve(args: &ServeArgs) -> Result<EpisodeSummary, ServeError> {
    let hosts = Hosts::joined_by(args.hosts, &args.zenoh).map_err(ServeError::Hosts)?;
    let scenario = Scenario::resolve(&args.scenario)?;
    let mut episode =
        Episode::new(&scenario, args.robots as usize, args.seed).ok_or_else(|| {
            ServeError::NoInstance {
                scenario: args.scenario.clone(),
                robots: args.robots,
            }
        })?;
    capacity::warn_if_tight(&scenario, args.robots as usize);
    let pace = Pace {
        deadline: Duration::from_millis(args.deadline_ms),
        period: Duration::from_millis(args.period_ms),
        first_deadline: FIRST_CONTACT.max(Duration::from_millis(args.deadline_ms)),
    };
    let startup = Duration::from_millis(args.startup_timeout_ms);
    // The team's ports are opened first: they refuse a run that is already served, and only
    // a run known to be ours may have its record (re)written.
    if hosts.count() == 1 {
        let ids: Vec<u32> = (0..args.robots).collect();
        let mut team = IpcTeam::open(&args.run, &ids, args.wake_limit)?;
        let mut outputs = Outputs::open(args)?;
        warn_absent(team.wait_ready(startup));
        return outputs.play(&mut episode, args.steps, pace, &mut team);
    }
    let session = open_session(&args.zenoh)?;
    let mut team = HostsTeam::open(&session, &args.run, args.robots, hosts, args.wake_limit)?;
    let mut outputs = Outputs::open(args)?;
    warn_absent(team.wait_ready(startup));
    outputs.play(&mut episode, args.steps, pace, &mut team)
}

/// What `world-sim serve` hands its steps to: the record file and the live view, if asked for.
struct Outputs {
    record: Option<RecordFile>,
    live: Option<LiveView>,
}

impl Outputs {
    /// Starts the live view and creates (or replaces) the record, in that order so that an
    /// address already taken leaves an earlier record alone; then says where the view is.
    fn open(args: &ServeArgs) -> Result<Outputs, ServeError> {
        let live = args.foxglove.map(LiveView::start).transpose()?;
        let record = args.record.as_deref().map(RecordFile::create).transpose()?;
        if let Some(live) = &live {
            let address = live.address();
            // One write, so that the line never interleaves with the robots' on a shared
            // stderr (the launcher's tests read it).
            let line = format!("world-sim: Foxglove live view on ws://{address}\n");
            let _ = std::io::Write::write_all(&mut std::io::stderr(), line.as_bytes());
            println!("{}", serde_json::json!({ "foxglove_address": address }));
        }
        Ok(Outputs { record, live })
    }

    fn play(
        &mut self,
        episode: &mut Episode,
        steps: u64,
        pace: Pace,
        team: &mut impl Team,
    ) -> Result<EpisodeSummary, ServeError> {
        let mut outputs: Vec<&mut dyn StepSink> = Vec::new();
        if let Some(record) = &mut self.record {
            outputs.push(record);
        }
        if let Some(live) = &mut self.live {
            outputs.push(live);
        }
        run_episode(episode, steps, pace, team, &mut outputs)
    }
}

fn warn_absent(absent: Vec<u32>) {
    if !absent.is_empty() {
        tracing::warn!(?absent, "starting without every robot");
    }
}
