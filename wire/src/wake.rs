//! Waiting on a wake-up event, as every process of a run does.

use crate::{Ipc, WireError, iceoryx};
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use std::time::Duration;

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
