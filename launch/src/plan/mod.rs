//! The plan layer: the team as it will run ([`TeamConfig`]), built by the inputs layer from
//! flags, launch file and defaults, and checked before any process starts, so that the run
//! and the report read one value for each setting. It knows no flag of the launcher and no
//! process: what each child is told is derived here ([`children`]), in the child's own types.

pub mod children;
mod deadline;
pub mod sensor_logs;

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;
use tracking::PolicyKind;
use tracking::RobotConfig;

pub use deadline::crowded_hop_deadline_us;
use sensor_logs::{ReplayError, SensorLogs};
use wire::RunName;

/// The shipped default run: the README's command.
pub const DEFAULT_ROBOTS: u32 = 20;
pub const DEFAULT_STEPS: u64 = 200;
pub const DEFAULT_POLICY: PolicyKind = PolicyKind::Gnn;
pub const DEFAULT_SCENARIO: &str = "paper";
pub const DEFAULT_MAX_RESPAWNS: u32 = 3;
/// Memory is sampled once a second: often enough that a 20,000-step soak of a minute has
/// dozens of samples per process, rarely enough to cost nothing measurable.
pub const DEFAULT_MEMORY_SAMPLE_MS: u64 = 1000;

/// The first step of a run's clean part. Step 0 is the team's first contact: every robot
/// maps its neighbours' memory, and world-sim gives that step a longer deadline. The
/// steady-state claims of a run (no missed deadline, no memory growth) are made from here.
pub const CLEAN_FROM_STEP: u64 = 1;

/// Everything a launch needs, after merging: the team, world-sim's episode, what the robots
/// are told, what the run writes, and how it is supervised.
#[derive(Clone, Debug, PartialEq)]
pub struct TeamConfig {
    /// The run's name: it isolates the run's shared memory and names its lock.
    pub run: RunName,
    /// Team size.
    pub robots: u32,
    /// Simulated hosts (1: everything on this host's iceoryx2).
    pub hosts: u32,
    /// The zenoh router joining the hosts, once the launcher has started it.
    pub zenoh_router: Option<String>,
    /// The scenario as given: a preset's name or a scenario file.
    pub scenario: String,
    /// The scenario's own name (a preset's, or the `name` in a scenario file).
    pub scenario_name: String,
    /// What every robot is told of itself and the area, read from the scenario so that the
    /// simulator, the robots and their bundles agree.
    pub robot_config: RobotConfig,
    /// The safety rules every robot applies (`--safety`).
    pub safety_rules: tracking::Rules,
    /// Their parameters, the scenario's `[safety]` table.
    pub safety: tracking::SafetyConfig,
    /// Steps of the episode (a replay's: those its logs hold).
    pub steps: u64,
    /// Seed of the episode's instance, and of the link faults.
    pub seed: Option<u64>,
    /// world-sim's per-step deadline for the team's actions, in milliseconds.
    pub deadline_ms: Option<u64>,
    /// world-sim's control period, in milliseconds (`None`: steps back to back).
    pub period_ms: Option<u64>,
    /// world-sim's wake gate (`--wake-limit`; `None`: all robots woken at once).
    pub wake_limit: Option<u32>,
    /// What the run is set up to measure; `Latency` sets the wake gate unless given.
    pub measure: Measure,
    /// Where world-sim serves the team live to Foxglove (`--foxglove`).
    pub foxglove: Option<SocketAddr>,
    /// The team's policy, unless a robot's override says otherwise.
    pub policy: PolicyKind,
    /// The team's weights bundle (`None`: the shipped one), unless overridden.
    pub weights: Option<PathBuf>,
    /// The team's public key, given to every robot.
    pub team_key: Option<PathBuf>,
    /// The robots' hop deadline in microseconds (`None`: the robots' default).
    pub hop_deadline_us: Option<u64>,
    /// Faults on the links between hosts, given to every robot.
    pub faults: robot_node::net::LinkFaultArgs,
    /// Every robot links to every teammate before step 0 (`--link-all`).
    pub link_all: bool,
    /// The launch file's `[[robot]]` deviations, by robot id.
    pub overrides: BTreeMap<u32, RobotSettings>,
    /// The sensor logs the team replays instead of running world-sim, and the team clock
    /// they are replayed on (its epoch set when the launch starts).
    pub replay: Option<Replay>,
    /// Where the run's JSON report goes, if anywhere.
    pub report: Option<PathBuf>,
    /// Where the episode's record is kept (`None`: a temporary file).
    pub record: Option<PathBuf>,
    /// Where the robots write their sensor logs, if they do.
    pub record_sensors: Option<PathBuf>,
    /// Whether a robot that dies while world-sim runs is restarted, and how often at most.
    pub respawn: bool,
    pub max_respawns: u32,
    /// How often every process's memory is sampled (`None`: not sampled).
    pub memory_sample: Option<Duration>,
    /// How long children get between SIGTERM and SIGKILL.
    pub stop_timeout: Duration,
    /// How long world-sim gets to become ready.
    pub ready_timeout: Duration,
}

/// What a run is set up to measure (`--measure`).
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Measure {
    /// The team as it runs on this host: every robot woken at once.
    #[default]
    Team,
    /// Decision latency: world-sim wakes at most as many robots as this host has cores, so
    /// that a robot's decision is not queued behind unrelated robots (the team step grows).
    Latency,
}

/// A team on the team clock without world-sim: replaying sensor logs, or driven over ROS 2.
#[derive(Clone, Debug, PartialEq)]
pub struct Replay {
    /// Where each robot's readings come from.
    pub sensors: ClockedSensors,
    /// The team clock's period.
    pub period_ms: u64,
    /// How long after the launch step 0 begins.
    pub clock_start: Duration,
    /// The clock every robot is given, once the launch has fixed its epoch.
    pub clock: robot_node::team_clock::TeamClockArgs,
}

/// Where the readings of a team without world-sim come from.
#[derive(Clone, Debug, PartialEq)]
pub enum ClockedSensors {
    /// Each robot's sensor log (`--replay-sensors`).
    Logs(SensorLogs),
    /// ROS 2 topics (`--ros2`): each robot a ROS 2 node in `domain`, meeting ROS 2 at the
    /// zenoh router `router`.
    Ros2 { router: String, domain: u32 },
}

/// One robot's deviations from the team's settings.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RobotSettings {
    pub policy: Option<PolicyKind>,
    pub weights: Option<PathBuf>,
    pub hop_deadline_us: Option<u64>,
    pub args: Vec<String>,
}

/// A launch that cannot start as configured.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error(transparent)]
    Replay(#[from] ReplayError),
    #[error(transparent)]
    Clock(#[from] robot_node::team_clock::ClockError),
    #[error(transparent)]
    Scenario(#[from] world_sim::ScenarioError),
    #[error("invalid --run `{name}`: {problem}")]
    RunName { name: String, problem: String },
    #[error("--robots {robots}: the wire sizes every run's services for at most {max} robots")]
    TeamTooLarge { robots: u32, max: usize },
    #[error("--hosts {hosts} must be between 1 and the team size {robots}")]
    Hosts { hosts: u32, robots: u32 },
    #[error("{0}")]
    Faults(String),
    #[error("--foxglove {address}: cannot listen there: {source}")]
    Foxglove {
        address: SocketAddr,
        source: std::io::Error,
    },
    #[error("--team-key: {0}")]
    TeamKey(#[from] models::signing::SigningError),
    #[error("robot {id} is overridden in the launch file but the team has {robots} robots")]
    OverrideOutOfTeam { id: u32, robots: u32 },
    #[error(
        "policy {policy} needs the whole team's coverage sets: robots run one of {}",
        PolicyKind::names(PolicyKind::on_a_robot())
    )]
    Centralized { policy: PolicyKind },
    #[error(
        "robot {id}'s args set {flag}, which the scenario sets for every robot: change the scenario instead"
    )]
    ScenarioFlag { id: u32, flag: String },
    #[error("robot {id}'s args in the launch file: {problem}")]
    RobotArgs { id: u32, problem: String },
    #[error("--weights {path}: {source}")]
    Bundle {
        path: PathBuf,
        source: models::BundleError,
    },
    #[error("weights {weights} do not fit scenario `{scenario}`: {source}")]
    OtherRobots {
        weights: String,
        scenario: String,
        source: robot_node::policy::UnfitBundle,
    },
}

impl TeamConfig {
    /// Checks the plan against what it names, before any process starts: the bundles the
    /// robots would load, the live view's address, the team key, each robot's own args.
    pub fn check(&self) -> Result<(), ConfigError> {
        self.check_bundles()?;
        self.check_foxglove_address()?;
        if let Some(path) = &self.team_key {
            models::signing::TeamPublicKey::load(path)?;
        }
        self.check_robot_args()
    }

    /// Loads every bundle a gnn robot of the team would run and checks that its features were
    /// built for the scenario's robots: before any process starts, so a bad bundle is one
    /// error, not one per robot.
    fn check_bundles(&self) -> Result<(), ConfigError> {
        let mut checked: Vec<Option<&PathBuf>> = Vec::new();
        for id in (0..self.robots).filter(|&id| self.policy_of(id).needs_weights()) {
            let path = self.weights_of(id);
            if checked.contains(&path) {
                continue;
            }
            checked.push(path);
            let bundle = match path {
                Some(path) => models::Bundle::load(path).map_err(|source| ConfigError::Bundle {
                    path: path.clone(),
                    source,
                })?,
                None => models::shipped_bundle(&self.robot_config),
            };
            robot_node::policy::check_bundle(&bundle, &self.robot_config).map_err(|source| {
                ConfigError::OtherRobots {
                    weights: path.map_or_else(
                        || "shipped with this build".to_owned(),
                        |p| p.display().to_string(),
                    ),
                    scenario: self.scenario.clone(),
                    source,
                }
            })?;
            let training = &bundle.manifest().training;
            if !training.trained_on(&self.scenario_name) {
                tracing::warn!(
                    "the weights {} were trained on scenario `{}`, not `{}`: expect less \
                     coverage than measured on theirs",
                    path.map_or_else(
                        || "shipped with this build".to_owned(),
                        |p| p.display().to_string()
                    ),
                    training.scenario,
                    self.scenario_name
                );
            }
        }
        Ok(())
    }

    /// Checks that the live view's address can be listened on (port 0 too: the address may
    /// not be this machine's), before any process starts.
    fn check_foxglove_address(&self) -> Result<(), ConfigError> {
        match self.foxglove {
            Some(address) => std::net::TcpListener::bind(address)
                .map(drop)
                .map_err(|source| ConfigError::Foxglove { address, source }),
            None => Ok(()),
        }
    }

    /// The weights bundle robot `id` runs (`None`: the shipped one).
    pub fn weights_of(&self, id: u32) -> Option<&PathBuf> {
        self.overrides
            .get(&id)
            .and_then(|o| o.weights.as_ref())
            .or(self.weights.as_ref())
    }

    /// The policy robot `id` runs.
    pub fn policy_of(&self, id: u32) -> PolicyKind {
        self.overrides
            .get(&id)
            .and_then(|o| o.policy)
            .unwrap_or(self.policy)
    }

    /// Every policy the team runs, for the report.
    pub fn policies(&self) -> Vec<PolicyKind> {
        let mut all: Vec<PolicyKind> = (0..self.robots).map(|id| self.policy_of(id)).collect();
        all.sort_by_key(|p| p.name());
        all.dedup();
        all
    }
}
