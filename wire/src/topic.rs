//! A run's topics and event services, and their limits: every process opens its ports here.
//!
//! A [`Topic<M>`] names a publish-subscribe service and the [`Message`] it carries, so that
//! opening it gives a service of that message's payload and nothing else: a topic opened with
//! the wrong payload does not compile. iceoryx2 refuses an opener that asks for more ports
//! than the creator reserved, so the limits are a function of the topic alone, decided once
//! in [`TopicKind::limits`] and [`Wake::limits`].

use crate::convert::Message;
use crate::error::{WireError, iceoryx};
use crate::service::{Ipc, MAX_NODES, PubSub, RunName};
use iceoryx2::node::Node;
use iceoryx2::prelude::ServiceName;
use iceoryx2::service::port_factory::event;
use std::marker::PhantomData;
use tracking::{ActionReport, Control, CoverageMessage, Reading, RobotId};

/// An opened event service.
pub type EventService = event::PortFactory<Ipc>;

/// A publish-subscribe service of a run, whatever it carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum TopicKind {
    /// world-sim -> robot `i`: its [`WireDetections`](super::WireDetections)s.
    Observation(RobotId),
    /// Any neighbour -> robot `i`: GNN vectors under a
    /// [`WireGnnHeader`](super::WireGnnHeader) (its inbox; see
    /// [`open_gnn_inbox`](super::open_gnn_inbox)).
    Gnn(RobotId),
    /// Any neighbour -> robot `i`: [`WireCoverage`](super::WireCoverage)s (its inbox).
    Coverage(RobotId),
    /// Every robot -> world-sim (or a recorder): [`WireAction`](super::WireAction)s.
    Action,
    /// world-sim or the launcher -> every robot: [`WireControl`](super::WireControl).
    Control,
    /// A coordinator -> every robot: weights bundles.
    Weights,
}

/// A topic of a run that carries `M`.
pub struct Topic<M> {
    kind: TopicKind,
    message: PhantomData<fn() -> M>,
}

impl<M> Clone for Topic<M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for Topic<M> {}

impl<M> std::fmt::Debug for Topic<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.kind.fmt(f)
    }
}

impl<M> Topic<M> {
    const fn of(kind: TopicKind) -> Topic<M> {
        Topic {
            kind,
            message: PhantomData,
        }
    }
}

impl Topic<Reading> {
    /// world-sim -> robot `robot`: its readings.
    pub const fn observation(robot: RobotId) -> Topic<Reading> {
        Topic::of(TopicKind::Observation(robot))
    }
}

impl Topic<CoverageMessage> {
    /// Any neighbour -> robot `robot`: coverage sets (its inbox).
    pub const fn coverage(robot: RobotId) -> Topic<CoverageMessage> {
        Topic::of(TopicKind::Coverage(robot))
    }
}

impl Topic<ActionReport> {
    /// Every robot -> world-sim (or a recorder): actions.
    pub const ACTION: Topic<ActionReport> = Topic::of(TopicKind::Action);
}

impl Topic<Control> {
    /// world-sim or the launcher -> every robot: commands.
    pub const CONTROL: Topic<Control> = Topic::of(TopicKind::Control);
}

/// An event service of a run: how a process is woken after data was published for it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wake {
    /// Robot `i`'s sensor: a new observation or a control message.
    Sensor(RobotId),
    /// world-sim: an action.
    Sim,
}

/// Port, node and buffer limits of a publish-subscribe service.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PubSubLimits {
    pub publishers: usize,
    pub subscribers: usize,
    pub nodes: usize,
    /// Samples queued per publisher-subscriber connection.
    pub buffer: usize,
    pub history: usize,
}

/// Port and node limits of an event service.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EventLimits {
    pub notifiers: usize,
    pub listeners: usize,
    pub nodes: usize,
}

impl TopicKind {
    /// The limits every process uses for this topic. Inboxes and the action topic admit a
    /// publisher per robot; a subscriber's buffer holds a few steps of one sender.
    pub(crate) fn limits(self) -> PubSubLimits {
        let fan_in = PubSubLimits {
            publishers: MAX_NODES,
            subscribers: 2,
            nodes: MAX_NODES,
            buffer: 8,
            history: 0,
        };
        let fan_out = PubSubLimits {
            publishers: 4,
            subscribers: MAX_NODES,
            nodes: MAX_NODES,
            buffer: 2,
            history: 1,
        };
        match self {
            TopicKind::Observation(_) => PubSubLimits {
                publishers: 2,
                subscribers: 2,
                nodes: MAX_NODES,
                buffer: 2,
                history: 0,
            },
            TopicKind::Gnn(_) | TopicKind::Coverage(_) | TopicKind::Action => fan_in,
            TopicKind::Control => fan_out,
            TopicKind::Weights => PubSubLimits {
                buffer: 1,
                ..fan_out
            },
        }
    }

    pub(crate) fn path(self, run: &RunName) -> Result<ServiceName, WireError> {
        match self {
            TopicKind::Observation(i) => run.service_name(format_args!("robot/{i}/observation")),
            TopicKind::Gnn(i) => run.service_name(format_args!("robot/{i}/gnn")),
            TopicKind::Coverage(i) => run.service_name(format_args!("robot/{i}/coverage")),
            TopicKind::Action => run.service_name(format_args!("action")),
            TopicKind::Control => run.service_name(format_args!("control")),
            TopicKind::Weights => run.service_name(format_args!("weights")),
        }
    }
}

impl Wake {
    pub fn limits(self) -> EventLimits {
        match self {
            Wake::Sensor(_) => EventLimits {
                notifiers: 4,
                listeners: 2,
                nodes: MAX_NODES,
            },
            Wake::Sim => EventLimits {
                notifiers: MAX_NODES,
                listeners: 2,
                nodes: MAX_NODES,
            },
        }
    }

    fn path(self, run: &RunName) -> Result<ServiceName, WireError> {
        match self {
            Wake::Sensor(i) => run.service_name(format_args!("robot/{i}/wake-sensor")),
            Wake::Sim => run.service_name(format_args!("wake-sim")),
        }
    }
}

/// A publish-subscribe service builder with `limits` applied: a macro, because iceoryx2's
/// builder has `open` for both sized and slice payloads and a generic function cannot tell
/// them apart.
macro_rules! with_limits {
    ($builder:expr, $limits:expr) => {{
        let l: $crate::PubSubLimits = $limits;
        $builder
            .max_publishers(l.publishers)
            .max_subscribers(l.subscribers)
            .max_nodes(l.nodes)
            .subscriber_max_buffer_size(l.buffer)
            .history_size(l.history)
            .enable_safe_overflow(true)
    }};
}
pub(crate) use with_limits;

/// The builder of `topic`, with the topic's limits.
fn topic_builder<M: Message>(
    node: &Node<Ipc>,
    run: &RunName,
    topic: Topic<M>,
) -> Result<iceoryx2::service::builder::publish_subscribe::Builder<M::Payload, (), Ipc>, WireError>
{
    Ok(with_limits!(
        node.service_builder(&topic.kind.path(run)?)
            .publish_subscribe::<M::Payload>(),
        topic.kind.limits()
    ))
}

/// Opens (or creates) `topic` of `run`, with the topic's limits.
pub fn open_topic<M: Message>(
    node: &Node<Ipc>,
    run: &RunName,
    topic: Topic<M>,
) -> Result<PubSub<M::Payload>, WireError> {
    topic_builder(node, run, topic)?
        .open_or_create()
        .map_err(|e| iceoryx(format!("open {topic:?} of run `{run}`"), e))
}

/// Opens `topic` if its owner has created it; `None` while it does not exist yet. Many
/// processes creating one service at once contend in iceoryx2; waiting for the owner
/// avoids that.
pub fn open_existing_topic<M: Message>(
    node: &Node<Ipc>,
    run: &RunName,
    topic: Topic<M>,
) -> Result<Option<PubSub<M::Payload>>, WireError> {
    if_created(topic_builder(node, run, topic)?.open(), || {
        format!("open {topic:?} of run `{run}`")
    })
}

/// The service that `opened` is, or `None` while its owner has not created it yet.
pub(crate) fn if_created<S>(
    opened: Result<S, iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError>,
    what: impl FnOnce() -> String,
) -> Result<Option<S>, WireError> {
    use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError as E;
    match opened {
        Ok(service) => Ok(Some(service)),
        Err(E::DoesNotExist | E::HangsInCreation | E::IsMarkedForDestruction) => Ok(None),
        Err(e) => Err(iceoryx(what(), e)),
    }
}

/// Opens (or creates) the event service `wake` of `run`, with its limits.
pub fn open_wake(node: &Node<Ipc>, run: &RunName, wake: Wake) -> Result<EventService, WireError> {
    wake_builder(node, run, wake)?
        .open_or_create()
        .map_err(|e| iceoryx(format!("open {wake:?} of run `{run}`"), e))
}

/// Opens `wake` if its owner has created it; `None` while it does not exist yet (see
/// [`open_existing_topic`]).
pub fn open_existing_wake(
    node: &Node<Ipc>,
    run: &RunName,
    wake: Wake,
) -> Result<Option<EventService>, WireError> {
    use iceoryx2::service::builder::event::EventOpenError as E;
    match wake_builder(node, run, wake)?.open() {
        Ok(service) => Ok(Some(service)),
        Err(E::DoesNotExist | E::HangsInCreation | E::IsMarkedForDestruction) => Ok(None),
        Err(e) => Err(iceoryx(format!("open {wake:?} of run `{run}`"), e)),
    }
}

fn wake_builder(
    node: &Node<Ipc>,
    run: &RunName,
    wake: Wake,
) -> Result<iceoryx2::service::builder::event::Builder<Ipc>, WireError> {
    let l = wake.limits();
    Ok(node
        .service_builder(&wake.path(run)?)
        .event()
        .max_notifiers(l.notifiers)
        .max_listeners(l.listeners)
        .max_nodes(l.nodes))
}
