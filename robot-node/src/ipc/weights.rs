//! Pushed weights from the run's weights service.

use super::{IpcError, port_error};
use crate::weights::{PushedWeights, WeightsInbox, WeightsInboxError};
use iceoryx2::port::subscriber::Subscriber;
use wire::{Ipc, RunName, WireWeightsHeader, decode_weights, open_weights};

/// Robot's subscription to the run's weights bundles.
pub struct IpcWeights {
    run_id: u64,
    subscriber: Subscriber<Ipc, [u8], WireWeightsHeader>,
}

impl IpcWeights {
    pub(crate) fn new(
        node: &iceoryx2::node::Node<Ipc>,
        run: &RunName,
    ) -> Result<IpcWeights, IpcError> {
        let subscriber = open_weights(node, run)?
            .subscriber_builder()
            .create()
            .map_err(|e| port_error("subscribe to weights", e))?;
        Ok(IpcWeights {
            run_id: run.id(),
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
            match decode_weights(sample.user_header(), sample.payload(), self.run_id) {
                Ok(pushed) => newest = Some(pushed),
                Err(why) => tracing::warn!("weights sample ignored: {why}"),
            }
        }
        Ok(newest)
    }
}
