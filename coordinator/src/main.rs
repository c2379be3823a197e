//! `coordinator`: expert data, training, evaluation, the paper's figures, weights pushes.
//!
//! The commands are [`coordinator::cli`]; a failure ends as `error: ` and its causes on one
//! line, with exit code 2 when the arguments or their files are at fault and 1 when
//! something failed while running (a team that rejected a push, a file that could not be
//! written).

use clap::Parser;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    version,
    about = "Expert data, training, evaluation and the paper's figures"
)]
struct Cli {
    #[command(subcommand)]
    command: coordinator::cli::Command,
}

fn main() -> ExitCode {
    wire::quiet_iceoryx_log();
    support::logging::init("info");
    let cli = Cli::parse();
    match coordinator::cli::run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", support::error_line(&e));
            ExitCode::from(if e.is_bad_input() { 2 } else { 1 })
        }
    }
}
