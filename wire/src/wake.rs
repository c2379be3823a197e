//! Waiting on a wake-up event, as every process of a run does.

use crate::{Ipc, WireError, iceoryx};
use iceoryx2::node::{Node, NodeWaitFailure};
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use std::time::Duration;

/// The signal (SIGINT or SIGTERM) that asked this process to stop since the last look, if
/// any. Once a process has used iceoryx2's waits, iceoryx2 catches both signals and holds
/// them for the process to act on; this takes the one held.
pub fn termination_signal(node: &Node<Ipc>) -> Option<i32> {
    match node.wait(Duration::ZERO) {
        Ok(()) => None,
        Err(NodeWaitFailure::Interrupt) => Some(libc::SIGINT),
        Err(NodeWaitFailure::TerminationRequest) => Some(libc::SIGTERM),
    }
}

/// Blocks on `listener` for at most `timeout`, consuming the wake-ups it finds; `what` names
/// the wait in an error.
///
/// A signal delivered to the process interrupts the wait: a SIGCONT after the process was
/// stopped, a SIGCHLD. That is an early return, not a failure, and the caller looks again as
/// after any wake-up (a termination request is the caller's to check).
pub fn wait_for_wake(
    listener: &Listener<Ipc>,
    timeout: Duration,
    what: &str,
) -> Result<(), WireError> {
    match listener.timed_wait(|_| {}, timeout) {
        Ok(_) | Err(ListenerWaitError::InterruptSignal) => Ok(()),
        Err(e) => Err(iceoryx(what, e)),
    }
}
