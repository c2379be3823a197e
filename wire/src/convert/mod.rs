//! Between the domain types of `tracking` and their payloads: the one place where each kind
//! of message is encoded and decoded.
//!
//! A payload is fixed-size but for a GNN vector (a slice as long as the network makes it), so
//! encoding detections or a coverage message may clip (the nearest entries are kept, and the
//! clipping is reported). Decoding trusts nothing: counts are clipped to the capacity, a
//! payload of another run is [`Discarded`], and so is a neighbour vector that is not finite.
//! What is about the observation itself (non-finite offsets, bad masks, step order) is
//! checked by the robot for every sensor alike (`tracking::observation::validate`).

mod action;
mod control;
mod detections;
mod message;
mod weights;

pub use action::{decode_action, encode_action};
pub use control::{decode_control, encode_control};
pub use detections::{DecodedDetections, decode_detections, encode_detections};
pub use message::{decode_coverage, decode_gnn, encode_coverage, encode_gnn};
pub use weights::{decode_weights, encode_weights_header};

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

/// Checks that a payload stamped `found` belongs to run `expected`.
fn same_run(expected: u64, found: u64) -> Result<(), Discarded> {
    if expected == found {
        Ok(())
    } else {
        Err(Discarded::ForeignRun { expected, found })
    }
}
