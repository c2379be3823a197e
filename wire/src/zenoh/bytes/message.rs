//! A neighbour message as bytes on zenoh: a kind `u8` (1 coverage, 2 vector), then the fields
//! of its payload ([`WireCoverage`](crate::WireCoverage), or
//! [`WireGnnHeader`](crate::WireGnnHeader) followed by a length `u32` and that many `f32`:
//! a GNN exchange or an intent, as on shared memory).

use super::{decode, encode, put_slice, read_parts, written};
use crate::convert::{Discarded, SliceMessage, decode_vector};
use crate::payload::WireGnnHeader;
use tracking::observation::Repair;
use tracking::{CoverageMessage, NeighbourMessage};

const COVERAGE: u8 = 1;
const VECTOR: u8 = 2;

/// The bytes of `message` in run `run`, and what had to be clipped to fit its payload.
pub fn encode_message(message: &NeighbourMessage, run: u64) -> (Vec<u8>, Vec<Repair>) {
    match message {
        NeighbourMessage::Coverage(m) => {
            let (bytes, repairs) = encode(m, run);
            ([&[COVERAGE][..], &bytes].concat(), repairs)
        }
        NeighbourMessage::Gnn(m) => (vector_bytes(m, run), Vec::new()),
        NeighbourMessage::Intent(m) => (vector_bytes(m, run), Vec::new()),
    }
}

/// The kind, then the vector message's bytes.
fn vector_bytes(m: &impl SliceMessage, run: u64) -> Vec<u8> {
    let mut w = written(&VECTOR);
    put_slice(m, run, &mut w);
    w.0
}

/// Reads a message of run `run`; bytes that do not hold one are [`Discarded::Malformed`], a
/// vector that is not finite is discarded as on shared memory.
pub fn decode_message(bytes: &[u8], run: u64) -> Result<NeighbourMessage, Discarded> {
    let (&kind, rest) = bytes
        .split_first()
        .ok_or_else(|| Discarded::Malformed("an empty message".to_owned()))?;
    match kind {
        COVERAGE => decode::<CoverageMessage>(rest, run).map(NeighbourMessage::Coverage),
        VECTOR => {
            let (header, vector) = read_parts::<WireGnnHeader, f32>(rest)?;
            decode_vector(&header, &vector, run)
        }
        other => Err(Discarded::Malformed(format!(
            "unknown message kind {other}"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::never_misread;
    use super::*;
    use tracking::GnnMessage;

    fn gnn() -> NeighbourMessage {
        NeighbourMessage::Gnn(GnnMessage {
            step: 7,
            layer: 1,
            hop: 1,
            sender: 3,
            degree: 2,
            vector: vec![0.25, -1.5, 3.0],
        })
    }

    #[test]
    fn messages_round_trip() {
        let coverage = NeighbourMessage::Coverage(CoverageMessage {
            step: 2,
            sender: 5,
            targets: vec![(10, 0x03), (11, 0x10)],
        });
        let intent = NeighbourMessage::Intent(tracking::IntentMessage {
            step: 2,
            sender: 5,
            from: tracking::Cell::new(30, 51),
            endpoint: tracking::Cell::new(30, 71),
        });
        for m in [gnn(), coverage, intent] {
            assert_eq!(decode_message(&encode_message(&m, 9).0, 9).unwrap(), m);
        }
    }

    #[test]
    fn bad_bytes_are_discarded_never_misread() {
        let (bytes, _) = encode_message(&gnn(), 9);
        assert!(matches!(
            decode_message(&bytes, 8),
            Err(Discarded::ForeignRun { .. })
        ));
        never_misread(&bytes, |b| decode_message(b, 9));
        let mut nan = bytes;
        let at = nan.len() - 4;
        nan[at..].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(matches!(
            decode_message(&nan, 9),
            Err(Discarded::NonFiniteVector { .. })
        ));
    }
}
