//! `world-sim`: draw instances, solve them, compare the classical planners, serve and play
//! episodes, and render their records.
//!
//! Bad input (unknown scenario or planner, an empty team, a malformed or inconsistent
//! instance file) ends with one line on stderr and exit code 2; other failures (a file that
//! cannot be written) with exit code 1. The commands are [`world_sim::cli`].

use clap::Parser;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    version,
    about = "World simulator and classical planners for multi-robot target tracking"
)]
struct Cli {
    #[command(subcommand)]
    command: world_sim::cli::Command,
}

fn main() -> ExitCode {
    wire::quiet_iceoryx_log();
    support::logging::init("warn");
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("{}", one_line(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    match world_sim::cli::run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&support::error_line(&e)));
            ExitCode::from(e.exit_code())
        }
    }
}

/// Clap's message without its usage block, on one line.
fn one_line(message: &str) -> String {
    message
        .lines()
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}
