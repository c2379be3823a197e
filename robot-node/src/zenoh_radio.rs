//! Neighbour messages over zenoh: the radio of a robot whose neighbours may be on other hosts.
//!
//! Robot i subscribes to its inbox key (`wire::zenoh::inbox_key`); a neighbour puts each
//! message there, as bytes converted once (`wire::zenoh::encode_message`). A publisher per
//! neighbour is declared the first time one is needed (or when [`Radio::prepare`] names the
//! robot), so that zenoh resolves the key once, off the critical path.

use crate::radio::{Radio, RadioError};
use std::collections::HashMap;
use std::time::Instant;
use tracking::{MessageKind, NeighbourMessage, RobotId};
use wire::RunName;
use wire::zenoh::{decode_message, encode_message, inbox_key};
use zenoh::Wait;
use zenoh::bytes::ZBytes;
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::Sample;

/// Messages an inbox holds before the oldest are dropped: a few steps of every neighbour.
const INBOX_CAPACITY: usize = 4096;

/// Robot `me`'s radio on a zenoh session.
pub struct ZenohRadio {
    session: zenoh::Session,
    run: RunName,
    me: RobotId,
    inbox: Subscriber<FifoChannelHandler<Sample>>,
    links: HashMap<RobotId, Publisher<'static>>,
    sent: u64,
}

fn radio_error(what: &str, e: impl std::fmt::Display) -> RadioError {
    RadioError(format!("zenoh could not {what}: {e}"))
}

impl ZenohRadio {
    /// Subscribes robot `me` of run `run` to its inbox on `session`.
    pub fn new(
        session: zenoh::Session,
        run: &RunName,
        me: RobotId,
    ) -> Result<ZenohRadio, RadioError> {
        let inbox = session
            .declare_subscriber(inbox_key(run, me))
            .with(zenoh::handlers::FifoChannel::new(INBOX_CAPACITY))
            .wait()
            .map_err(|e| radio_error("subscribe to the inbox", e))?;
        Ok(ZenohRadio {
            session,
            run: run.clone(),
            me,
            inbox,
            links: HashMap::new(),
            sent: 0,
        })
    }

    /// Messages handed to zenoh so far, one per neighbour a message was sent to.
    pub fn sent(&self) -> u64 {
        self.sent
    }

    /// The session, to ask where it listens.
    pub fn session(&self) -> &zenoh::Session {
        &self.session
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

    fn take(&self, sample: Sample, into: &mut Vec<NeighbourMessage>) {
        match decode_message(&sample.payload().to_bytes(), self.run.id()) {
            Ok(m) => into.push(m),
            Err(why) => tracing::warn!(robot = self.me, "zenoh message dropped: {why}"),
        }
    }
}

impl Radio for ZenohRadio {
    fn send(&mut self, to: &[RobotId], message: &NeighbourMessage) -> Result<(), RadioError> {
        // Encoded once; each put shares the buffer (a ZBytes clone is a reference count).
        let bytes = ZBytes::from(encode_message(message, self.run.id()));
        let me = self.me;
        for &j in to.iter().filter(|&&j| j != me) {
            match self.link(j) {
                Ok(publisher) => {
                    if let Err(e) = publisher.put(bytes.clone()).wait() {
                        tracing::warn!(neighbour = j, "zenoh put failed: {e}");
                    }
                    self.sent += 1;
                }
                Err(e) => tracing::warn!(neighbour = j, "no link: {e}"),
            }
        }
        Ok(())
    }

    fn receive(
        &mut self,
        deadline: Instant,
        into: &mut Vec<NeighbourMessage>,
    ) -> Result<(), RadioError> {
        let first = self
            .inbox
            .recv_deadline(deadline)
            .map_err(|e| radio_error("receive", e))?;
        let Some(first) = first else {
            return Ok(());
        };
        self.take(first, into);
        while let Some(sample) = self
            .inbox
            .try_recv()
            .map_err(|e| radio_error("receive", e))?
        {
            self.take(sample, into);
        }
        Ok(())
    }

    fn prepare(&mut self, peers: &[RobotId], _kind: MessageKind) -> Result<(), RadioError> {
        let me = self.me;
        for &j in peers.iter().filter(|&&j| j != me) {
            if let Err(e) = self.link(j) {
                tracing::warn!(peer = j, "could not prepare a link: {e}");
            }
        }
        Ok(())
    }
}
