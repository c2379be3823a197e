//! Neighbour messages over iceoryx2: every robot has an inbox per message kind and a wake-up
//! event; a sender opens a publisher on each neighbour's inbox the first time it needs one
//! (or when [`Radio::prepare`] names the robot) and keeps it for the episode.
//!
//! Links exist only between robots that were ever in sensing range of each other, not
//! between all pairs of the team.

use super::{IpcError, port_error};
use crate::radio::{CoverageMessage, GnnMessage, Message, Radio, RadioError};
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use std::collections::HashMap;
use std::rc::Rc;
use std::time::Instant;
use tracking::RobotId;
use tracking::wire::{
    Ipc, MAX_SENSED_TARGETS, MAX_VECTOR, RunName, Topic, Wake, WireCoverage, WireCoverageEntry,
    WireGnnMessage, open_topic, open_wake,
};

/// The bits of a primitive mask that name a primitive.
const PRIMITIVE_BITS: u8 = (1 << tracking::Primitive::COUNT) - 1;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Coverage,
    Gnn,
}

/// The ports to one neighbour.
#[derive(Default)]
struct Link {
    coverage: Option<Publisher<Ipc, WireCoverage, ()>>,
    gnn: Option<Publisher<Ipc, WireGnnMessage, ()>>,
    wake: Option<Notifier<Ipc>>,
}

pub struct IpcRadio {
    node: Rc<Node<Ipc>>,
    run: RunName,
    me: RobotId,
    coverage_in: Subscriber<Ipc, WireCoverage, ()>,
    gnn_in: Subscriber<Ipc, WireGnnMessage, ()>,
    wake: Listener<Ipc>,
    links: HashMap<RobotId, Link>,
    kind_in_use: Option<Kind>,
    coverage_out: Box<WireCoverage>,
    gnn_out: Box<WireGnnMessage>,
}

impl IpcRadio {
    pub(crate) fn new(
        node: Rc<Node<Ipc>>,
        run: &RunName,
        me: RobotId,
    ) -> Result<IpcRadio, IpcError> {
        let coverage_in = open_topic::<WireCoverage>(&node, run, Topic::Coverage(me))?
            .subscriber_builder()
            .create()
            .map_err(|e| port_error("subscribe to the coverage inbox", e))?;
        let gnn_in = open_topic::<WireGnnMessage>(&node, run, Topic::Gnn(me))?
            .subscriber_builder()
            .create()
            .map_err(|e| port_error("subscribe to the gnn inbox", e))?;
        let wake = open_wake(&node, run, Wake::Radio(me))?
            .listener_builder()
            .create()
            .map_err(|e| port_error("listen for neighbours", e))?;
        Ok(IpcRadio {
            node,
            run: run.clone(),
            me,
            coverage_in,
            gnn_in,
            wake,
            links: HashMap::new(),
            kind_in_use: None,
            coverage_out: Box::new(WireCoverage::empty()),
            gnn_out: Box::new(WireGnnMessage::empty()),
        })
    }

    /// The link to `to`, with a publisher of `kind`, opened if needed.
    fn link(&mut self, to: RobotId, kind: Kind) -> Result<&mut Link, IpcError> {
        let link = self.links.entry(to).or_default();
        if link.wake.is_none() {
            link.wake = Some(
                open_wake(&self.node, &self.run, Wake::Radio(to))?
                    .notifier_builder()
                    .create()
                    .map_err(|e| port_error("create a neighbour notifier", e))?,
            );
        }
        match kind {
            Kind::Coverage if link.coverage.is_none() => {
                link.coverage = Some(
                    open_topic::<WireCoverage>(&self.node, &self.run, Topic::Coverage(to))?
                        .publisher_builder()
                        .create()
                        .map_err(|e| port_error("create a coverage publisher", e))?,
                );
            }
            Kind::Gnn if link.gnn.is_none() => {
                link.gnn = Some(
                    open_topic::<WireGnnMessage>(&self.node, &self.run, Topic::Gnn(to))?
                        .publisher_builder()
                        .create()
                        .map_err(|e| port_error("create a gnn publisher", e))?,
                );
            }
            _ => {}
        }
        Ok(link)
    }

    fn encode(&mut self, message: &Message) -> Kind {
        let run = self.run.id();
        match message {
            Message::Coverage(m) => {
                let out = &mut *self.coverage_out;
                if m.targets.len() > MAX_SENSED_TARGETS {
                    tracing::warn!(
                        targets = m.targets.len(),
                        "coverage message clipped to {MAX_SENSED_TARGETS} targets"
                    );
                }
                out.run = run;
                out.step = m.step;
                out.sender = m.sender;
                out.count = m.targets.len().min(MAX_SENSED_TARGETS) as u32;
                for (slot, &(id, primitives)) in out.targets.iter_mut().zip(&m.targets) {
                    *slot = WireCoverageEntry {
                        id,
                        primitives,
                        _pad: [0; 3],
                    };
                }
                Kind::Coverage
            }
            Message::Gnn(m) => {
                let out = &mut *self.gnn_out;
                if m.vector.len() > MAX_VECTOR {
                    tracing::warn!(len = m.vector.len(), "gnn vector clipped to {MAX_VECTOR}");
                }
                let len = m.vector.len().min(MAX_VECTOR);
                out.run = run;
                out.step = m.step;
                out.layer = m.layer;
                out.hop = m.hop;
                out.sender = m.sender;
                out.degree = m.degree;
                out.len = len as u32;
                out.vector[..len].copy_from_slice(&m.vector[..len]);
                Kind::Gnn
            }
        }
    }

    fn drain(&self, into: &mut Vec<Message>) -> Result<(), RadioError> {
        let run = self.run.id();
        while let Some(s) = self.coverage_in.receive().map_err(radio_error)? {
            if s.run != run {
                continue;
            }
            let count = (s.count as usize).min(MAX_SENSED_TARGETS);
            into.push(Message::Coverage(CoverageMessage {
                step: s.step,
                sender: s.sender,
                targets: s.targets[..count]
                    .iter()
                    .map(|e| (e.id, e.primitives & PRIMITIVE_BITS))
                    .filter(|&(_, mask)| mask != 0)
                    .collect(),
            }));
        }
        while let Some(s) = self.gnn_in.receive().map_err(radio_error)? {
            if s.run != run {
                continue;
            }
            let len = (s.len as usize).min(MAX_VECTOR);
            let vector = &s.vector[..len];
            if vector.iter().any(|v| !v.is_finite()) {
                tracing::warn!(
                    sender = s.sender,
                    step = s.step,
                    "non-finite gnn message dropped"
                );
                continue;
            }
            into.push(Message::Gnn(GnnMessage {
                step: s.step,
                layer: s.layer,
                hop: s.hop,
                sender: s.sender,
                degree: s.degree,
                vector: vector.to_vec(),
            }));
        }
        Ok(())
    }
}

fn radio_error(e: impl std::fmt::Debug) -> RadioError {
    RadioError(format!("{e:?}"))
}

impl Radio for IpcRadio {
    fn send(&mut self, to: &[RobotId], message: &Message) -> Result<(), RadioError> {
        let kind = self.encode(message);
        self.kind_in_use = Some(kind);
        let (coverage, gnn) = (*self.coverage_out, *self.gnn_out);
        for &j in to {
            if j == self.me {
                continue;
            }
            let link = match self.link(j, kind) {
                Ok(link) => link,
                Err(e) => {
                    tracing::warn!(neighbour = j, "no link: {e}");
                    continue;
                }
            };
            let sent = match kind {
                Kind::Coverage => link
                    .coverage
                    .as_ref()
                    .map(|p| p.send_copy(coverage).map(drop)),
                Kind::Gnn => link.gnn.as_ref().map(|p| p.send_copy(gnn).map(drop)),
            };
            if let Some(Err(e)) = sent {
                tracing::warn!(neighbour = j, "send failed: {e:?}");
                continue;
            }
            if let Some(Err(e)) = link.wake.as_ref().map(|n| n.notify()) {
                tracing::warn!(neighbour = j, "wake failed: {e:?}");
            }
        }
        Ok(())
    }

    fn receive(&mut self, deadline: Instant, into: &mut Vec<Message>) -> Result<(), RadioError> {
        loop {
            let before = into.len();
            self.drain(into)?;
            if into.len() > before {
                return Ok(());
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(());
            }
            self.wake
                .timed_wait(|_| {}, deadline - now)
                .map_err(radio_error)?;
        }
    }

    fn prepare(&mut self, peers: &[RobotId]) -> Result<(), RadioError> {
        let Some(kind) = self.kind_in_use else {
            return Ok(());
        };
        for &j in peers {
            if j != self.me
                && let Err(e) = self.link(j, kind)
            {
                tracing::warn!(peer = j, "could not prepare a link: {e}");
            }
        }
        Ok(())
    }
}
