//! The signals that stop a launch: Ctrl-C (SIGINT) and SIGTERM.

use nix::sys::signal::Signal;
use tokio::signal::unix::{SignalKind, signal};

/// Signals the launcher reacts to.
pub(super) struct Signals {
    interrupt: tokio::signal::unix::Signal,
    terminate: tokio::signal::unix::Signal,
}

impl Signals {
    pub(super) fn install() -> std::io::Result<Signals> {
        Ok(Signals {
            interrupt: signal(SignalKind::interrupt())?,
            terminate: signal(SignalKind::terminate())?,
        })
    }

    pub(super) async fn next(&mut self) -> Signal {
        tokio::select! {
            _ = self.interrupt.recv() => Signal::SIGINT,
            _ = self.terminate.recv() => Signal::SIGTERM,
        }
    }
}

/// The exit code of a process interrupted by `signal`, as a shell reports it.
pub fn interrupted_code(signal: Signal) -> u8 {
    128 + signal as u8
}
