//! A zenoh subscription that one thread can wait on together with iceoryx2.
//!
//! zenoh delivers samples on its own threads; a robot or world-sim waits on one thread, often
//! on its own host's wake-ups too (an iceoryx2 listener for world-sim, the radio wake-ups of
//! [`crate::RadioWakes`] for a robot). A [`Mailbox`] queues the samples and signals an
//! eventfd, so a wait is one `ppoll` over the eventfd and, when given, that other
//! descriptor: no spinning, no extra thread, nanosecond deadlines.

use crate::WireError;
use std::collections::VecDeque;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd, RawFd};
use std::sync::{Arc, Mutex};
use std::time::Instant;
use zenoh::Wait;
use zenoh::bytes::ZBytes;
use zenoh::pubsub::Subscriber;

struct Shared {
    queue: Mutex<VecDeque<ZBytes>>,
    capacity: usize,
    ready: OwnedFd,
}

impl Shared {
    fn push(&self, payload: ZBytes) {
        if let Ok(mut queue) = self.queue.lock() {
            if queue.len() == self.capacity {
                queue.pop_front();
            }
            queue.push_back(payload);
        }
        let one: u64 = 1;
        // SAFETY: writes 8 bytes from a valid u64 to an eventfd this struct owns. A full
        // counter (never, at 2^64 - 2) would only fail the write: the fd stays readable.
        unsafe { libc::write(self.ready.as_raw_fd(), (&raw const one).cast(), 8) };
    }
}

/// Samples of one key expression, queued until taken.
pub struct Mailbox {
    _subscriber: Subscriber<()>,
    shared: Arc<Shared>,
}

impl Mailbox {
    /// Subscribes to `key` on `session`, keeping at most `capacity` samples (the oldest are
    /// dropped first).
    pub fn new(session: &zenoh::Session, key: &str, capacity: usize) -> Result<Mailbox, WireError> {
        // SAFETY: eventfd returns a new descriptor or -1; a valid one is owned here alone.
        let fd = unsafe { libc::eventfd(0, libc::EFD_NONBLOCK | libc::EFD_CLOEXEC) };
        if fd < 0 {
            return Err(WireError::Zenoh {
                what: "create an eventfd".to_owned(),
                detail: std::io::Error::last_os_error().to_string(),
            });
        }
        let shared = Arc::new(Shared {
            queue: Mutex::new(VecDeque::new()),
            capacity: capacity.max(1),
            // SAFETY: `fd` is a fresh, valid descriptor nobody else owns.
            ready: unsafe { OwnedFd::from_raw_fd(fd) },
        });
        let sink = Arc::clone(&shared);
        let subscriber = session
            .declare_subscriber(key.to_owned())
            .callback(move |sample| sink.push(sample.payload().clone()))
            .wait()
            .map_err(|e| WireError::Zenoh {
                what: format!("subscribe to `{key}`"),
                detail: e.to_string(),
            })?;
        Ok(Mailbox {
            _subscriber: subscriber,
            shared,
        })
    }

    /// The descriptor that is readable while a sample is queued, to wait on with another
    /// mailbox ([`Mailbox::wait`]'s `also`).
    pub fn fd(&self) -> RawFd {
        self.shared.ready.as_raw_fd()
    }

    /// Moves every queued sample to `into`.
    pub fn take(&self, into: &mut Vec<ZBytes>) {
        let mut count = 0u64;
        // SAFETY: reads 8 bytes into a valid u64 from the eventfd this mailbox owns; it is
        // non-blocking, so an empty counter returns -1 (EAGAIN), which is fine.
        unsafe { libc::read(self.shared.ready.as_raw_fd(), (&raw mut count).cast(), 8) };
        if let Ok(mut queue) = self.shared.queue.lock() {
            into.extend(queue.drain(..));
        }
    }

    /// Blocks until a sample is queued, `also` (another descriptor, an iceoryx2 listener's)
    /// is readable, or `deadline` passes. Samples are not taken.
    pub fn wait(&self, deadline: Instant, also: Option<RawFd>) -> Result<(), WireError> {
        let fds = [self.shared.ready.as_raw_fd(), also.unwrap_or(-1)];
        crate::wait_readable(fds, deadline, "wait for a zenoh sample")
    }
}
