//! Waiting on a wake-up event, as every process of a run does.
//!
//! A wait is one `ppoll` on the descriptors, then a non-blocking drain of the listener.
//! iceoryx2's own timed wait switches its socket to blocking mode and back and sets a
//! receive timeout on every call: five more system calls per wait, and a robot waits a few
//! times a step. Here the socket stays non-blocking.

use crate::error::os;
use crate::{Ipc, WireError, iceoryx};
use iceoryx2::node::{Node, NodeWaitFailure};
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::prelude::FileDescriptorBased;
use std::os::fd::RawFd;
use std::time::{Duration, Instant};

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

/// The descriptor of `listener` that is readable while a wake-up is pending, to wait on
/// together with another transport's.
pub fn listener_fd(listener: &Listener<Ipc>) -> RawFd {
    // SAFETY: the descriptor stays owned by the listener, which outlives every use.
    unsafe { listener.file_descriptor().native_handle() }
}

/// Blocks until one of `fds` is readable or `deadline` passes (a negative descriptor is
/// ignored); nothing is read. A signal delivered to the process ends the wait early.
pub fn wait_readable<const N: usize>(
    fds: [RawFd; N],
    deadline: Instant,
    what: &str,
) -> Result<(), WireError> {
    let mut fds = fds.map(|fd| libc::pollfd {
        fd,
        events: libc::POLLIN,
        revents: 0,
    });
    let left = deadline.saturating_duration_since(Instant::now());
    let timeout = libc::timespec {
        tv_sec: left.as_secs() as libc::time_t,
        tv_nsec: left.subsec_nanos() as libc::c_long,
    };
    // SAFETY: `fds` and `timeout` are valid for the call.
    let n = unsafe {
        libc::ppoll(
            fds.as_mut_ptr(),
            N as libc::nfds_t,
            &timeout,
            std::ptr::null(),
        )
    };
    if n >= 0 {
        return Ok(());
    }
    match std::io::Error::last_os_error() {
        e if e.kind() == std::io::ErrorKind::Interrupted => Ok(()),
        source => Err(os(what)(source)),
    }
}

/// Consumes the wake-ups pending on `listener`, without blocking.
pub fn clear_wakes(listener: &Listener<Ipc>, what: &str) -> Result<(), WireError> {
    match listener.try_wait(|_| {}) {
        Ok(_) | Err(ListenerWaitError::InterruptSignal) => Ok(()),
        Err(e) => Err(iceoryx(what, e)),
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
    wait_readable([listener_fd(listener)], Instant::now() + timeout, what)?;
    clear_wakes(listener, what)
}
