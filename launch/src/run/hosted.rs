//! The simulator and a robot, hosted in the launcher's own binary: `launch __world-sim ...`
//! and `launch __robot ...` take exactly the arguments of `world-sim serve` and `robot-node`,
//! and end with the same exit codes (0 done, 2 bad input, 1 other failure).

use super::program::{ROBOT_SUBCOMMAND, SIMULATOR_SUBCOMMAND};
use std::process::ExitCode;

/// A program the launcher re-executes itself as.
#[derive(Debug, clap::Subcommand)]
pub enum Hosted {
    /// world-sim serve (internal: started by the launcher).
    #[command(name = SIMULATOR_SUBCOMMAND, hide = true)]
    WorldSim(Box<world_sim::serve::ServeArgs>),
    /// robot-node (internal: started by the launcher).
    #[command(name = ROBOT_SUBCOMMAND, hide = true)]
    Robot(Box<robot_node::cli::RobotArgs>),
}

impl Hosted {
    /// Runs the hosted program to its end.
    pub fn run(self) -> ExitCode {
        match self {
            Hosted::WorldSim(args) => match world_sim::serve::run_serve(&args) {
                Ok(summary) => {
                    tracing::info!(steps = summary.steps, "episode served");
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("world-sim: {e}");
                    ExitCode::from(e.exit_code())
                }
            },
            Hosted::Robot(args) => match robot_node::cli::run_robot(&args) {
                Ok(_) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("robot-node: {e}");
                    ExitCode::from(e.exit_code())
                }
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::command::{Cli, Command};
    use crate::plan::{RobotSettings, TeamConfig};
    use clap::Parser;
    use std::ffi::OsString;
    use std::path::Path;

    fn config() -> TeamConfig {
        let mut config = crate::inputs::team(&[
            "--run",
            "r",
            "--robots",
            "3",
            "--seed",
            "4",
            "--deadline-ms",
            "7",
            "--hop-deadline-us",
            "900",
            "--weights",
            "w.bin",
        ]);
        config.overrides.insert(
            1,
            RobotSettings {
                args: vec!["--slow-us".into(), "5".into()],
                ..RobotSettings::default()
            },
        );
        config
    }

    fn parse(sub: &str, args: Vec<OsString>) -> Hosted {
        let line = [OsString::from("launch"), OsString::from(sub)]
            .into_iter()
            .chain(args);
        match Cli::try_parse_from(line)
            .unwrap_or_else(|e| panic!("{e}"))
            .command
        {
            Some(Command::Hosted(hosted)) => hosted,
            other => panic!("not a hosted program: {other:?}"),
        }
    }

    #[test]
    fn the_simulator_command_line_is_world_sims() {
        let planned = config().simulator_args(Path::new("/tmp/r.jsonl"));
        let Hosted::WorldSim(args) = parse(SIMULATOR_SUBCOMMAND, planned.to_args()) else {
            panic!("not the simulator");
        };
        assert_eq!(format!("{args:?}"), format!("{planned:?}"));
        assert_eq!(args.run.as_str(), "r");
        assert_eq!((args.robots, args.steps, args.seed), (3, 200, 4));
        assert_eq!(args.deadline_ms, 7);
        assert_eq!(args.scenario, "paper");
        assert_eq!(args.record.as_deref(), Some(Path::new("/tmp/r.jsonl")));
    }

    #[test]
    fn the_robot_command_line_is_robot_nodes() {
        let planned = config().robot_args(1).unwrap();
        let Hosted::Robot(args) = parse(ROBOT_SUBCOMMAND, planned.to_args()) else {
            panic!("not a robot");
        };
        assert_eq!(*args, planned);
        assert_eq!(args.run.as_str(), "r");
        assert_eq!(args.id, 1);
        assert_eq!(args.robot.communication_range, 10.0);
        assert_eq!(args.hop_deadline_us, 900);
        assert_eq!(args.weights.as_deref(), Some(Path::new("w.bin")));
        assert_eq!(args.slow_us, Some(5));
    }

    #[test]
    fn hosted_subcommands_are_hidden() {
        let help = <Cli as clap::CommandFactory>::command()
            .render_help()
            .to_string();
        assert!(!help.contains(ROBOT_SUBCOMMAND), "{help}");
        assert!(help.contains("--robots"), "{help}");
    }
}
