//! The resolved team: launch file, flags and defaults merged once, so the supervisor and the
//! report read one value for each setting.

use crate::cli::LaunchArgs;
use crate::launch_file::{LaunchFile, LaunchFileError};
use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;
use tracking::PolicyKind;
use tracking::RobotConfig;

mod deadline;
mod hosts;

use hosts::hosts_and_faults;

/// The shipped default run: the README's command.
pub const DEFAULT_ROBOTS: u32 = 20;
pub const DEFAULT_STEPS: u64 = 200;
pub const DEFAULT_POLICY: PolicyKind = PolicyKind::Gnn;
pub const DEFAULT_SCENARIO: &str = "paper";
pub const DEFAULT_MAX_RESPAWNS: u32 = 3;
/// Memory is sampled once a second: often enough that a 20,000-step soak of a minute has
/// dozens of samples per process, rarely enough to cost nothing measurable.
pub const DEFAULT_MEMORY_SAMPLE_MS: u64 = 1000;

/// Everything a launch needs, after merging.
#[derive(Clone, Debug, PartialEq)]
pub struct TeamConfig {
    pub robots: u32,
    /// Simulated hosts (1: everything on this host's iceoryx2).
    pub hosts: u32,
    /// The zenoh router joining the hosts, once the launcher has started it.
    pub zenoh_router: Option<String>,
    /// The team's public key, given to every robot.
    pub team_key: Option<PathBuf>,
    /// Faults on the links between hosts, given to every robot.
    pub faults: robot_node::net::LinkFaultArgs,
    pub steps: u64,
    pub policy: PolicyKind,
    pub weights: Option<PathBuf>,
    pub scenario: String,
    /// The scenario's own name (a preset's, or the `name` in a scenario file).
    pub scenario_name: String,
    /// What every robot is told of itself and the area, read from the scenario so that the
    /// simulator, the robots and their bundles agree.
    pub robot_config: RobotConfig,
    pub run: String,
    pub seed: Option<u64>,
    pub deadline_ms: Option<u64>,
    pub period_ms: Option<u64>,
    pub hop_deadline_us: Option<u64>,
    /// world-sim's wake gate (`--wake-limit`; `None`: all robots woken at once).
    pub wake_limit: Option<u32>,
    pub report: Option<PathBuf>,
    pub record: Option<PathBuf>,
    /// Where the robots write their sensor logs, if they do.
    pub record_sensors: Option<PathBuf>,
    /// The sensor logs the team replays instead of running world-sim, and the team clock
    /// they are replayed on (its epoch set when the launch starts).
    pub replay: Option<Replay>,
    pub respawn: bool,
    pub max_respawns: u32,
    /// Every robot links to every teammate before step 0 (`--link-all`).
    pub link_all: bool,
    /// Where world-sim serves the team live to Foxglove (`--foxglove`).
    pub foxglove: Option<SocketAddr>,
    pub overrides: BTreeMap<u32, RobotSettings>,
    /// How often every process's memory is sampled (`None`: not sampled).
    pub memory_sample: Option<Duration>,
    pub stop_timeout: Duration,
    pub ready_timeout: Duration,
}

/// A team replaying sensor logs on the team clock.
#[derive(Clone, Debug, PartialEq)]
pub struct Replay {
    pub logs: crate::replay::SensorLogs,
    /// How long after the launch step 0 begins.
    pub clock_start: Duration,
    /// The clock every robot is given, once the launch has fixed its epoch.
    pub clock: robot_node::team_clock::TeamClockArgs,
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
    File(#[from] LaunchFileError),
    #[error(transparent)]
    Replay(#[from] crate::replay::ReplayError),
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

/// The launch file's `[[robot]]` overrides, checked against a team of `robots`.
fn overrides(
    file: Vec<crate::launch_file::RobotOverride>,
    robots: u32,
) -> Result<BTreeMap<u32, RobotSettings>, ConfigError> {
    let mut overrides = BTreeMap::new();
    for over in file {
        let id = over.id.into_inner();
        if id >= robots {
            return Err(ConfigError::OverrideOutOfTeam { id, robots });
        }
        if let Some(flag) = over.args.iter().find(|a| owned_flag(a)) {
            return Err(ConfigError::ScenarioFlag {
                id,
                flag: flag.clone(),
            });
        }
        overrides.insert(
            id,
            RobotSettings {
                policy: over.policy,
                weights: over.weights,
                hop_deadline_us: over.hop_deadline_us,
                args: over.args,
            },
        );
    }
    Ok(overrides)
}

/// The sensor logs to replay, if `--replay-sensors` (or the file) names them: checked now,
/// before any process starts.
fn replay(
    args: &LaunchArgs,
    file: &LaunchFile,
    robots: Option<u32>,
    period_ms: Option<u64>,
) -> Result<Option<Replay>, ConfigError> {
    let Some(dir) = args
        .replay_sensors
        .as_ref()
        .or(file.replay_sensors.as_ref())
    else {
        return Ok(None);
    };
    if args
        .steps
        .or(file.steps.as_ref().map(|s| *s.get_ref()))
        .is_some()
    {
        return Err(crate::replay::ReplayError::Steps.into());
    }
    let logs = crate::replay::SensorLogs::scan(dir, robots, period_ms)?;
    let start_ms = args
        .clock_start_ms
        .unwrap_or(1000 + 100 * u64::from(logs.robots()));
    let clock = robot_node::team_clock::TeamClockArgs {
        skew: args
            .clock_skew
            .unwrap_or(robot_node::team_clock::DEFAULT_SKEW),
        ..Default::default()
    };
    // Checked now, with a stand-in epoch and the logs' period: a bad skew is bad input.
    robot_node::team_clock::TeamClock::new(0, Duration::from_millis(logs.period_ms), clock.skew)?;
    Ok(Some(Replay {
        logs,
        clock_start: Duration::from_millis(start_ms),
        clock,
    }))
}

/// Whether a robot argument is one of the flags the scenario sets for every robot.
fn owned_flag(arg: &str) -> bool {
    let flag = arg.split('=').next().unwrap_or(arg);
    robot_node::cli::RobotConfigArgs::FLAGS.contains(&flag)
}

/// `Err(problem)` unless `name` is a valid run name (it prefixes iceoryx2 files and names
/// the lock file), by the wire protocol's one rule.
pub fn check_run_name(name: &str) -> Result<(), String> {
    wire::RunName::new(name)
        .map(drop)
        .map_err(|e| e.to_string())
}

impl TeamConfig {
    /// Merges flags over the launch file (if `--file`) over the defaults, and checks the
    /// bundles the robots would load.
    pub fn resolve(args: &LaunchArgs) -> Result<TeamConfig, ConfigError> {
        let file = match &args.file {
            Some(path) => LaunchFile::load(path)?,
            None => LaunchFile::default(),
        };
        let config = TeamConfig::merge(args, file)?;
        config.check_bundles()?;
        config.check_foxglove_address()?;
        if let Some(path) = &config.team_key {
            models::signing::TeamPublicKey::load(path)?;
        }
        Ok(config)
    }

    /// Flags win over `file`; what neither sets takes the shipped default.
    pub fn merge(args: &LaunchArgs, mut file: LaunchFile) -> Result<TeamConfig, ConfigError> {
        let robots_asked = args
            .robots
            .or(file.robots.as_ref().map(|r| *r.get_ref() as u32));
        let period_ms = args.period_ms.or(file.period_ms);
        let replay = replay(args, &file, robots_asked, period_ms)?;
        let robots = replay
            .as_ref()
            .map_or(robots_asked.unwrap_or(DEFAULT_ROBOTS), |r| r.logs.robots());
        if robots as usize > wire::MAX_ROBOTS {
            return Err(ConfigError::TeamTooLarge {
                robots,
                max: wire::MAX_ROBOTS,
            });
        }
        let (hosts, faults) = hosts_and_faults(args, &file, robots)?;
        if replay.is_some() && hosts > 1 {
            return Err(crate::replay::ReplayError::Hosts.into());
        }
        let run = args
            .run
            .clone()
            .or(file.run.map(|r| r.into_inner()))
            .unwrap_or_else(|| format!("run-{}", std::process::id()));
        check_run_name(&run).map_err(|problem| ConfigError::RunName {
            name: run.clone(),
            problem,
        })?;
        let scenario = args
            .scenario
            .clone()
            .or(file.scenario)
            .unwrap_or_else(|| DEFAULT_SCENARIO.to_owned());
        let resolved = world_sim::Scenario::resolve(&scenario)?;
        let robot_config = resolved.robot_config(robots as usize);
        let overrides = overrides(std::mem::take(&mut file.robot), robots)?;
        let config = TeamConfig {
            robots,
            hosts,
            zenoh_router: None,
            team_key: args.team_key.clone().or(file.team_key.clone()),
            faults,
            // A replay lasts as long as its logs.
            steps: replay.as_ref().map_or(
                args.steps
                    .or(file.steps.map(|s| s.into_inner()))
                    .unwrap_or(DEFAULT_STEPS),
                |r| r.logs.steps,
            ),
            policy: args.policy.or(file.policy).unwrap_or(DEFAULT_POLICY),
            weights: args.weights.clone().or(file.weights),
            scenario,
            scenario_name: resolved.name.clone(),
            robot_config,
            run,
            seed: args.seed.or(file.seed),
            deadline_ms: args.deadline_ms.or(file.deadline_ms),
            period_ms,
            wake_limit: args.wake_limit.or(file.wake_limit),
            hop_deadline_us: args
                .hop_deadline_us
                .or(file.hop_deadline_us)
                .or_else(|| deadline::crowded_hop_deadline_us(robots, support::cores())),
            report: args.report.clone().or(file.report),
            record: args.record.clone().or(file.record),
            record_sensors: args.record_sensors.clone().or(file.record_sensors),
            replay,
            respawn: args.respawn_flag().or(file.respawn).unwrap_or(false),
            max_respawns: args
                .max_respawns
                .or(file.max_respawns)
                .unwrap_or(DEFAULT_MAX_RESPAWNS),
            link_all: args.link_all || file.link_all.unwrap_or(false),
            foxglove: args.foxglove.or(file.foxglove),
            overrides,
            memory_sample: Some(
                args.memory_sample_ms
                    .or(file.memory_sample_ms)
                    .unwrap_or(DEFAULT_MEMORY_SAMPLE_MS),
            )
            .filter(|&ms| ms > 0)
            .map(Duration::from_millis),
            stop_timeout: Duration::from_millis(args.stop_timeout_ms),
            ready_timeout: Duration::from_millis(args.ready_timeout_ms),
        };
        if let Some(policy) = config.policies().into_iter().find(|p| !p.runs_on_a_robot()) {
            return Err(ConfigError::Centralized { policy });
        }
        if config.foxglove.is_some() && config.replay.is_some() {
            return Err(crate::replay::ReplayError::Foxglove.into());
        }
        if config.record_sensors.is_some() && config.replay.is_some() {
            return Err(crate::replay::ReplayError::Both.into());
        }
        if let (Some(path), Some(_)) = (&config.record, &config.replay)
            && episode::recording::is_mcap_path(path)
        {
            let path = path.clone();
            return Err(crate::replay::ReplayError::McapRecord { path }.into());
        }
        Ok(config)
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

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    fn args(line: &[&str]) -> LaunchArgs {
        crate::cli::Cli::parse_from(std::iter::once("launch").chain(line.iter().copied())).launch
    }

    #[test]
    fn no_arguments_is_the_shipped_default() {
        let c = TeamConfig::merge(&args(&[]), LaunchFile::default()).unwrap();
        assert_eq!(c.robots, 20);
        assert_eq!(c.steps, 200);
        assert_eq!(c.policy, PolicyKind::Gnn);
        assert_eq!(c.scenario, "paper");
        assert_eq!(c.weights, None);
        assert_eq!(c.robot_config.communication_range, 10.0);
        assert!(!c.respawn);
        assert!(c.run.starts_with("run-"));
        assert_eq!(c.memory_sample, Some(Duration::from_secs(1)));
    }

    #[test]
    fn memory_sampling_is_set_by_file_or_flag_and_zero_turns_it_off() {
        let file = || LaunchFile::parse("memory_sample_ms = 0\n", "t.toml").unwrap();
        assert_eq!(
            TeamConfig::merge(&args(&[]), file()).unwrap().memory_sample,
            None
        );
        let c = TeamConfig::merge(&args(&["--memory-sample-ms", "200"]), file()).unwrap();
        assert_eq!(c.memory_sample, Some(Duration::from_millis(200)));
    }

    #[test]
    fn flags_override_the_file() {
        let file = LaunchFile::parse(
            "robots = 8\nsteps = 10\npolicy = \"myopic\"\nrespawn = true\nrun = \"f\"\n",
            "t.toml",
        )
        .unwrap();
        let c = TeamConfig::merge(
            &args(&["--robots", "4", "--no-respawn", "--run", "x"]),
            file,
        )
        .unwrap();
        assert_eq!(c.robots, 4);
        assert_eq!(c.steps, 10);
        assert_eq!(c.policy, PolicyKind::Myopic);
        assert!(!c.respawn);
        assert_eq!(c.run, "x");
    }

    #[test]
    fn overrides_apply_per_robot() {
        let file = LaunchFile::parse(
            "robots = 3\npolicy = \"decent\"\n[[robot]]\nid = 2\npolicy = \"random\"\n",
            "t.toml",
        )
        .unwrap();
        let c = TeamConfig::merge(&args(&[]), file).unwrap();
        assert_eq!(c.policy_of(0), PolicyKind::Decent);
        assert_eq!(c.policy_of(2), PolicyKind::Random);
        assert_eq!(c.policies(), [PolicyKind::Decent, PolicyKind::Random]);
    }

    #[test]
    fn override_beyond_a_smaller_flag_team_is_rejected() {
        let file = LaunchFile::parse("[[robot]]\nid = 5\n", "t.toml").unwrap();
        let e = TeamConfig::merge(&args(&["--robots", "4"]), file).unwrap_err();
        assert!(matches!(
            e,
            ConfigError::OverrideOutOfTeam { id: 5, robots: 4 }
        ));
    }

    #[test]
    fn run_names_are_checked() {
        assert!(check_run_name("demo_1-a").is_ok());
        assert!(check_run_name("").is_err());
        assert!(check_run_name("../x").is_err());
        assert!(check_run_name(&"a".repeat(49)).is_err());
        let e = TeamConfig::merge(&args(&["--run", "a b"]), LaunchFile::default()).unwrap_err();
        assert!(e.to_string().starts_with("invalid --run `a b`"), "{e}");
    }

    #[test]
    fn unknown_scenario_is_an_error() {
        let e = TeamConfig::merge(&args(&["--scenario", "nowhere"]), LaunchFile::default())
            .unwrap_err();
        assert!(matches!(e, ConfigError::Scenario(_)));
    }

    #[test]
    fn a_robot_cannot_override_what_the_scenario_sets() {
        let file = LaunchFile::parse(
            "[[robot]]\nid = 1\nargs = [\"--communication-range=30\"]\n",
            "team.toml",
        )
        .unwrap();
        let e = TeamConfig::merge(&args(&[]), file).unwrap_err();
        assert!(matches!(e, ConfigError::ScenarioFlag { id: 1, .. }), "{e}");
    }

    #[test]
    fn a_centralized_policy_is_refused_naming_the_robot_policies() {
        let file = LaunchFile::parse("policy = \"greedy\"\n", "team.toml").unwrap();
        let e = TeamConfig::merge(&args(&[]), file).unwrap_err();
        assert!(e.to_string().contains("decent, myopic, random, gnn"), "{e}");
    }
}
