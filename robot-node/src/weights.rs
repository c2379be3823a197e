//! Where pushed weights come from: a coordinator publishes a bundle to the run, every robot
//! receives the same bytes, validates them and holds them until the team switches.

pub use tracking::rollout::PushedWeights;

/// A weights source that can no longer deliver.
#[derive(Debug, thiserror::Error)]
#[error("weights transport: {0}")]
pub struct WeightsInboxError(pub String);

/// A robot's inbox of pushed weights, polled once per step off the decision's critical path.
pub trait WeightsInbox {
    /// The newest bundle pushed since the last poll, if any (never blocks).
    fn poll(&mut self) -> Result<Option<PushedWeights>, WeightsInboxError>;
}
