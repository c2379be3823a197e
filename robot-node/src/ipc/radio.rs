//! Neighbour messages over iceoryx2: every robot has an inbox per message kind; a sender
//! opens a publisher on a neighbour's inbox the first time it sends it a message and keeps
//! it for the episode, and rings the neighbour's [`RadioWakes`] after a message if the
//! neighbour has looked at its inboxes since it was last rung; a GNN
//! publisher is opened again, wider, the first time the network sends a wider vector.
//! Intents travel in the GNN inbox (`wire::SliceMessage` for `tracking::IntentMessage`), on
//! the same links.
//!
//! Opening a link costs 0.2-1 ms of CPU (iceoryx2 reads the service's static config,
//! writes a service tag and port files, creates a data segment): more than a step's
//! compute, but far under a hop's deadline, so the first message to a new neighbour is
//! late by that much and no more. Links opened ahead of need, to every robot in sensing
//! range (four times the area of communication range), were measured to cost more than
//! they save on a crowded host (docs/results.md, "Scale"). A robot told its whole team
//! (`--link-all`) opens every link before its first step ([`crate::ipc::connect`] with
//! peers).

use super::{IpcError, port_error};
use crate::radio::{Inbox, Radio, RadioError, receive_until};
use iceoryx2::node::Node;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use std::collections::HashMap;
use std::rc::Rc;
use std::time::{Duration, Instant};
use tracking::{
    CoverageMessage, GnnMessage, IntentMessage, MessageKind, MessagesSent, NeighbourMessage,
    RobotId,
};
use wire::{
    GNN_INITIAL_VECTOR, Ipc, Message, RadioWaker, RadioWakes, RunName, SliceMessage,
    SlicePublisher, Topic, WireCoverage, WireGnnHeader, decode_vector, iceoryx,
    open_existing_gnn_inbox, open_existing_topic, open_gnn_inbox, open_topic, send_parts,
};

/// How often [`IpcRadio::open_links`] looks again for inboxes that do not exist yet.
const LINK_RETRY: Duration = Duration::from_millis(100);

/// Whether opening a link may create the neighbour's inbox.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Opening {
    OrCreate,
    Existing,
}

/// Fills `slot` with what `open` gives unless it holds something; whether it does now
/// (`open` gives `None` while the neighbour has not created its inbox).
fn fill<P>(
    slot: &mut Option<P>,
    open: impl FnOnce() -> Result<Option<P>, IpcError>,
) -> Result<bool, IpcError> {
    if slot.is_none() {
        *slot = open()?;
    }
    Ok(slot.is_some())
}

/// A publisher of GNN vectors of at most `capacity` values.
struct GnnPublisher {
    port: SlicePublisher<GnnMessage>,
    capacity: usize,
}

/// The ports to one neighbour.
#[derive(Default)]
struct Link {
    coverage: Option<Publisher<Ipc, WireCoverage, ()>>,
    gnn: Option<GnnPublisher>,
    /// The narrower publisher `gnn` replaced, and the step it was replaced in: kept for a
    /// step, since a neighbour that has not received since connects to a publisher (and
    /// so receives what it sent) only while it exists.
    retired: Option<(GnnPublisher, u64)>,
    /// Rings the neighbour's [`RadioWakes`].
    wake: Option<RadioWaker>,
}

pub struct IpcRadio {
    node: Rc<Node<Ipc>>,
    run: RunName,
    me: RobotId,
    coverage_in: Subscriber<Ipc, WireCoverage, ()>,
    gnn_in: Subscriber<Ipc, [f32], WireGnnHeader>,
    wakes: RadioWakes,
    links: HashMap<RobotId, Link>,
    /// The widest vector sent so far: a GNN publisher is opened with room for it, rounded
    /// up to a power of two so that a network whose widths vary reopens few times.
    widest: usize,
    /// The step of the last GNN message sent.
    step: u64,
    coverage_out: Box<WireCoverage>,
    sent: MessagesSent,
}

impl IpcRadio {
    pub(crate) fn new(
        node: Rc<Node<Ipc>>,
        run: &RunName,
        me: RobotId,
    ) -> Result<IpcRadio, IpcError> {
        // First: a second process with this robot's id is refused here, before it touches
        // the inboxes.
        let wakes = RadioWakes::bind(run, me)?;
        let coverage_in = open_topic(&node, run, Topic::coverage(me))?
            .subscriber_builder()
            .create()
            .map_err(|e| port_error("subscribe to the coverage inbox", e))?;
        let gnn_in = open_gnn_inbox(&node, run, me)?
            .subscriber_builder()
            .create()
            .map_err(|e| port_error("subscribe to the gnn inbox", e))?;
        Ok(IpcRadio {
            node,
            run: run.clone(),
            me,
            coverage_in,
            gnn_in,
            wakes,
            links: HashMap::new(),
            widest: GNN_INITIAL_VECTOR,
            step: 0,
            coverage_out: Box::default(),
            sent: MessagesSent::default(),
        })
    }

    /// Opens the link to `to` for `kind` unless it is open; whether it is open now (with
    /// [`Opening::Existing`], not while `to` has not created its inbox).
    fn open_link(
        &mut self,
        to: RobotId,
        kind: MessageKind,
        opening: Opening,
    ) -> Result<bool, IpcError> {
        let link = self.links.entry(to).or_default();
        if link.wake.is_none() {
            link.wake = Some(self.wakes.waker(to)?);
        }
        let (node, run, widest) = (&self.node, &self.run, self.widest);
        if link.gnn.as_ref().is_some_and(|g| g.capacity < widest) {
            link.retired = link.gnn.take().map(|g| (g, self.step));
        }
        match kind {
            MessageKind::Coverage => fill(&mut link.coverage, || {
                let service = match opening {
                    Opening::OrCreate => Some(open_topic(node, run, Topic::coverage(to))?),
                    Opening::Existing => open_existing_topic(node, run, Topic::coverage(to))?,
                };
                service
                    .map(|s| s.publisher_builder().create())
                    .transpose()
                    .map_err(|e| port_error("create a coverage publisher", e))
            }),
            // The vector is a slice: a publisher is opened with room for the widest vector sent
            // so far (rounded up to a power of two), and opened again, wider, when the network
            // sends a wider one.
            MessageKind::Gnn | MessageKind::Intent => fill(&mut link.gnn, || {
                let service = match opening {
                    Opening::OrCreate => Some(open_gnn_inbox(node, run, to)?),
                    Opening::Existing => open_existing_gnn_inbox(node, run, to)?,
                };
                let capacity = widest.next_power_of_two();
                service
                    .map(|s| {
                        let port = s
                            .publisher_builder()
                            .initial_max_slice_len(capacity)
                            .create()?;
                        Ok(GnnPublisher { port, capacity })
                    })
                    .transpose()
                    .map_err(|e: iceoryx2::port::publisher::PublisherCreateError| {
                        port_error("create a gnn publisher", e)
                    })
            }),
        }
    }

    /// Moves the radio's clock to `step`, dropping the publishers retired two steps before.
    fn retire_until(&mut self, step: u64) {
        if step == self.step {
            return;
        }
        self.step = step;
        for link in self.links.values_mut() {
            if link.retired.as_ref().is_some_and(|&(_, at)| step > at + 1) {
                link.retired = None;
            }
        }
    }

    /// Opens the links of `kind` to every robot of `peers` as their inboxes appear, until
    /// `deadline`; returns the robots whose inbox did not appear (their links open lazily,
    /// when they come into range, as do those of a robot whose link failed to open). Only a robot creates its own inbox: a hundred processes
    /// racing to create one service contend in iceoryx2.
    pub fn open_links(
        &mut self,
        peers: &[RobotId],
        kind: MessageKind,
        deadline: Instant,
    ) -> Vec<RobotId> {
        let mut pending: Vec<RobotId> = peers.iter().copied().filter(|&j| j != self.me).collect();
        loop {
            let mut still = Vec::new();
            for &j in &pending {
                match self.open_link(j, kind, Opening::Existing) {
                    Ok(true) => {}
                    Ok(false) => still.push(j),
                    Err(e) => tracing::warn!(peer = j, "no link yet, linking when in range: {e}"),
                }
            }
            pending = still;
            if pending.is_empty() || Instant::now() >= deadline {
                return pending;
            }
            std::thread::sleep(LINK_RETRY);
        }
    }

    /// The descriptor that is readable while a neighbour's wake-up is pending, so that a
    /// radio over two transports can wait on both at once ([`crate::HostRadio`]).
    pub(crate) fn wake_fd(&self) -> std::os::fd::RawFd {
        self.wakes.fd()
    }

    /// Consumes pending wake-ups without blocking (after a wait on [`Self::wake_fd`]).
    pub(crate) fn clear_wakes(&self) -> Result<(), RadioError> {
        Ok(self.wakes.clear()?)
    }

    /// Appends every message waiting in the inboxes to `into`. Arms the robot's doorbell
    /// first, so that a neighbour whose message this misses rings it.
    pub(crate) fn drain(&self, into: &mut Vec<NeighbourMessage>) -> Result<(), RadioError> {
        self.wakes.arm();
        let run = self.run.id();
        while let Some(s) = self.coverage_in.receive().map_err(receive_error)? {
            match CoverageMessage::from_payload(&s, run) {
                Ok(m) => into.push(NeighbourMessage::Coverage(m)),
                Err(why) => tracing::warn!("coverage message dropped: {why}"),
            }
        }
        while let Some(s) = self.gnn_in.receive().map_err(receive_error)? {
            match decode_vector(s.user_header(), s.payload(), run) {
                Ok(m) => into.push(m),
                Err(why) => tracing::warn!("gnn message dropped: {why}"),
            }
        }
        Ok(())
    }
}

impl Inbox for IpcRadio {
    fn take(&mut self, into: &mut Vec<NeighbourMessage>) -> Result<(), RadioError> {
        self.drain(into)
    }

    fn wait(&mut self, deadline: Instant) -> Result<(), RadioError> {
        wire::wait_readable([self.wakes.fd()], deadline, "wait for neighbours")?;
        self.clear_wakes()
    }
}

fn receive_error(e: iceoryx2::port::ReceiveError) -> RadioError {
    RadioError::Transport(iceoryx("receive a neighbour message", e))
}

impl Radio for IpcRadio {
    fn send(&mut self, to: &[RobotId], message: &NeighbourMessage) -> Result<(), RadioError> {
        let run = self.run.id();
        let kind = message.kind();
        if let NeighbourMessage::Coverage(m) = message
            && !m.to_payload(run, &mut self.coverage_out).is_empty()
        {
            tracing::warn!(kind = ?kind, "message clipped to the payload's capacity");
        }
        if let NeighbourMessage::Gnn(m) = message {
            self.widest = self.widest.max(m.vector.len());
            self.retire_until(m.step);
        }
        let coverage = *self.coverage_out;
        // A vector message's parts, made once for every neighbour.
        let vector = match message {
            NeighbourMessage::Coverage(_) => None,
            NeighbourMessage::Gnn(m) => Some((m.to_parts(run), GnnMessage::WHAT)),
            NeighbourMessage::Intent(m) => Some((m.to_parts(run), IntentMessage::WHAT)),
        };
        for &j in to {
            if j == self.me {
                continue;
            }
            if let Err(e) = self.open_link(j, kind, Opening::OrCreate) {
                tracing::warn!(neighbour = j, "no link: {e}");
                continue;
            }
            let link = &self.links[&j];
            let sent = match &vector {
                None => link.coverage.as_ref().map(|p| {
                    p.send_copy(coverage)
                        .map(drop)
                        .map_err(|e| iceoryx("send a coverage message", e))
                }),
                Some(((header, values), what)) => link
                    .gnn
                    .as_ref()
                    .map(|p| send_parts(&p.port, *header, values, what)),
            };
            if let Some(Err(e)) = sent {
                tracing::warn!(neighbour = j, "send failed: {e}");
                continue;
            }
            if let Some(Err(e)) = link.wake.as_ref().map(RadioWaker::wake) {
                tracing::warn!(neighbour = j, "wake failed: {e}");
            }
            self.sent.local += 1;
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
