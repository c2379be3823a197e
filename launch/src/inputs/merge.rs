//! Flags over the launch file over the defaults: the one place that turns what the user
//! asked into the plan.

use super::flags::LaunchArgs;
use super::hosts::hosts_and_faults;
use super::launch_file::{LaunchFile, RobotOverride};
use crate::plan::sensor_logs::{ReplayError, SensorLogs};
use crate::plan::{
    ClockedSensors, ConfigError, DEFAULT_MAX_RESPAWNS, DEFAULT_MEMORY_SAMPLE_MS, DEFAULT_POLICY,
    DEFAULT_ROBOTS, DEFAULT_SCENARIO, DEFAULT_STEPS, Measure, Replay, RobotSettings, TeamConfig,
    crowded_hop_deadline_us,
};
use robot_node::team_clock::{DEFAULT_SKEW, TeamClock, TeamClockArgs};
use std::collections::BTreeMap;
use std::time::Duration;
use wire::RunName;

/// Flags win over `file`; what neither sets takes the shipped default.
pub fn merge(args: &LaunchArgs, mut file: LaunchFile) -> Result<TeamConfig, ConfigError> {
    let period_ms = args.period_ms.or(file.period_ms);
    let (robots, replay) = team_size(args, &file, period_ms)?;
    let (hosts, faults) = hosts_and_faults(args, &file, robots)?;
    if replay
        .as_ref()
        .is_some_and(|r| matches!(r.sensors, ClockedSensors::Logs(_)))
        && hosts > 1
    {
        return Err(ReplayError::Hosts.into());
    }
    let scenario = args
        .scenario
        .clone()
        .or(file.scenario.take())
        .unwrap_or_else(|| DEFAULT_SCENARIO.to_owned());
    let resolved = world_sim::Scenario::resolve(&scenario)?;
    let memory_ms = args.memory_sample_ms.or(file.memory_sample_ms);
    let measure = args.measure.or(file.measure).unwrap_or_default();
    // Measuring latency, world-sim wakes at most as many robots as this host has cores.
    let latency_gate = (measure == Measure::Latency).then(|| support::cores() as u32);
    let config = TeamConfig {
        robots,
        hosts,
        zenoh_router: None,
        team_key: args.team_key.clone().or(file.team_key.take()),
        faults,
        // A replay lasts as long as its logs.
        steps: match replay.as_ref().map(|r| &r.sensors) {
            Some(ClockedSensors::Logs(logs)) => logs.steps,
            _ => args
                .steps
                .or(file.steps.as_ref().map(|s| *s.get_ref()))
                .unwrap_or(DEFAULT_STEPS),
        },
        policy: args.policy.or(file.policy).unwrap_or(DEFAULT_POLICY),
        weights: args.weights.clone().or(file.weights.take()),
        robot_config: resolved.robot_config(robots as usize),
        safety_rules: args.safety.or(file.safety).unwrap_or(tracking::Rules::ALL),
        safety: resolved.safety,
        scenario_name: resolved.name.clone(),
        scenario,
        run: run_name(args, &mut file)?,
        seed: args.seed.or(file.seed),
        deadline_ms: args.deadline_ms.or(file.deadline_ms),
        period_ms,
        wake_limit: args.wake_limit.or(file.wake_limit).or(latency_gate),
        measure,
        hop_deadline_us: args
            .hop_deadline_us
            .or(file.hop_deadline_us)
            .or_else(|| crowded_hop_deadline_us(robots, support::cores())),
        report: args.report.clone().or(file.report.take()),
        record: args.record.clone().or(file.record.take()),
        record_sensors: args.record_sensors.clone().or(file.record_sensors.take()),
        replay,
        respawn: args.respawn_flag().or(file.respawn).unwrap_or(false),
        max_respawns: args
            .max_respawns
            .or(file.max_respawns)
            .unwrap_or(DEFAULT_MAX_RESPAWNS),
        link_all: args.link_all || file.link_all.unwrap_or(false),
        foxglove: args.foxglove.or(file.foxglove),
        overrides: overrides(std::mem::take(&mut file.robot), robots)?,
        memory_sample: Some(memory_ms.unwrap_or(DEFAULT_MEMORY_SAMPLE_MS))
            .filter(|&ms| ms > 0)
            .map(Duration::from_millis),
        stop_timeout: Duration::from_millis(args.stop_timeout_ms),
        ready_timeout: Duration::from_millis(args.ready_timeout_ms),
    };
    check_combinations(&config)?;
    Ok(config)
}

/// The team size, flags over the file over the default, or the replayed logs'; within
/// what the wire sizes its services for.
fn team_size(
    args: &LaunchArgs,
    file: &LaunchFile,
    period_ms: Option<u64>,
) -> Result<(u32, Option<Replay>), ConfigError> {
    let asked = args
        .robots
        .or(file.robots.as_ref().map(|r| *r.get_ref() as u32));
    let replay = replay(args, file, asked, period_ms)?;
    let robots = match replay.as_ref().map(|r| &r.sensors) {
        Some(ClockedSensors::Logs(logs)) => logs.robots(),
        _ => asked.unwrap_or(DEFAULT_ROBOTS),
    };
    if robots as usize > wire::MAX_ROBOTS {
        return Err(ConfigError::TeamTooLarge {
            robots,
            max: wire::MAX_ROBOTS,
        });
    }
    Ok((robots, replay))
}

/// `--run`, else the file's, else `run-<pid>`: parsed once, here.
fn run_name(args: &LaunchArgs, file: &mut LaunchFile) -> Result<RunName, ConfigError> {
    if let (None, Some(run)) = (&args.run, file.run.take()) {
        return Ok(run);
    }
    let name = args
        .run
        .clone()
        .unwrap_or_else(|| format!("run-{}", std::process::id()));
    RunName::new(&name).map_err(|e| ConfigError::RunName {
        problem: e.to_string(),
        name,
    })
}

/// What the settings cannot be together.
fn check_combinations(config: &TeamConfig) -> Result<(), ConfigError> {
    if let Some(policy) = config.policies().into_iter().find(|p| !p.runs_on_a_robot()) {
        return Err(ConfigError::Centralized { policy });
    }
    if config.foxglove.is_some() && config.replay.is_some() {
        return Err(ReplayError::Foxglove.into());
    }
    if config.record_sensors.is_some() && config.replay.is_some() {
        return Err(ReplayError::Both.into());
    }
    if let (Some(path), Some(_)) = (&config.record, &config.replay)
        && episode::recording::is_mcap_path(path)
    {
        let path = path.clone();
        return Err(ReplayError::McapRecord { path }.into());
    }
    Ok(())
}

/// The launch file's `[[robot]]` overrides, checked against a team of `robots`.
fn overrides(
    file: Vec<RobotOverride>,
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

/// The rmw_zenoh router's endpoint unless told: `rmw_zenohd` on this machine.
pub const DEFAULT_ROS_ROUTER: &str = "tcp/127.0.0.1:7447";

/// The team clock's readings, if the team runs without world-sim: the sensor logs that
/// `--replay-sensors` (or the file) names, or ROS 2 topics (`--ros2`); checked now, before
/// any process starts.
fn replay(
    args: &LaunchArgs,
    file: &LaunchFile,
    robots: Option<u32>,
    period_ms: Option<u64>,
) -> Result<Option<Replay>, ConfigError> {
    let logs = args
        .replay_sensors
        .as_ref()
        .or(file.replay_sensors.as_ref());
    let ros2 = args.ros2 || file.ros2.unwrap_or(false);
    let clock_flags =
        args.clock_start_ms.is_some() || args.clock_skew.is_some() || args.clock_epoch_ms.is_some();
    let ros_settings = args.ros_domain.is_some()
        || args.ros_router.is_some()
        || file.ros_domain.is_some()
        || file.ros_router.is_some();
    if ros_settings && !ros2 {
        return Err(ReplayError::RosWithoutRos2.into());
    }
    let (sensors, period_ms, team) = match (logs, ros2) {
        (Some(_), true) => return Err(ReplayError::LogsAndRos2.into()),
        (None, false) if clock_flags => return Err(ReplayError::ClockWithWorld.into()),

        (None, false) => return Ok(None),
        (Some(dir), false) => {
            if args
                .steps
                .or(file.steps.as_ref().map(|s| *s.get_ref()))
                .is_some()
            {
                return Err(ReplayError::Steps.into());
            }
            let logs = SensorLogs::scan(dir, robots, period_ms)?;
            let (period_ms, team) = (logs.period_ms, logs.robots());
            (ClockedSensors::Logs(logs), period_ms, team)
        }
        (None, true) => {
            let period_ms = period_ms.filter(|&p| p > 0).ok_or(ReplayError::Period)?;
            let router = args
                .ros_router
                .clone()
                .or(file.ros_router.clone())
                .unwrap_or_else(|| DEFAULT_ROS_ROUTER.to_owned());
            let domain = args.ros_domain.or(file.ros_domain).unwrap_or(0);
            let team = robots.unwrap_or(DEFAULT_ROBOTS);
            (ClockedSensors::Ros2 { router, domain }, period_ms, team)
        }
    };
    let start_ms = args.clock_start_ms.unwrap_or(1000 + 100 * u64::from(team));
    let clock = TeamClockArgs {
        epoch_ms: args.clock_epoch_ms,
        skew: args.clock_skew.unwrap_or(DEFAULT_SKEW),
        ..Default::default()
    };
    // Checked now, with a stand-in epoch and the period: a bad skew is bad input.
    TeamClock::new(0, Duration::from_millis(period_ms), clock.skew)?;
    Ok(Some(Replay {
        sensors,
        period_ms,
        clock_start: Duration::from_millis(start_ms),
        clock,
    }))
}

/// Whether a robot argument is one of the flags the scenario sets for every robot: its
/// geometry and ranges, and the safety layer's rules and parameters (one robot without the
/// separation rule breaks the premise every other robot's rule relies on).
fn owned_flag(arg: &str) -> bool {
    let flag = arg.split('=').next().unwrap_or(arg);
    robot_node::cli::RobotConfigArgs::FLAGS.contains(&flag)
        || robot_node::cli::SafetyArgs::FLAGS.contains(&flag)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inputs::flags as args;
    use tracking::PolicyKind;

    #[test]
    fn no_arguments_is_the_shipped_default() {
        let c = merge(&args(&[]), LaunchFile::default()).unwrap();
        assert_eq!(c.robots, 20);
        assert_eq!(c.steps, 200);
        assert_eq!(c.policy, PolicyKind::Gnn);
        assert_eq!(c.scenario, "paper");
        assert_eq!(c.weights, None);
        assert_eq!(c.robot_config.communication_range, 10.0);
        assert!(!c.respawn);
        assert!(c.run.as_str().starts_with("run-"));
        assert_eq!(c.memory_sample, Some(Duration::from_secs(1)));
    }

    #[test]
    fn memory_sampling_is_set_by_file_or_flag_and_zero_turns_it_off() {
        let file = || LaunchFile::parse("memory_sample_ms = 0\n", "t.toml").unwrap();
        assert_eq!(merge(&args(&[]), file()).unwrap().memory_sample, None);
        let c = merge(&args(&["--memory-sample-ms", "200"]), file()).unwrap();
        assert_eq!(c.memory_sample, Some(Duration::from_millis(200)));
    }

    #[test]
    fn flags_override_the_file() {
        let file = LaunchFile::parse(
            "robots = 8\nsteps = 10\npolicy = \"myopic\"\nrespawn = true\nrun = \"f\"\n",
            "t.toml",
        )
        .unwrap();
        let c = merge(
            &args(&["--robots", "4", "--no-respawn", "--run", "x"]),
            file,
        )
        .unwrap();
        assert_eq!(c.robots, 4);
        assert_eq!(c.steps, 10);
        assert_eq!(c.policy, PolicyKind::Myopic);
        assert!(!c.respawn);
        assert_eq!(c.run.as_str(), "x");
    }

    #[test]
    fn overrides_apply_per_robot() {
        let file = LaunchFile::parse(
            "robots = 3\npolicy = \"decent\"\n[[robot]]\nid = 2\npolicy = \"random\"\n",
            "t.toml",
        )
        .unwrap();
        let c = merge(&args(&[]), file).unwrap();
        assert_eq!(c.policy_of(0), PolicyKind::Decent);
        assert_eq!(c.policy_of(2), PolicyKind::Random);
        assert_eq!(c.policies(), [PolicyKind::Decent, PolicyKind::Random]);
    }

    #[test]
    fn override_beyond_a_smaller_flag_team_is_rejected() {
        let file = LaunchFile::parse("[[robot]]\nid = 5\n", "t.toml").unwrap();
        let e = merge(&args(&["--robots", "4"]), file).unwrap_err();
        assert!(matches!(
            e,
            ConfigError::OverrideOutOfTeam { id: 5, robots: 4 }
        ));
    }

    #[test]
    fn a_ros2_team_is_set_by_file_or_flag_and_each_robot_is_told() {
        let file = || {
            let text = "ros2 = true\nros_domain = 3\nperiod_ms = 100\nrobots = 2\n";
            LaunchFile::parse(text, "t.toml").unwrap()
        };
        let c = merge(&args(&["--steps", "40"]), file()).unwrap();
        let replay = c.replay.as_ref().unwrap();
        let router = DEFAULT_ROS_ROUTER.to_owned();
        assert_eq!(replay.sensors, ClockedSensors::Ros2 { router, domain: 3 });
        assert_eq!((c.robots, c.steps, replay.period_ms), (2, 40, 100));
        let flags = [
            "--ros-router",
            "tcp/10.0.0.2:7447",
            "--clock-epoch-ms",
            "1000",
        ];
        let c = merge(&args(&flags), file()).unwrap();
        let robot = c.robot_args(1).unwrap();
        assert!(robot.ros2.ros2 && robot.ros2.ros_domain == 3);
        assert_eq!(robot.ros2.ros_steps, Some(DEFAULT_STEPS));
        assert_eq!(robot.zenoh.connect, ["tcp/10.0.0.2:7447"]);
        assert_eq!(robot.clock.epoch_ms, Some(1000));
        let bad = LaunchFile::parse("ros2 = true\n", "t.toml").unwrap();
        assert!(
            merge(&args(&[]), bad)
                .unwrap_err()
                .to_string()
                .contains("--period-ms")
        );
    }

    #[test]
    fn measuring_latency_gates_the_wakes_at_the_cores_unless_told() {
        let c = merge(&args(&["--measure", "latency"]), LaunchFile::default()).unwrap();
        assert_eq!(c.measure, Measure::Latency);
        assert_eq!(c.wake_limit, Some(support::cores() as u32));
        let told = ["--measure", "latency", "--wake-limit", "5"];
        assert_eq!(
            merge(&args(&told), LaunchFile::default())
                .unwrap()
                .wake_limit,
            Some(5)
        );
        let c = merge(&args(&[]), LaunchFile::default()).unwrap();
        assert_eq!((c.measure, c.wake_limit), (Measure::Team, None));
        let file = LaunchFile::parse("measure = \"latency\"\n", "t.toml").unwrap();
        assert_eq!(merge(&args(&[]), file).unwrap().measure, Measure::Latency);
    }

    #[test]
    fn run_names_are_checked() {
        let file = LaunchFile::parse("run = \"f\"\n", "t.toml").unwrap();
        assert_eq!(merge(&args(&[]), file).unwrap().run.as_str(), "f");
        let e = merge(&args(&["--run", "a b"]), LaunchFile::default()).unwrap_err();
        assert!(e.to_string().starts_with("invalid --run `a b`"), "{e}");
    }

    #[test]
    fn unknown_scenario_is_an_error() {
        let e = merge(&args(&["--scenario", "nowhere"]), LaunchFile::default()).unwrap_err();
        assert!(matches!(e, ConfigError::Scenario(_)));
    }

    #[test]
    fn a_robot_cannot_override_what_the_scenario_sets() {
        for flag in ["--communication-range=30", "--safety", "--min-separation=0"] {
            let text = format!("[[robot]]\nid = 1\nargs = [\"{flag}\", \"off\"]\n");
            let file = LaunchFile::parse(&text, "team.toml").unwrap();
            let e = merge(&args(&[]), file).unwrap_err();
            assert!(
                matches!(e, ConfigError::ScenarioFlag { id: 1, .. }),
                "{flag}: {e}"
            );
        }
    }

    #[test]
    fn a_centralized_policy_is_refused_naming_the_robot_policies() {
        let file = LaunchFile::parse("policy = \"greedy\"\n", "team.toml").unwrap();
        let e = merge(&args(&[]), file).unwrap_err();
        assert!(e.to_string().contains("decent, myopic, random, gnn"), "{e}");
    }
}
