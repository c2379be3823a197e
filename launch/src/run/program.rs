//! How the simulator and a robot are started: their arguments, built by the plan in the
//! children's own types (`crate::plan::children`), run either by re-executing this binary
//! with a hidden subcommand, or as separate binaries from a folder.
//!
//! Re-execution is the default because `cargo run -p launch` builds only this package's
//! binary; every robot is still its own OS process.

use crate::plan::TeamConfig;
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
        command.args(config.simulator_args(record).to_args());
        command
    }

    /// Robot `id`'s command.
    pub fn robot(&self, config: &TeamConfig, id: u32) -> Result<Command, String> {
        let args = config.robot_args(id).map_err(|e| e.to_string())?;
        let mut command = match self {
            Program::Hosted { exe } => with_arg(exe, ROBOT_SUBCOMMAND),
            Program::Binaries { dir } => Command::new(dir.join("robot-node")),
        };
        command.args(args.to_args());
        Ok(command)
    }
}

fn with_arg(program: &Path, arg: &str) -> Command {
    let mut command = Command::new(program);
    command.arg(arg);
    command
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inputs::team;

    #[test]
    fn binaries_are_found_in_the_folder() {
        let c = team(&["--run", "r"]);
        let program = Program::Binaries {
            dir: "/opt/bin".into(),
        };
        let sim = program.simulator(&c, Path::new("rec"));
        assert_eq!(sim.as_std().get_program(), "/opt/bin/world-sim");
        assert_eq!(sim.as_std().get_args().next().unwrap(), "serve");
        let robot = program.robot(&c, 0).unwrap();
        assert_eq!(robot.as_std().get_program(), "/opt/bin/robot-node");
        assert_eq!(robot.as_std().get_args().next().unwrap(), "--run");
    }

    #[test]
    fn hosted_uses_hidden_subcommands() {
        let c = team(&["--run", "r"]);
        let program = Program::Hosted {
            exe: "/x/launch".into(),
        };
        let robot = program.robot(&c, 0).unwrap();
        assert_eq!(robot.as_std().get_program(), "/x/launch");
        assert_eq!(robot.as_std().get_args().next().unwrap(), ROBOT_SUBCOMMAND);
    }
}
