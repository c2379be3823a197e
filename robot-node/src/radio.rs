//! Neighbour messaging: what a robot sends to and hears from the robots within range.
//!
//! The interface is transport-neutral: iceoryx2 on one host ([`crate::ipc::IpcRadio`]), an
//! in-process hub for tests ([`InProcessRadio`]), a networked middleware between hosts. Every
//! transport carries the domain's [`NeighbourMessage`] and converts it at its own boundary.

use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Instant;
use tracking::{MessagesSent, NeighbourMessage, RobotId};

/// A radio failure that the robot cannot work around (a lost transport, not a lost message).
#[derive(Debug, thiserror::Error)]
pub enum RadioError {
    #[error("radio: {0}")]
    Transport(#[from] wire::WireError),
    /// A robot of an [`InProcessNet`] panicked while it held the network.
    #[error("radio: the in-process network was left poisoned by a panic")]
    Poisoned,
}

/// A robot's link to its neighbours.
pub trait Radio {
    /// Sends `message` to each robot in `to`. A neighbour that is gone is not an error.
    fn send(&mut self, to: &[RobotId], message: &NeighbourMessage) -> Result<(), RadioError>;

    /// Blocks until at least one message arrived or `deadline` passed, and appends what
    /// arrived to `into` (nothing at the deadline).
    fn receive(
        &mut self,
        deadline: Instant,
        into: &mut Vec<NeighbourMessage>,
    ) -> Result<(), RadioError>;

    /// Messages handed to the transport so far, one per message and recipient.
    fn sent(&self) -> MessagesSent;
}

/// A transport's inbox, as [`receive_until`] drives it.
pub(crate) trait Inbox {
    /// Appends what has arrived to `into`, without blocking.
    fn take(&mut self, into: &mut Vec<NeighbourMessage>) -> Result<(), RadioError>;
    /// Blocks until something may have arrived, at most until `deadline`.
    fn wait(&mut self, deadline: Instant) -> Result<(), RadioError>;
}

/// [`Radio::receive`] over `inbox`: returns as soon as something arrived, or at `deadline`.
pub(crate) fn receive_until(
    inbox: &mut impl Inbox,
    deadline: Instant,
    into: &mut Vec<NeighbourMessage>,
) -> Result<(), RadioError> {
    loop {
        let before = into.len();
        inbox.take(into)?;
        if into.len() > before || Instant::now() >= deadline {
            return Ok(());
        }
        inbox.wait(deadline)?;
    }
}

#[derive(Default)]
struct Inboxes {
    queues: HashMap<RobotId, VecDeque<NeighbourMessage>>,
}

/// An in-process network: one [`InProcessRadio`] per robot, for tests and single-process
/// evaluation.
#[derive(Clone, Default)]
pub struct InProcessNet {
    shared: Arc<(Mutex<Inboxes>, Condvar)>,
}

impl InProcessNet {
    pub fn new() -> InProcessNet {
        InProcessNet::default()
    }

    /// Robot `id`'s radio on this network.
    pub fn radio(&self, id: RobotId) -> InProcessRadio {
        self.shared
            .0
            .lock()
            .expect("no radio panicked holding the lock")
            .queues
            .entry(id)
            .or_default();
        InProcessRadio {
            id,
            net: self.clone(),
            sent: MessagesSent::default(),
        }
    }
}

/// One robot's end of an [`InProcessNet`].
#[derive(Clone)]
pub struct InProcessRadio {
    id: RobotId,
    net: InProcessNet,
    sent: MessagesSent,
}

impl Radio for InProcessRadio {
    fn send(&mut self, to: &[RobotId], message: &NeighbourMessage) -> Result<(), RadioError> {
        let (lock, wake) = &*self.net.shared;
        let mut inboxes = lock.lock().map_err(|_| RadioError::Poisoned)?;
        for id in to {
            if let Some(queue) = inboxes.queues.get_mut(id) {
                queue.push_back(message.clone());
                self.sent.local += 1;
            }
        }
        wake.notify_all();
        Ok(())
    }

    fn receive(
        &mut self,
        deadline: Instant,
        into: &mut Vec<NeighbourMessage>,
    ) -> Result<(), RadioError> {
        let (lock, wake) = &*self.net.shared;
        let mut inboxes = lock.lock().map_err(|_| RadioError::Poisoned)?;
        loop {
            let queue = inboxes.queues.entry(self.id).or_default();
            if !queue.is_empty() {
                into.extend(queue.drain(..));
                return Ok(());
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(());
            }
            inboxes = wake
                .wait_timeout(inboxes, deadline - now)
                .map_err(|_| RadioError::Poisoned)?
                .0;
        }
    }

    fn sent(&self) -> MessagesSent {
        self.sent
    }
}
