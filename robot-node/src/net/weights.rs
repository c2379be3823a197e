//! Pushed weights from the run's weights key, for a robot on another host than the
//! coordinator's; a robot joining a running team first asks its teammates for the team's
//! bundle ([`super::hand_over`]).

use super::hand_over::ask_team;
use crate::weights::{PushedWeights, WeightsInbox, WeightsInboxError};
use wire::RunName;
use wire::zenoh::{Mailbox, decode_slice, weights_key};

/// Bundles queued at most; only the newest is offered.
const QUEUE: usize = 2;

pub struct ZenohWeights {
    run_id: u64,
    mailbox: Mailbox,
    /// The team's bundle a teammate handed over at start, offered by the first poll.
    joined_on: Option<PushedWeights>,
}

impl ZenohWeights {
    pub(crate) fn new(
        session: &zenoh::Session,
        run: &RunName,
    ) -> Result<ZenohWeights, WeightsInboxError> {
        let mailbox = Mailbox::new(session, &weights_key(run), QUEUE)?;
        let joined_on = ask_team(session, run);
        if let Some(team) = &joined_on {
            tracing::info!(version = team.version, "the team's weights handed over");
        }
        Ok(ZenohWeights {
            run_id: run.id(),
            mailbox,
            joined_on,
        })
    }
}

impl WeightsInbox for ZenohWeights {
    fn poll(&mut self) -> Result<Option<PushedWeights>, WeightsInboxError> {
        let mut arrived = Vec::new();
        self.mailbox.take(&mut arrived);
        let mut newest = self.joined_on.take();
        for bytes in arrived {
            match decode_slice::<PushedWeights>(&bytes.to_bytes(), self.run_id) {
                Ok(pushed) => newest = Some(pushed),
                Err(why) => tracing::warn!("weights ignored: {why}"),
            }
        }
        Ok(newest)
    }
}
