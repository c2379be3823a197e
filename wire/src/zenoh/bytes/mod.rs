//! The bytes on zenoh: a message's payload, field by field as its one field list says
//! (`crate::fields`), sized to what it holds (a capped list sends only its entries), then
//! for a slice message its values. Every message starts with the run's id, so one that
//! crossed runs is recognised, and is read into its payload and converted as on shared
//! memory (`crate::convert`): the same rules hold on both transports. Bytes that do not hold
//! a message are [`Discarded`], never misread.

mod message;

pub use message::{decode_message, encode_message};

use crate::convert::{Discarded, Message, SliceMessage};
use crate::fields::{Fields, Reader, Writer, from_bytes, to_bytes};
use tracking::observation::Repair;

/// The bytes of `m` in run `run`, and what had to be clipped to fit its payload.
pub fn encode<M: Message>(m: &M, run: u64) -> (Vec<u8>, Vec<Repair>) {
    let mut payload = Box::<M::Payload>::default();
    let repairs = m.to_payload(run, &mut payload);
    (payload_bytes(&*payload), repairs)
}

/// The bytes of a payload already written (e.g. with [`crate::detections_payload`]).
pub fn payload_bytes(payload: &impl Fields) -> Vec<u8> {
    to_bytes(payload)
}

/// Reads a message of run `run`.
pub fn decode<M: Message>(bytes: &[u8], run: u64) -> Result<M, Discarded> {
    let mut payload = Box::<M::Payload>::default();
    let rest = from_bytes(bytes, &mut *payload)?;
    ended(rest)?;
    M::from_payload(&payload, run)
}

/// The bytes of `m` in run `run`: its header's fields, the values' count, the values.
pub fn encode_slice<M: SliceMessage>(m: &M, run: u64) -> Vec<u8> {
    let mut w = Writer::default();
    put_slice(m, run, &mut w);
    w.0
}

/// Appends the bytes of `m` in run `run` to `w`.
fn put_slice<M: SliceMessage>(m: &M, run: u64, w: &mut Writer) {
    let (header, values) = m.to_parts(run);
    header.put(w);
    put_values(&values, w);
}

/// Reads a message of run `run`.
pub fn decode_slice<M: SliceMessage>(bytes: &[u8], run: u64) -> Result<M, Discarded> {
    let (header, values) = read_parts::<M::Header, M::Value>(bytes)?;
    M::from_parts(&header, &values, run)
}

/// The count, then the values; a slice has at most `u32::MAX` values (a weights push is
/// refused before that, `coordinator::push`).
fn put_values<V: Fields>(values: &[V], w: &mut Writer) {
    (values.len() as u32).put(w);
    for v in values {
        v.put(w);
    }
}

/// A slice message's header and values, and nothing after them.
fn read_parts<H: Fields + Default, V: Fields + Default>(
    bytes: &[u8],
) -> Result<(H, Vec<V>), Discarded> {
    let mut header = H::default();
    let mut r = Reader(from_bytes(bytes, &mut header)?);
    let mut len = 0u32;
    u32::get(&mut r, &mut len)?;
    // No more room than the bytes can hold: a corrupt count allocates nothing.
    let room = r.0.len() / std::mem::size_of::<V>().max(1);
    let mut values = Vec::with_capacity((len as usize).min(room));
    for _ in 0..len {
        let mut v = V::default();
        V::get(&mut r, &mut v)?;
        values.push(v);
    }
    ended(r.0)?;
    Ok((header, values))
}

/// Checks that nothing follows a message.
fn ended(rest: &[u8]) -> Result<(), Discarded> {
    crate::fields::Reader(rest).end()
}

/// A buffer with the fields of `head` written, for a message that appends more.
fn written(head: &impl Fields) -> Writer {
    let mut w = Writer::default();
    head.put(&mut w);
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;
    use std::time::Duration;
    use tracking::rollout::PushedWeights;
    use tracking::{
        ActionReport, Control, DetectedTarget, Detections, MessagesSent, Primitive, Reading,
        SensedRobot,
    };

    fn reading() -> Reading {
        Reading {
            detections: Detections {
                step: 4,
                robot: 2,
                pose: Vector2::new(40.25, 3.0),
                robots: vec![SensedRobot {
                    id: 7,
                    offset: Vector2::new(1.5, -2.0),
                }],
                targets: vec![DetectedTarget {
                    id: 30,
                    offset: Vector2::new(0.5, 0.25),
                }],
            },
            weights_version: 3,
            acquired_step: None,
        }
    }

    /// Every cut of `bytes`, and `bytes` with one byte too many, is discarded.
    pub(super) fn never_misread<T: std::fmt::Debug>(
        bytes: &[u8],
        decode: impl Fn(&[u8]) -> Result<T, Discarded>,
    ) {
        for cut in 0..bytes.len() {
            assert!(decode(&bytes[..cut]).is_err(), "cut at {cut}");
        }
        let mut long = bytes.to_vec();
        long.push(0);
        assert!(decode(&long).is_err());
    }

    #[test]
    fn readings_round_trip_sized_to_what_they_hold() {
        let (bytes, repairs) = encode(&reading(), 9);
        assert!(repairs.is_empty());
        // run, step, robot, version, pose, and two lists of one entry each.
        assert_eq!(bytes.len(), 8 + 8 + 4 + 4 + 8 + 2 * (4 + 12));
        assert_eq!(decode::<Reading>(&bytes, 9).unwrap(), reading());
        assert!(matches!(
            decode::<Reading>(&bytes, 8),
            Err(Discarded::ForeignRun { .. })
        ));
        never_misread(&bytes, |b| decode::<Reading>(b, 9));
    }

    fn action() -> ActionReport {
        ActionReport {
            decision: Duration::from_nanos(1500),
            compute: Duration::from_nanos(700),
            wait: Duration::from_nanos(600),
            weights_version: 2,
            staged_version: 3,
            rejected_version: 1,
            neighbours: 4,
            missed: 1,
            first_contacts_missed: 2,
            sent: MessagesSent {
                local: 5,
                network: 6,
                network_dropped: 2,
                network_bytes: 900,
            },
            ..ActionReport::of(5, 6, Primitive::Left)
        }
    }

    #[test]
    fn actions_round_trip_and_bad_bytes_are_discarded() {
        let (bytes, _) = encode(&action(), 11);
        assert_eq!(decode::<ActionReport>(&bytes, 11).unwrap(), action());
        assert!(decode::<ActionReport>(&bytes, 12).is_err());
        never_misread(&bytes, |b| decode::<ActionReport>(b, 11));
    }

    /// The one rule for a bad field, over iceoryx2: an action whose primitive index names no
    /// primitive is malformed.
    #[test]
    fn a_bad_primitive_is_malformed_over_iceoryx2() {
        let mut payload = action().payload(11);
        payload.primitive = 200;
        assert!(matches!(
            ActionReport::from_payload(&payload, 11),
            Err(Discarded::Malformed(_))
        ));
    }

    /// The same rule over zenoh, whose bytes are the payload's fields.
    #[test]
    fn a_bad_primitive_is_malformed_over_zenoh() {
        let (mut bytes, _) = encode(&action(), 11);
        // After the run (8), the step (8) and the robot (4).
        assert_eq!(bytes[20], Primitive::Left as u8);
        bytes[20] = 200;
        assert!(matches!(
            decode::<ActionReport>(&bytes, 11),
            Err(Discarded::Malformed(_))
        ));
    }

    #[test]
    fn control_and_weights_round_trip() {
        let stop = Control::Stop { last_step: 41 };
        let (bytes, _) = encode(&stop, 5);
        assert_eq!(decode::<Control>(&bytes, 5), Ok(stop));
        assert!(decode::<Control>(&bytes, 6).is_err());
        never_misread(&bytes, |b| decode::<Control>(b, 5));
        let plain = PushedWeights {
            version: 3,
            bytes: vec![1, 2, 3],
            signature: None,
            switch_at: None,
        };
        let bytes = encode_slice(&plain, 5);
        assert_eq!(decode_slice::<PushedWeights>(&bytes, 5).unwrap(), plain);
        assert!(decode_slice::<PushedWeights>(&bytes, 6).is_err());
        never_misread(&bytes, |b| decode_slice::<PushedWeights>(b, 5));
        let scheduled = PushedWeights {
            version: 4,
            bytes: vec![1],
            signature: Some([9; 64]),
            switch_at: Some(77),
        };
        let bytes = encode_slice(&scheduled, 5);
        assert_eq!(decode_slice::<PushedWeights>(&bytes, 5).unwrap(), scheduled);
        assert!(decode_slice::<PushedWeights>(&bytes[..40], 5).is_err());
    }
}
