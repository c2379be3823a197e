//! A robot whose team spans hosts: zenoh to the robots of other hosts and, when world-sim is
//! on another host, to world-sim too; iceoryx2 (its own host's domain) for the rest.
//!
//! [`connect`] builds a robot's transports from where it lives: on world-sim's host its
//! sensor, actuator and weights inbox are iceoryx2's ([`crate::ipc`]), elsewhere zenoh's
//! ([`ZenohSensor`], [`ZenohActuator`], [`ZenohWeights`]); its radio is always a
//! [`HostRadio`] over both. The sensor is created last: world-sim takes a subscriber on the
//! observations as the sign that the robot is ready. Every robot's weights inbox is wrapped
//! in a [`HandOver`]: once it decides with a pushed bundle it hands it to robots of any host
//! that join later.

mod actuator;
pub mod faults;
mod hand_over;
mod radio;
mod sensor;
mod weights;

pub use actuator::ZenohActuator;
pub use faults::{FaultyLinks, LinkFaultArgs, LinkFaults};
pub use hand_over::HandOver;
pub use radio::ZenohRadio;
pub use sensor::ZenohSensor;
pub use weights::ZenohWeights;

use crate::host_radio::HostRadio;
use crate::ipc::{IpcActuator, IpcError, IpcRadio, IpcSensor, IpcWeights, Links};
use crate::{
    Actuator, ActuatorError, RadioError, Sensor, SensorError, WeightsInbox, WeightsInboxError,
};
use std::rc::Rc;
use std::time::{Duration, Instant};
use tracking::RobotId;
use wire::{Hosts, RunName, SIM_HOST};

/// How long a starting robot waits for its teammates' inboxes to appear.
const LINK_WAIT: Duration = Duration::from_secs(10);

/// Failure to set up a robot's transports.
#[derive(Debug, thiserror::Error)]
pub enum NetError {
    #[error(transparent)]
    Wire(#[from] wire::WireError),
    #[error(transparent)]
    Ipc(#[from] IpcError),
    #[error(transparent)]
    Radio(#[from] RadioError),
    #[error(transparent)]
    Sensor(#[from] SensorError),
    #[error(transparent)]
    Actuator(#[from] ActuatorError),
    #[error(transparent)]
    Weights(#[from] WeightsInboxError),
}

/// A robot's endpoints in a team spread over hosts.
pub struct HostedRobot {
    pub sensor: Box<dyn Sensor>,
    pub radio: HostRadio,
    pub actuator: Box<dyn Actuator>,
    pub weights: Box<dyn WeightsInbox>,
}

/// Where and how robot `id` joins a team spread over hosts.
pub struct Placement {
    pub hosts: Hosts,
    /// Faults on the links to other hosts, drawn from `seed`.
    pub faults: LinkFaults,
    pub seed: u64,
}

/// Robot `id`'s radio: its host's iceoryx2 domain to the robots there, zenoh to the others,
/// faults injected between hosts if asked, and the links of `links` opened. Returns the
/// robot's iceoryx2 node and domain too, for its other ports.
fn host_radio(
    run: &RunName,
    id: RobotId,
    placement: Placement,
    session: &zenoh::Session,
    links: Option<&Links>,
    link_wait: Duration,
) -> Result<(Rc<iceoryx2::node::Node<wire::Ipc>>, RunName, HostRadio), NetError> {
    let hosts = placement.hosts;
    let domain = hosts.domain_of(run, id);
    let node = Rc::new(crate::ipc::robot_node(&domain, id)?);
    let local = IpcRadio::new(Rc::clone(&node), &domain, id)?;
    let mut remote = ZenohRadio::new(session.clone(), run, id)?;
    if !placement.faults.is_none() {
        tracing::info!(robot = id, faults = ?placement.faults, "faults injected between hosts");
        remote = remote.with_faults(FaultyLinks::new(
            placement.faults,
            hosts,
            id,
            placement.seed,
        ));
    }
    let mut radio = HostRadio::new(id, hosts, local, remote);
    if let Some(links) = links {
        let deadline = Instant::now() + LINK_WAIT.min(link_wait);
        let (same, other): (Vec<RobotId>, Vec<RobotId>) =
            links.peers.iter().partition(|&&j| hosts.same_host(id, j));
        let mut absent = radio.local().open_links(&same, links.kind, deadline);
        absent.extend(radio.remote().open_links(&other, deadline));
        if !absent.is_empty() {
            tracing::warn!(
                robot = id,
                ?absent,
                "robots absent at start-up: linking when in range"
            );
        }
    }
    Ok((node, domain, radio))
}

/// A robot's ports to the team beside its radio and sensor: its actuator to whoever records
/// the run's actions (world-sim, the launcher), and its inbox of pushed weights.
pub struct TeamPorts {
    pub actuator: Box<dyn Actuator>,
    pub weights: Box<dyn WeightsInbox>,
}

/// Robot `id`'s [`TeamPorts`]: over iceoryx2 on world-sim's host, over zenoh from the others.
fn team_ports(
    node: &iceoryx2::node::Node<wire::Ipc>,
    domain: &RunName,
    hosts: Hosts,
    session: zenoh::Session,
    run: &RunName,
    id: RobotId,
) -> Result<TeamPorts, NetError> {
    if hosts.host_of(id) == SIM_HOST {
        let weights = IpcWeights::new(node, domain)?;
        return Ok(TeamPorts {
            actuator: Box::new(IpcActuator::new(node, domain)?),
            weights: Box::new(HandOver::new(Box::new(weights), session, run, id)),
        });
    }
    let weights = ZenohWeights::new(&session, run)?;
    Ok(TeamPorts {
        actuator: Box::new(ZenohActuator::new(&session, run)?),
        weights: Box::new(HandOver::new(Box::new(weights), session, run, id)),
    })
}

/// Robot `id` of a team spread over `placement`'s hosts, served by world-sim: its sensor
/// over iceoryx2 on world-sim's host, over zenoh from the others.
pub fn connect(
    run: &RunName,
    id: RobotId,
    placement: Placement,
    session: zenoh::Session,
    links: Option<&Links>,
    startup_grace: Duration,
) -> Result<HostedRobot, NetError> {
    let hosts = placement.hosts;
    let (node, domain, radio) = host_radio(run, id, placement, &session, links, startup_grace)?;
    let TeamPorts { actuator, weights } =
        team_ports(&node, &domain, hosts, session.clone(), run, id)?;
    let sensor: Box<dyn Sensor> = match hosts.host_of(id) == SIM_HOST {
        true => Box::new(IpcSensor::new(
            Rc::clone(&node),
            &domain,
            id,
            startup_grace,
        )?),
        false => Box::new(ZenohSensor::new(node, session, run, id, startup_grace)?),
    };
    Ok(HostedRobot {
        sensor,
        radio,
        actuator,
        weights,
    })
}

/// Robot `id` of a team spread over hosts whose readings are not world-sim's (ROS 2 topics on
/// the team clock): its radio, its actuator to whoever records the run, and its weights
/// inbox. It waits at most `link_wait` for its teammates (the time left before step 0).
pub fn connect_without_world(
    run: &RunName,
    id: RobotId,
    placement: Placement,
    session: zenoh::Session,
    links: Option<&Links>,
    link_wait: Duration,
) -> Result<(HostRadio, TeamPorts), NetError> {
    let hosts = placement.hosts;
    let (node, domain, radio) = host_radio(run, id, placement, &session, links, link_wait)?;
    Ok((radio, team_ports(&node, &domain, hosts, session, run, id)?))
}
