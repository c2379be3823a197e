//! `launch router`: a zenoh router for a team whose hosts are separate machines, so that no
//! `zenohd` has to be installed. Robots, world-sim and coordinators connect to it
//! (`--zenoh-connect tcp/THIS_MACHINE:PORT`); it introduces them to each other and routes
//! what cannot go directly. It runs until SIGINT or SIGTERM.

use crate::run::interrupted_code;
use nix::sys::signal::Signal;
use std::io::Write;
use std::process::ExitCode;
use tokio::signal::unix::{SignalKind, signal};
use wire::zenoh::{ZenohEndpoints, listening_on, open_router};

/// Where the router listens when no `--zenoh-listen` is given: zenoh's usual port, on every
/// interface.
pub const DEFAULT_LISTEN: &str = "tcp/0.0.0.0:7447";

/// `launch members`: prints each process of `run` on the network the endpoints reach, one
/// `<node> v<format>` per line; exit code 1 if there is none.
pub fn print_members(run: &wire::RunName, endpoints: &ZenohEndpoints) -> ExitCode {
    let members = wire::zenoh::open_session(endpoints)
        .and_then(|session| wire::zenoh::members(&session, run));
    match members {
        Ok(members) if members.is_empty() => {
            eprintln!("launch members: no process of run `{run}` on this network");
            ExitCode::FAILURE
        }
        Ok(members) => {
            for (node, version) in members {
                println!("{node} v{version}");
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("launch members: {e}");
            ExitCode::from(if e.is_bad_input() { 2 } else { 1 })
        }
    }
}

/// Arguments of `launch router`.
#[derive(Clone, Debug, clap::Args)]
pub struct RouterArgs {
    #[command(flatten)]
    pub zenoh: ZenohEndpoints,
}

/// Runs the router until a termination signal; prints each endpoint it listens on, one per
/// line, on stdout.
pub fn run(args: &RouterArgs) -> ExitCode {
    let mut endpoints = args.zenoh.clone();
    if endpoints.listen.is_empty() && endpoints.config.is_none() {
        endpoints.listen.push(DEFAULT_LISTEN.to_owned());
    }
    let router = match open_router(&endpoints) {
        Ok(router) => router,
        Err(e) => {
            eprintln!("launch router: {e}");
            return ExitCode::from(2);
        }
    };
    let mut out = std::io::stdout().lock();
    for endpoint in listening_on(&router) {
        let _ = writeln!(out, "zenoh router listening on {endpoint}");
    }
    let _ = out.flush();
    let runtime = match tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
    {
        Ok(runtime) => runtime,
        Err(e) => {
            eprintln!("launch router: cannot start the async runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    let stopped_by = runtime.block_on(async {
        let (Ok(mut interrupt), Ok(mut terminate)) = (
            signal(SignalKind::interrupt()),
            signal(SignalKind::terminate()),
        ) else {
            return None;
        };
        tokio::select! {
            _ = interrupt.recv() => Some(Signal::SIGINT),
            _ = terminate.recv() => Some(Signal::SIGTERM),
        }
    });
    drop(router);
    match stopped_by {
        Some(signal) => ExitCode::from(interrupted_code(signal)),
        None => {
            eprintln!("launch router: cannot listen for termination signals");
            ExitCode::FAILURE
        }
    }
}
