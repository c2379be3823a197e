//! `robot-node`: one robot of a run, as its own process.
//!
//! Exit codes: 0 when the episode ended (world-sim said stop, disappeared, or the replay
//! ended), 2 for bad arguments or files (a replay with no valid observation of the robot
//! included), 128 + n when signal n (SIGINT, SIGTERM) stopped it, 1 for any other failure.

use clap::Parser;
use robot_node::cli::{RobotArgs, run_robot};
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(version, about = "One robot of a multi-robot target tracking team")]
struct Cli {
    #[command(flatten)]
    args: RobotArgs,
}

fn main() -> ExitCode {
    wire::quiet_iceoryx_log();
    support::logging::init("warn");
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    match run_robot(&cli.args) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("robot-node: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
