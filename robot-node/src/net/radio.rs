//! Neighbour messages over zenoh: the radio to the robots on other hosts.
//!
//! Robot i's inbox is a [`Mailbox`] on its inbox key (`wire::zenoh::inbox_key`); a neighbour
//! puts each message there, as bytes converted once (`wire::zenoh::encode_message`). A
//! publisher per neighbour is declared the first time one is needed, so that zenoh resolves
//! the key once; [`ZenohRadio::open_links`] declares them for the whole team up front and
//! waits until the teammates' inboxes are known.

use super::faults::FaultyLinks;
use crate::radio::{Inbox, Radio, RadioError, receive_until};
use std::collections::{HashMap, VecDeque};
use std::time::{Duration, Instant};
use tracking::{MessagesSent, NeighbourMessage, RobotId};
use wire::zenoh::{Mailbox, Presence, announce, decode_message, encode_message, inbox_key};
use wire::{RunName, robot_node_name};
use zenoh::Wait;
use zenoh::bytes::ZBytes;
use zenoh::pubsub::Publisher;

/// Messages an inbox holds before the oldest are dropped: a few steps of every neighbour.
const INBOX_CAPACITY: usize = 4096;
/// How often [`ZenohRadio::open_links`] looks again for inboxes not known yet.
const LINK_RETRY: Duration = Duration::from_millis(10);

/// Robot `me`'s radio on a zenoh session.
pub struct ZenohRadio {
    session: zenoh::Session,
    run: RunName,
    me: RobotId,
    inbox: Mailbox,
    links: HashMap<RobotId, Publisher<'static>>,
    sent: MessagesSent,
    arrived: Vec<ZBytes>,
    /// Injected faults, if any, and the messages held back by an injected delay.
    faults: Option<FaultyLinks>,
    held: VecDeque<(Instant, NeighbourMessage)>,
    _presence: Presence,
}

pub(crate) fn radio_error(what: &str, e: impl std::fmt::Display) -> RadioError {
    RadioError::Transport(wire::zenoh_error(what, e))
}

impl ZenohRadio {
    /// Announces robot `me` in run `run` on `session` (refused if the network already has a
    /// live robot `me` in a run of that name, or a process of another wire format) and
    /// subscribes it to its inbox.
    pub fn new(
        session: zenoh::Session,
        run: &RunName,
        me: RobotId,
    ) -> Result<ZenohRadio, RadioError> {
        let presence = announce(&session, run, &robot_node_name(me))?;
        let inbox = Mailbox::new(&session, &inbox_key(run, me), INBOX_CAPACITY)?;
        Ok(ZenohRadio {
            session,
            run: run.clone(),
            me,
            inbox,
            links: HashMap::new(),
            sent: MessagesSent::default(),
            arrived: Vec::new(),
            faults: None,
            held: VecDeque::new(),
            _presence: presence,
        })
    }

    /// The same radio with `faults` injected on its links.
    pub fn with_faults(mut self, faults: FaultyLinks) -> ZenohRadio {
        self.faults = Some(faults);
        self
    }

    /// The session, to ask where it listens.
    pub fn session(&self) -> &zenoh::Session {
        &self.session
    }

    /// Declares a publisher to every robot of `peers` and waits until each has a subscriber
    /// (its inbox) or `deadline`; returns the robots whose inbox was not seen.
    pub fn open_links(&mut self, peers: &[RobotId], deadline: Instant) -> Vec<RobotId> {
        let me = self.me;
        for &j in peers.iter().filter(|&&j| j != me) {
            if let Err(e) = self.link(j) {
                tracing::warn!(peer = j, "could not declare a link: {e}");
            }
        }
        let mut pending: Vec<RobotId> = peers.iter().copied().filter(|&j| j != self.me).collect();
        loop {
            pending.retain(|j| {
                !self
                    .links
                    .get(j)
                    .is_some_and(|p| p.matching_status().wait().is_ok_and(|s| s.matching()))
            });
            if pending.is_empty() || Instant::now() >= deadline {
                return pending;
            }
            std::thread::sleep(LINK_RETRY);
        }
    }

    fn link(&mut self, to: RobotId) -> Result<&Publisher<'static>, RadioError> {
        if !self.links.contains_key(&to) {
            let publisher = self
                .session
                .declare_publisher(inbox_key(&self.run, to))
                .wait()
                .map_err(|e| radio_error("declare a publisher", e))?;
            self.links.insert(to, publisher);
        }
        Ok(&self.links[&to])
    }

    /// Appends every message waiting in the inbox to `into` (once its injected delay, if
    /// any, has passed).
    pub(crate) fn drain(&mut self, into: &mut Vec<NeighbourMessage>) {
        self.arrived.clear();
        self.inbox.take(&mut self.arrived);
        let due = Instant::now() + self.faults.as_ref().map_or(Duration::ZERO, |f| f.delay());
        for bytes in &self.arrived {
            match decode_message(&bytes.to_bytes(), self.run.id()) {
                Ok(m) => self.held.push_back((due, m)),
                Err(why) => tracing::warn!(robot = self.me, "zenoh message dropped: {why}"),
            }
        }
        let now = Instant::now();
        while self.held.front().is_some_and(|(due, _)| *due <= now) {
            into.extend(self.held.pop_front().map(|(_, m)| m));
        }
    }

    /// Blocks until a message is queued, `also` is readable or `deadline` passes.
    pub(crate) fn wait_or(
        &self,
        deadline: Instant,
        also: Option<std::os::fd::RawFd>,
    ) -> Result<(), RadioError> {
        let until = self
            .held
            .front()
            .map_or(deadline, |&(due, _)| due.min(deadline));
        Ok(self.inbox.wait(until, also)?)
    }
}

impl Inbox for ZenohRadio {
    fn take(&mut self, into: &mut Vec<NeighbourMessage>) -> Result<(), RadioError> {
        self.drain(into);
        Ok(())
    }

    fn wait(&mut self, deadline: Instant) -> Result<(), RadioError> {
        self.wait_or(deadline, None)
    }
}

impl Radio for ZenohRadio {
    fn send(&mut self, to: &[RobotId], message: &NeighbourMessage) -> Result<(), RadioError> {
        // Encoded once; each put shares the buffer (a ZBytes clone is a reference count).
        let (bytes, clipped) = encode_message(message, self.run.id());
        if !clipped.is_empty() {
            tracing::warn!(kind = ?message.kind(), "message clipped to the payload's capacity");
        }
        let bytes = ZBytes::from(bytes);
        let len = bytes.len() as u32;
        let me = self.me;
        let step = message.tag().step;
        for &j in to.iter().filter(|&&j| j != me) {
            self.sent.network += 1;
            if self.faults.as_mut().is_some_and(|f| f.drops(step, j)) {
                self.sent.network_dropped += 1;
                continue;
            }
            self.sent.network_bytes += len;
            let put = self.link(j).and_then(|p| {
                p.put(bytes.clone())
                    .wait()
                    .map_err(|e| radio_error("put", e))
            });
            if let Err(e) = put {
                tracing::warn!(neighbour = j, "message lost: {e}");
                self.sent.network_dropped += 1;
            }
        }
        Ok(())
    }

    fn receive(
        &mut self,
        deadline: Instant,
        into: &mut Vec<NeighbourMessage>,
    ) -> Result<(), RadioError> {
        receive_until(self, deadline, into)
    }

    fn sent(&self) -> MessagesSent {
        self.sent
    }
}
