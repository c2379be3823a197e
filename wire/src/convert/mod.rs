//! Between the domain types of `tracking` and their payloads: the one place where each kind
//! of message is encoded and decoded, for both transports (zenoh carries a payload's fields,
//! `crate::fields`, so what is decided here about a field holds on both).
//!
//! A payload is fixed-size ([`Message`]) but for a GNN vector, an intent and a weights
//! bundle, each a header over a slice as long as the message ([`SliceMessage`]); so encoding
//! detections or a coverage message may clip (the nearest entries are kept, and the
//! clipping is reported). Decoding trusts nothing: counts are clipped to the capacity, a
//! payload of another run is [`Discarded`], and so is a neighbour vector that is not finite.
//! What is about the observation itself (non-finite offsets, bad masks, step order) is
//! checked by the robot for every sensor alike (`tracking::observation::validate`).
//!
//! The one rule for a bad field: a field whose value names nothing (an action's primitive
//! index, a control's kind) makes the payload [`Discarded::Malformed`]; the receiver drops it
//! with a warning, as if it had not arrived (world-sim then counts the robot's action as
//! missing). Counts beyond the capacity are clipped, saying so.

mod action;
mod control;
mod detections;
mod message;
mod weights;

pub use crate::discarded::Discarded;
pub use detections::detections_payload;
pub use message::decode_vector;

use crate::fields::Fields;
use iceoryx2::prelude::ZeroCopySend;
use std::borrow::Cow;
use std::fmt::Debug;
use tracking::observation::Repair;

/// A message with a fixed-size payload: its domain type, bound to the payload that carries
/// it on iceoryx2 and whose fields are its bytes on zenoh, and to its topic
/// ([`crate::Topic`]). The conversions both ways exist once, here.
pub trait Message: Sized {
    /// The payload of this message.
    type Payload: Fields + Default + Copy + Debug + ZeroCopySend + 'static;

    /// Writes `self` into `out` as a payload of run `run`; what had to be clipped to fit the
    /// payload's capacity (the nearest entries are kept).
    fn to_payload(&self, run: u64, out: &mut Self::Payload) -> Vec<Repair>;

    /// Reads a payload of run `run`: another run's, or one with a field that names nothing,
    /// is [`Discarded`]; counts are clipped to the capacity with a warning.
    fn from_payload(payload: &Self::Payload, run: u64) -> Result<Self, Discarded>;

    /// The payload of `self` in run `run`, for a message whose payload is small enough to
    /// build on the stack.
    fn payload(&self, run: u64) -> Self::Payload {
        let mut out = Self::Payload::default();
        self.to_payload(run, &mut out);
        out
    }
}

/// A message whose payload is a header over as many values as the message holds (a GNN
/// vector, a weights bundle): on iceoryx2 the sample's user header and its slice, on zenoh
/// the header's fields, the values' count and the values (`crate::zenoh::encode_slice`).
/// The conversions both ways exist once, here.
pub trait SliceMessage: Sized {
    /// The fixed-size part.
    type Header: Fields + Default + Copy + Debug + ZeroCopySend + 'static;
    /// One value of the slice.
    type Value: Fields + Default + Copy + Debug + ZeroCopySend + 'static;
    /// What the message is, for error messages ("a gnn vector").
    const WHAT: &'static str;

    /// The header of `self` in run `run`, and the values under it.
    fn to_parts(&self, run: u64) -> (Self::Header, Cow<'_, [Self::Value]>);

    /// Reads a header of run `run` and the values under it: another run's, or one whose
    /// values are not what the header says, is [`Discarded`].
    fn from_parts(
        header: &Self::Header,
        values: &[Self::Value],
        run: u64,
    ) -> Result<Self, Discarded>;
}

/// Checks that a payload stamped `found` belongs to run `expected`.
fn same_run(expected: u64, found: u64) -> Result<(), Discarded> {
    if expected == found {
        Ok(())
    } else {
        Err(Discarded::ForeignRun { expected, found })
    }
}
