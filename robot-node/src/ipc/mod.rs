//! The iceoryx2 implementations of [`Sensor`](crate::Sensor), [`Radio`](crate::Radio) and
//! [`Actuator`](crate::Actuator): one robot process on a host shared with world-sim and
//! its team. Services, payloads and limits come from the `wire` crate.
//!
//! Every wait blocks (no spinning): on an iceoryx2 event listener that world-sim notifies
//! after publishing the robot's observation, and on the robot's [`wire::RadioWakes`], which
//! a neighbour rings after sending it a message.

mod actuator;
pub mod hop_probe;
mod radio;
mod sensor;
mod weights;

pub use actuator::IpcActuator;
pub use radio::IpcRadio;
pub use sensor::IpcSensor;
pub use weights::IpcWeights;

use iceoryx2::node::Node;
use std::fmt::Debug;
use std::rc::Rc;
use std::time::{Duration, Instant};
use tracking::MessageKind;
use tracking::RobotId;
use wire::{Ipc, RunName, WireError, open_existing_gnn_inbox, robot_node_name};

/// Failure to set up or use the robot's iceoryx2 ports.
#[derive(Debug, thiserror::Error)]
pub enum IpcError {
    #[error(transparent)]
    Wire(#[from] WireError),
}

pub(crate) fn port_error(what: &str, e: impl Debug) -> IpcError {
    IpcError::Wire(wire::iceoryx(what, e))
}

/// How long a starting robot waits for its teammates' inboxes to appear.
const LINK_WAIT: Duration = Duration::from_secs(10);

/// A robot's iceoryx2 endpoints, sharing one node.
pub struct IpcRobot {
    pub sensor: IpcSensor,
    pub radio: IpcRadio,
    pub actuator: IpcActuator,
    pub weights: IpcWeights,
}

/// What a robot links to before its first step: its teammates and the messages it sends
/// them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Links {
    pub peers: Vec<RobotId>,
    pub kind: MessageKind,
}

/// Creates robot `id`'s node and ports in run `run`, and the radio links of `links`. The
/// sensor's wake listener is created last: world-sim takes it as the sign that the robot is
/// ready. `startup_grace` is how long the robot waits for world-sim to appear before giving
/// up.
pub fn connect(
    run: &RunName,
    id: RobotId,
    links: Option<&Links>,
    startup_grace: Duration,
) -> Result<IpcRobot, IpcError> {
    let node = Rc::new(robot_node(run, id)?);
    let radio = linked_radio(&node, run, id, links, LINK_WAIT.min(startup_grace))?;
    let actuator = IpcActuator::new(&node, run)?;
    let weights = IpcWeights::new(&node, run)?;
    let sensor = IpcSensor::new(Rc::clone(&node), run, id, startup_grace)?;
    Ok(IpcRobot {
        sensor,
        radio,
        actuator,
        weights,
    })
}

/// Robot `id`'s radio, linked as `links` says, an actuator sending its actions to the run's
/// action service for whoever records them, and its inbox of pushed weights: a robot whose
/// readings are not world-sim's (a sensor log on the team clock, real hardware). It waits
/// at most `link_wait` for its teammates' inboxes (the time left before its first step).
pub fn connect_without_world(
    run: &RunName,
    id: RobotId,
    links: Option<&Links>,
    link_wait: Duration,
) -> Result<(IpcRadio, IpcActuator, IpcWeights), IpcError> {
    let node = Rc::new(robot_node(run, id)?);
    let radio = linked_radio(&node, run, id, links, link_wait.min(LINK_WAIT))?;
    let actuator = IpcActuator::new(&node, run)?;
    let weights = IpcWeights::new(&node, run)?;
    Ok((radio, actuator, weights))
}

/// Only robot `id`'s radio, linked as `links` says, for a robot whose sensor and actuator
/// are its own (a replay printing its actions, hardware driving motors).
pub fn connect_radio(
    run: &RunName,
    id: RobotId,
    links: Option<&Links>,
) -> Result<IpcRadio, IpcError> {
    let node = Rc::new(robot_node(run, id)?);
    linked_radio(&node, run, id, links, LINK_WAIT)
}

/// Robot `id`'s node on `domain` (its host's iceoryx2 domain). A robot restarted after a
/// death finds the inbox its predecessor left: then, and only then, it removes the domain's
/// dead nodes, whose stale ports hold slots of its services. Every robot scanning every node
/// at start-up would cost N^2 reads of node files over a team's start.
pub fn robot_node(domain: &RunName, id: RobotId) -> Result<Node<Ipc>, IpcError> {
    let node = domain.node(&robot_node_name(id))?;
    if open_existing_gnn_inbox(&node, domain, id)?.is_some() {
        match wire::remove_dead_nodes_of(domain) {
            Ok(removed) => tracing::info!(robot = id, removed, "restarted: dead nodes removed"),
            Err(e) => tracing::warn!(robot = id, "restarted: dead nodes not removed: {e}"),
        }
    }
    Ok(node)
}

/// Robot `id`'s radio on `node`, with the links of `links` opened (waiting at most
/// `link_wait` for the teammates' inboxes).
fn linked_radio(
    node: &Rc<iceoryx2::node::Node<Ipc>>,
    run: &RunName,
    id: RobotId,
    links: Option<&Links>,
    link_wait: Duration,
) -> Result<IpcRadio, IpcError> {
    let mut radio = IpcRadio::new(Rc::clone(node), run, id)?;
    if let Some(links) = links {
        let start = Instant::now();
        let absent = radio.open_links(&links.peers, links.kind, start + link_wait);
        if absent.is_empty() {
            tracing::debug!(robot = id, peers = links.peers.len(), elapsed = ?start.elapsed(), "links open");
        } else {
            tracing::warn!(
                robot = id,
                ?absent,
                "robots absent at start-up: linking when in range"
            );
        }
    }
    Ok(radio)
}
