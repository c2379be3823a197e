//! Actions to world-sim: one sample on the run's action service, then a wake-up.

use super::{IpcError, port_error};
use crate::actuator::{Actuator, ActuatorError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use tracking::ActionReport;
use wire::{Ipc, Message, RunName, Topic, Wake, WireAction, iceoryx, open_topic, open_wake};

pub struct IpcActuator {
    run_id: u64,
    publisher: Publisher<Ipc, WireAction, ()>,
    wake: Notifier<Ipc>,
}

impl IpcActuator {
    pub(crate) fn new(
        node: &iceoryx2::node::Node<Ipc>,
        run: &RunName,
    ) -> Result<IpcActuator, IpcError> {
        let service = open_topic(node, run, Topic::ACTION)?;
        let publisher = service
            .publisher_builder()
            .create()
            .map_err(|e| port_error("create the action publisher", e))?;
        let wake = open_wake(node, run, Wake::Sim)?
            .notifier_builder()
            .create()
            .map_err(|e| port_error("create the world-sim notifier", e))?;
        Ok(IpcActuator {
            run_id: run.id(),
            publisher,
            wake,
        })
    }
}

impl Actuator for IpcActuator {
    fn act(&mut self, r: &ActionReport) -> Result<(), ActuatorError> {
        self.publisher
            .send_copy(r.payload(self.run_id))
            .map_err(|e| iceoryx("send the action", e))?;
        self.wake
            .notify()
            .map_err(|e| iceoryx("wake world-sim", e))?;
        Ok(())
    }
}
