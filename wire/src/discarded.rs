//! Why a received payload is not used.

use tracking::RobotId;

/// A payload that must not be used.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Discarded {
    #[error("payload of run {found:#x}, this process belongs to run {expected:#x}")]
    ForeignRun { expected: u64, found: u64 },
    #[error("gnn message of robot {sender} at step {step} has a non-finite vector")]
    NonFiniteVector { sender: RobotId, step: u64 },
    #[error("malformed message: {0}")]
    Malformed(String),
    #[error("weights version {version} states {stated} bytes, {received} arrived")]
    WrongLength {
        version: u32,
        stated: u64,
        received: usize,
    },
}
