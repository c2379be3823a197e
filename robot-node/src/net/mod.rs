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

/// Creates robot `id`'s endpoints in run `run` placed by `placement`, joined by `session`,
/// and the radio links of `links`.
pub fn connect(
    run: &RunName,
    id: RobotId,
    placement: Placement,
    session: zenoh::Session,
    links: Option<&Links>,
    startup_grace: Duration,
) -> Result<HostedRobot, NetError> {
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
        let deadline = Instant::now() + LINK_WAIT.min(startup_grace);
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
    if hosts.host_of(id) == SIM_HOST {
        let actuator = IpcActuator::new(&node, &domain)?;
        let weights = IpcWeights::new(&node, &domain)?;
        let sensor = IpcSensor::new(Rc::clone(&node), &domain, id, startup_grace)?;
        return Ok(HostedRobot {
            sensor: Box::new(sensor),
            radio,
            actuator: Box::new(actuator),
            weights: Box::new(HandOver::new(Box::new(weights), session, run, id)),
        });
    }
    let actuator = ZenohActuator::new(&session, run)?;
    let weights = ZenohWeights::new(&session, run)?;
    let weights = HandOver::new(Box::new(weights), session.clone(), run, id);
    let sensor = ZenohSensor::new(node, session, run, id, startup_grace)?;
    Ok(HostedRobot {
        sensor: Box::new(sensor),
        radio,
        actuator: Box::new(actuator),
        weights: Box::new(weights),
    })
}
