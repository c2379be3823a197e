//! Where pushed weights come from: a coordinator publishes a bundle to the run, every robot
//! receives the same bytes, validates them and holds them until the team switches.

pub use tracking::rollout::PushedWeights;

/// A weights source that can no longer deliver.
#[derive(Debug, thiserror::Error)]
#[error("weights transport: {0}")]
pub struct WeightsInboxError(#[from] pub wire::WireError);

/// A robot's inbox of pushed weights, polled once per step off the decision's critical path.
pub trait WeightsInbox {
    /// The newest bundle pushed since the last poll, if any (never blocks).
    fn poll(&mut self) -> Result<Option<PushedWeights>, WeightsInboxError>;

    /// [`Self::poll`] before the robot's first decision: an inbox whose team holds a bundle
    /// for late joiners waits a moment for it to arrive (a robot respawned in the middle of
    /// a step would otherwise decide that step with the weights it started with).
    fn poll_joining(&mut self) -> Result<Option<PushedWeights>, WeightsInboxError> {
        self.poll()
    }

    /// The bundle the robot now decides with, after the team switched to it: an inbox that
    /// hands the team's bundle over to robots joining late keeps it (see
    /// [`crate::net::HandOver`]); others ignore it.
    fn adopted(&mut self, _team: &PushedWeights) {}
}

/// Two inboxes polled as one, the first before the second: a replayed log's pushes and the
/// live ones of a coordinator.
pub struct BothInboxes<A, B>(pub A, pub B);

impl<A: WeightsInbox, B: WeightsInbox> WeightsInbox for BothInboxes<A, B> {
    fn poll(&mut self) -> Result<Option<PushedWeights>, WeightsInboxError> {
        match self.0.poll()? {
            Some(pushed) => Ok(Some(pushed)),
            None => self.1.poll(),
        }
    }

    fn poll_joining(&mut self) -> Result<Option<PushedWeights>, WeightsInboxError> {
        match self.0.poll_joining()? {
            Some(pushed) => Ok(Some(pushed)),
            None => self.1.poll_joining(),
        }
    }

    fn adopted(&mut self, team: &PushedWeights) {
        self.0.adopted(team);
        self.1.adopted(team);
    }
}
