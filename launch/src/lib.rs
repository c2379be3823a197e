//! The launcher: starts world-sim and N robot-node processes from a launch file or flags,
//! supervises them, removes the run's shared memory, and reports the run.
//!
//! Its layers, each importing only those below it: [`inputs`] (what the user asked: flags
//! and the launch file) makes the [`plan`] (the team as it will run, checked before any
//! process starts); [`run`] starts, supervises and stops the processes of a plan; [`report`]
//! says what the run did, from the record the simulator wrote and what supervision saw.
//! [`launch()`] goes through them in order; [`command`] is the whole command line;
//! [`router`] is the zenoh router of a team spread over machines, [`certs`] the certificates
//! of a team whose machines talk over mutual TLS.
//!
//! The library holds every piece so that tests and other binaries can drive a launch; the
//! `launch` binary is [`main`].

pub mod certs;
pub mod command;
pub mod inputs;
mod launch;
pub mod plan;
pub mod report;
pub mod router;
pub mod run;

pub use launch::{LaunchError, launch};
pub use run::interrupted_code;

use clap::Parser;
use std::process::ExitCode;

/// The `launch` command: parse, launch, report; errors end as one line on stderr.
pub fn main() -> ExitCode {
    let cli = command::Cli::parse();
    match cli.command {
        Some(command::Command::Hosted(hosted)) => {
            init_tracing("warn");
            return hosted.run();
        }
        Some(command::Command::Router(args)) => {
            init_tracing("info");
            return router::run(&args);
        }
        Some(command::Command::Members { run, zenoh }) => {
            init_tracing("warn");
            return router::print_members(&run, &zenoh);
        }
        Some(command::Command::RobotFlags { scenario, robots }) => {
            return robot_flags(&scenario, robots);
        }
        Some(command::Command::Report(args)) => {
            init_tracing("info");
            return report_figures(&args);
        }
        Some(command::Command::Certs(args)) => return make_certs(&args),
        None => {}
    }
    init_tracing("info");
    match launch(&cli.launch) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("launch: {}", support::error_line(&e));
            ExitCode::from(if e.is_bad_input() { 2 } else { 1 })
        }
    }
}

/// `launch certs`: the team's CA and each machine's certificate, key and zenoh config.
fn make_certs(args: &certs::CertsArgs) -> ExitCode {
    match certs::make_certs(args) {
        Ok(()) => {
            println!(
                "wrote the team's CA and the certificates of {} machines to {}",
                args.machines.len(),
                args.out.display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("launch certs: {}", support::error_line(&e));
            ExitCode::from(e.exit_code())
        }
    }
}

/// `launch robot-flags`: a scenario's robot-node flags for a team of `robots`.
fn robot_flags(scenario: &str, robots: u32) -> ExitCode {
    match world_sim::Scenario::resolve(scenario) {
        Ok(s) => {
            let config = s.robot_config(robots as usize);
            let mut flags = robot_node::cli::RobotConfigArgs::args_of(&config);
            let safety = robot_node::cli::SafetyArgs::of(tracking::Rules::ALL, &s.safety);
            flags.extend(
                safety
                    .to_args()
                    .iter()
                    .map(|f| f.to_string_lossy().into_owned()),
            );
            println!("{}", flags.join(" "));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("launch robot-flags: {e}");
            ExitCode::from(2)
        }
    }
}

/// `launch report`: the figures of the reports; exit code 2 for a report at fault.
fn report_figures(args: &command::ReportArgs) -> ExitCode {
    let drawn = args
        .inputs
        .iter()
        .map(|path| report::figures::ReportFigures::load(path))
        .collect::<Result<Vec<_>, _>>()
        .and_then(|reports| report::figures::draw_figures(&reports, &args.out));
    match drawn {
        Ok(paths) => {
            for path in paths {
                println!("{}", path.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("launch report: {e}");
            ExitCode::from(if e.is_bad_input() { 2 } else { 1 })
        }
    }
}

/// Logs to stderr, filtered by `RUST_LOG` (else `default`: a hosted robot of a team of 100
/// should not chat at info).
fn init_tracing(default: &str) {
    wire::quiet_iceoryx_log();
    support::logging::init(default);
}
