//! Pushed weights from the run's weights service.

use super::{IpcError, port_error};
use crate::weights::{PushedWeights, WeightsInbox, WeightsInboxError};
use iceoryx2::port::subscriber::Subscriber;
use wire::{Ipc, RunName, WireWeightsHeader, open_weights};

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
            .map_err(|e| WeightsInboxError(format!("{e:?}")))?
        {
            let header = *sample.user_header();
            if header.run != self.run_id {
                tracing::warn!("weights of another run ignored");
                continue;
            }
            let bytes = sample.payload();
            let len = usize::try_from(header.len).unwrap_or(usize::MAX);
            if len != bytes.len() {
                tracing::warn!(
                    version = header.version,
                    stated = header.len,
                    received = bytes.len(),
                    "weights sample with a wrong length ignored"
                );
                continue;
            }
            newest = Some(PushedWeights {
                version: header.version,
                bytes: bytes.to_vec(),
            });
        }
        Ok(newest)
    }
}
