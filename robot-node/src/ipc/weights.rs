//! Pushed weights from the run's weights service.

use super::{IpcError, port_error};
use crate::weights::{PushedWeights, WeightsInbox, WeightsInboxError};
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::PortFactory;
use std::time::{Duration, Instant};
use wire::{Ipc, RunName, SliceMessage, WeightsService, WireWeightsHeader, open_weights};

/// How long a joining robot waits for a bundle that a publisher holds: the holder (world-sim
/// or the launcher) connects new subscribers, and so hands them its bundle, every few
/// milliseconds while it waits for actions.
const JOINING_WAIT: Duration = Duration::from_millis(30);

/// Robot's subscription to the run's weights bundles.
pub struct IpcWeights {
    run_id: u64,
    service: WeightsService,
    subscriber: Subscriber<Ipc, [u8], WireWeightsHeader>,
}

impl IpcWeights {
    pub(crate) fn new(
        node: &iceoryx2::node::Node<Ipc>,
        run: &RunName,
    ) -> Result<IpcWeights, IpcError> {
        let service = open_weights(node, run)?;
        let subscriber = service
            .subscriber_builder()
            .create()
            .map_err(|e| port_error("subscribe to weights", e))?;
        Ok(IpcWeights {
            run_id: run.id(),
            service,
            subscriber,
        })
    }
}

impl WeightsInbox for IpcWeights {
    fn poll(&mut self) -> Result<Option<PushedWeights>, WeightsInboxError> {
        let mut newest = None;
        while let Some(sample) = self
            .subscriber
            .receive()
            .map_err(|e| wire::iceoryx("receive weights", e))?
        {
            match PushedWeights::from_parts(sample.user_header(), sample.payload(), self.run_id) {
                Ok(pushed) => newest = Some(pushed),
                Err(why) => tracing::warn!("weights sample ignored: {why}"),
            }
        }
        Ok(newest)
    }

    /// Waits up to [`JOINING_WAIT`] while a publisher of the weights exists and nothing has
    /// come from it.
    fn poll_joining(&mut self) -> Result<Option<PushedWeights>, WeightsInboxError> {
        let until = Instant::now() + JOINING_WAIT;
        loop {
            let newest = self.poll()?;
            let held = self.service.dynamic_config().number_of_publishers() > 0;
            if newest.is_some() || !held || Instant::now() >= until {
                return Ok(newest);
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}
