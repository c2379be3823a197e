//! The whole command line: the launch flags ([`LaunchArgs`]), `launch report`, the zenoh
//! router, and the hidden subcommands the launcher re-executes itself with to become the
//! simulator or one robot. It names every layer's arguments, so it sits above them all.

use crate::inputs::LaunchArgs;
use clap::{Args, Parser};
use std::path::PathBuf;

/// Starts world-sim and N robot processes, supervises them, and reports the run.
///
/// With no arguments it runs the shipped default: 20 robots running the GNN with the
/// shipped weights, 200 steps of the paper's scenario. Flags override the launch file.
#[derive(Debug, Parser)]
#[command(name = "launch", version, args_conflicts_with_subcommands = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub launch: LaunchArgs,
}

/// What the launcher does instead of launching.
#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Draw the latency and coverage figures of launch reports (`launch --report FILE`), as
    /// SVG and PNG: give one report per team size for the latency distribution per N.
    Report(ReportArgs),
    /// Run a zenoh router for a team whose hosts are separate machines (see
    /// docs/deployment.md); prints where it listens and runs until Ctrl-C or SIGTERM.
    Router(crate::router::RouterArgs),
    /// List the processes of a run on a zenoh network (world-sim, robot-<id>, coordinator),
    /// with their wire format: how to check that the machines of a team see each other.
    Members {
        /// The run's name.
        #[arg(long)]
        run: wire::RunName,
        #[command(flatten)]
        zenoh: wire::zenoh::ZenohEndpoints,
    },
    /// Print the robot-node flags of a scenario for a team of N (its ranges, camera and
    /// area), to start robots by hand as docs/deployment.md does.
    RobotFlags {
        /// Scenario preset name or scenario file.
        #[arg(long, default_value = "paper")]
        scenario: String,
        /// Team size (the paper's area grows with it).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
        robots: u32,
    },
    /// Make a team's certificate authority and each machine's certificate, key and zenoh
    /// config, for zenoh over mutual TLS between machines (see docs/deployment.md).
    Certs(crate::certs::CertsArgs),
    #[command(flatten)]
    Hosted(crate::run::hosted::Hosted),
}

/// Arguments of `launch report`.
#[derive(Clone, Debug, Args)]
pub struct ReportArgs {
    /// Launch reports, e.g. one per team size.
    #[arg(long = "in", value_name = "REPORT", required = true, num_args = 1..)]
    pub inputs: Vec<PathBuf>,
    /// Directory for latency.svg, latency.png, coverage.svg and coverage.png (created if
    /// missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}
