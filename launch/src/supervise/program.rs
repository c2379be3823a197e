//! How the simulator and a robot are started: the command lines of the contract
//! (`world-sim serve ...`, `robot-node ...`), run either by re-executing this binary with a
//! hidden subcommand, or as separate binaries from a folder.
//!
//! Re-execution is the default because `cargo run -p launch` builds only this package's
//! binary; every robot is still its own OS process.

use crate::config::TeamConfig;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use tokio::process::Command;

/// The hidden subcommand that runs the simulator inside this binary.
pub const SIMULATOR_SUBCOMMAND: &str = "__world-sim";
/// The hidden subcommand that runs one robot inside this binary.
pub const ROBOT_SUBCOMMAND: &str = "__robot";

/// Where the simulator and robot programs come from.
#[derive(Clone, Debug, PartialEq)]
pub enum Program {
    /// This executable, with a hidden subcommand.
    Hosted { exe: PathBuf },
    /// `world-sim` and `robot-node` binaries in a folder.
    Binaries { dir: PathBuf },
}

impl Program {
    /// `--bin-dir` if given, else this executable.
    pub fn new(bin_dir: Option<PathBuf>) -> std::io::Result<Program> {
        Ok(match bin_dir {
            Some(dir) => Program::Binaries { dir },
            None => Program::Hosted {
                exe: std::env::current_exe()?,
            },
        })
    }

    /// `Err(message)` when a program this launch needs does not exist.
    pub fn check(&self) -> Result<(), String> {
        let Program::Binaries { dir } = self else {
            return Ok(());
        };
        for name in ["world-sim", "robot-node"] {
            let path = dir.join(name);
            if !path.is_file() {
                return Err(format!(
                    "{} not found; build it (`cargo build --release -p world-sim -p robot-node`) or drop --bin-dir",
                    path.display()
                ));
            }
        }
        Ok(())
    }

    /// The simulator's command, writing its record to `record`.
    pub fn simulator(&self, config: &TeamConfig, record: &Path) -> Command {
        let mut command = match self {
            Program::Hosted { exe } => with_arg(exe, SIMULATOR_SUBCOMMAND),
            Program::Binaries { dir } => with_arg(&dir.join("world-sim"), "serve"),
        };
        command.args(simulator_args(config, record));
        command
    }

    /// Robot `id`'s command.
    pub fn robot(&self, config: &TeamConfig, id: u32) -> Command {
        let mut command = match self {
            Program::Hosted { exe } => with_arg(exe, ROBOT_SUBCOMMAND),
            Program::Binaries { dir } => Command::new(dir.join("robot-node")),
        };
        command.args(robot_args(config, id));
        command
    }
}

fn with_arg(program: &Path, arg: &str) -> Command {
    let mut command = Command::new(program);
    command.arg(arg);
    command
}

/// `world-sim serve` arguments for this team.
pub fn simulator_args(config: &TeamConfig, record: &Path) -> Vec<OsString> {
    let mut args: Vec<OsString> = vec![
        "--run".into(),
        config.run.clone().into(),
        "--robots".into(),
        config.robots.to_string().into(),
        "--steps".into(),
        config.steps.to_string().into(),
        "--scenario".into(),
        config.scenario.clone().into(),
    ];
    if let Some(seed) = config.seed {
        args.extend(["--seed".into(), seed.to_string().into()]);
    }
    if let Some(deadline) = config.deadline_ms {
        args.extend(["--deadline-ms".into(), deadline.to_string().into()]);
    }
    if let Some(period) = config.period_ms {
        args.extend(["--period-ms".into(), period.to_string().into()]);
    }
    if let Some(limit) = config.wake_limit {
        args.extend(["--wake-limit".into(), limit.to_string().into()]);
    }
    args.extend(["--record".into(), record.as_os_str().to_owned()]);
    if let Some(address) = config.foxglove {
        args.extend(["--foxglove".into(), address.to_string().into()]);
    }
    args.extend(network_args(config));
    args
}

/// The hosts and the zenoh network of a team spread over simulated hosts: every process
/// joins the launcher's router, and listens on a loopback port of its own so that the
/// processes of different hosts link directly once the router has introduced them.
fn network_args(config: &TeamConfig) -> Vec<OsString> {
    let Some(router) = config.zenoh_router.as_ref().filter(|_| config.hosts > 1) else {
        return Vec::new();
    };
    vec![
        "--hosts".into(),
        config.hosts.to_string().into(),
        "--zenoh-connect".into(),
        router.into(),
        "--zenoh-listen".into(),
        LOOPBACK_ANY_PORT.into(),
    ]
}

/// The link faults every robot injects, and the seed they are drawn from.
fn fault_args(config: &TeamConfig) -> Vec<OsString> {
    let f = &config.faults;
    let mut args: Vec<OsString> = Vec::new();
    if let Some(p) = f.link_loss {
        args.extend(["--link-loss".into(), p.to_string().into()]);
    }
    if let Some(d) = f.link_delay_ms {
        args.extend(["--link-delay-ms".into(), d.to_string().into()]);
    }
    for p in &f.partition {
        let spec = format!("{}:{}..{}", p.host, p.steps.start, p.steps.end);
        args.extend(["--partition".into(), spec.into()]);
    }
    if let (false, Some(seed)) = (args.is_empty(), config.seed) {
        args.extend(["--seed".into(), seed.to_string().into()]);
    }
    args
}

/// Robot `id`'s sensor log: the one it writes, or the one it replays on the team clock.
fn sensor_log_args(config: &TeamConfig, id: u32) -> Vec<OsString> {
    let mut args: Vec<OsString> = Vec::new();
    if let Some(dir) = &config.record_sensors {
        let log = crate::replay::log_path(dir, id);
        args.extend(["--record-sensors".into(), log.into_os_string()]);
    }
    if let Some(replay) = &config.replay {
        let log = crate::replay::log_path(&replay.logs.dir, id);
        args.extend(["--replay".into(), log.into_os_string()]);
        args.extend(replay.clock.args().into_iter().map(OsString::from));
    }
    args
}

/// A zenoh endpoint on loopback whose port the OS picks.
pub const LOOPBACK_ANY_PORT: &str = "tcp/127.0.0.1:0";

/// `robot-node` arguments for robot `id`, with its overrides applied.
pub fn robot_args(config: &TeamConfig, id: u32) -> Vec<OsString> {
    let own = config.overrides.get(&id);
    let mut args: Vec<OsString> = vec![
        "--run".into(),
        config.run.clone().into(),
        "--id".into(),
        id.to_string().into(),
        "--policy".into(),
        config.policy_of(id).name().into(),
    ];
    // A team without world-sim has no start-up barrier: its robots link to the whole team
    // before the first slot, as do served robots with `--link-all`. Otherwise a served
    // robot links to the robots it senses, as it senses them: start-up stays linear in N.
    if config.replay.is_some() || config.link_all {
        args.extend(["--team".into(), config.robots.to_string().into()]);
    }
    args.extend(
        robot_node::cli::RobotConfigArgs::args_of(&config.robot_config)
            .into_iter()
            .map(OsString::from),
    );
    if let Some(weights) = config.weights_of(id) {
        args.extend(["--weights".into(), weights.as_os_str().to_owned()]);
    }
    if let Some(key) = &config.team_key {
        args.extend(["--team-key".into(), key.as_os_str().to_owned()]);
    }
    if let Some(hop) = own
        .and_then(|o| o.hop_deadline_us)
        .or(config.hop_deadline_us)
    {
        args.extend(["--hop-deadline-us".into(), hop.to_string().into()]);
    }
    args.extend(network_args(config));
    args.extend(fault_args(config));
    args.extend(sensor_log_args(config, id));
    if let Some(own) = own {
        args.extend(own.args.iter().map(OsString::from));
    }
    args
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RobotSettings;
    use crate::launch_file::LaunchFile;
    use clap::Parser;
    use tracking::PolicyKind;

    fn config(line: &[&str]) -> TeamConfig {
        let args =
            crate::cli::Cli::parse_from(std::iter::once("launch").chain(line.iter().copied()))
                .launch;
        TeamConfig::merge(&args, LaunchFile::default()).unwrap()
    }

    fn strings(args: Vec<OsString>) -> Vec<String> {
        args.into_iter().map(|a| a.into_string().unwrap()).collect()
    }

    #[test]
    fn simulator_gets_the_team() {
        let c = config(&["--run", "r", "--robots", "4", "--steps", "9", "--seed", "3"]);
        assert_eq!(
            strings(simulator_args(&c, Path::new("/tmp/rec.jsonl"))),
            [
                "--run",
                "r",
                "--robots",
                "4",
                "--steps",
                "9",
                "--scenario",
                "paper",
                "--seed",
                "3",
                "--record",
                "/tmp/rec.jsonl"
            ]
        );
    }

    #[test]
    fn link_all_links_every_teammate_before_step_0() {
        let team = |args: Vec<OsString>| {
            let args = strings(args);
            let at = args.iter().position(|a| a == "--team")?;
            args.get(at + 1).cloned()
        };
        assert_eq!(team(robot_args(&config(&["--run", "r"]), 2)), None);
        let all = config(&["--run", "r", "--robots", "6", "--link-all"]);
        assert_eq!(team(robot_args(&all, 2)).as_deref(), Some("6"));
    }

    #[test]
    fn robot_gets_its_policy_and_range() {
        let c = config(&["--run", "r", "--policy", "decent", "--deadline-ms", "5"]);
        assert_eq!(
            strings(robot_args(&c, 2)),
            [
                "--run",
                "r",
                "--id",
                "2",
                "--policy",
                "decent",
                "--communication-range",
                "10",
                "--sensing-range",
                "20",
                "--move-length",
                "20",
                "--half-width",
                "6",
                "--area-width",
                "100",
                "--area-height",
                "100"
            ]
        );
    }

    #[test]
    fn robot_overrides_apply() {
        let mut c = config(&[
            "--run",
            "r",
            "--weights",
            "team.bin",
            "--hop-deadline-us",
            "80",
        ]);
        c.overrides.insert(
            1,
            RobotSettings {
                policy: Some(PolicyKind::Random),
                weights: Some("own.bin".into()),
                hop_deadline_us: None,
                args: vec!["--delay-us".into(), "500".into()],
            },
        );
        let own = strings(robot_args(&c, 1));
        assert_eq!(own[5], "random");
        assert_eq!(
            own[18..],
            [
                "--weights",
                "own.bin",
                "--hop-deadline-us",
                "80",
                "--delay-us",
                "500"
            ]
        );
        let other = strings(robot_args(&c, 0));
        assert_eq!(other[5], "gnn");
        assert_eq!(
            other[18..],
            ["--weights", "team.bin", "--hop-deadline-us", "80"]
        );
    }

    #[test]
    fn binaries_are_found_in_the_folder() {
        let c = config(&["--run", "r"]);
        let program = Program::Binaries {
            dir: "/opt/bin".into(),
        };
        let sim = program.simulator(&c, Path::new("rec"));
        assert_eq!(sim.as_std().get_program(), "/opt/bin/world-sim");
        assert_eq!(sim.as_std().get_args().next().unwrap(), "serve");
        let robot = program.robot(&c, 0);
        assert_eq!(robot.as_std().get_program(), "/opt/bin/robot-node");
        assert_eq!(robot.as_std().get_args().next().unwrap(), "--run");
    }

    #[test]
    fn hosted_uses_hidden_subcommands() {
        let c = config(&["--run", "r"]);
        let program = Program::Hosted {
            exe: "/x/launch".into(),
        };
        let robot = program.robot(&c, 0);
        assert_eq!(robot.as_std().get_program(), "/x/launch");
        assert_eq!(robot.as_std().get_args().next().unwrap(), ROBOT_SUBCOMMAND);
    }
}
