//! Pushed weights from the run's weights key, for a robot on another host than the
//! coordinator's.

use crate::weights::{PushedWeights, WeightsInbox, WeightsInboxError};
use wire::RunName;
use wire::zenoh::{Mailbox, decode_weights, weights_key};

/// Bundles queued at most; only the newest is offered.
const QUEUE: usize = 2;

pub struct ZenohWeights {
    run_id: u64,
    mailbox: Mailbox,
}

impl ZenohWeights {
    pub(crate) fn new(
        session: &zenoh::Session,
        run: &RunName,
    ) -> Result<ZenohWeights, WeightsInboxError> {
        let mailbox = Mailbox::new(session, &weights_key(run), QUEUE)
            .map_err(|e| WeightsInboxError(e.to_string()))?;
        Ok(ZenohWeights {
            run_id: run.id(),
            mailbox,
        })
    }
}

impl WeightsInbox for ZenohWeights {
    fn poll(&mut self) -> Result<Option<PushedWeights>, WeightsInboxError> {
        let mut arrived = Vec::new();
        self.mailbox.take(&mut arrived);
        let mut newest = None;
        for bytes in arrived {
            match decode_weights(&bytes.to_bytes(), self.run_id) {
                Ok(pushed) => newest = Some(pushed),
                Err(why) => tracing::warn!("weights ignored: {why}"),
            }
        }
        Ok(newest)
    }
}
