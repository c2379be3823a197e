//! A neighbour message as bytes on zenoh.
//!
//! Layout: kind `u8` (1 coverage, 2 gnn), run `u64`, step `u64`, sender `u32`, then for
//! coverage a count `u32` and `count` entries of (target `u32`, mask `u8`); for gnn layer
//! `u16`, hop `u16`, degree `u32`, a length `u32` and `length` values `f32`.

use super::{Reader, Writer};
use crate::convert::Discarded;
use tracking::observation::validate::PRIMITIVE_BITS;
use tracking::{CoverageMessage, GnnMessage, NeighbourMessage};

const COVERAGE: u8 = 1;
const GNN: u8 = 2;

/// The bytes of `message` in run `run`.
pub fn encode_message(message: &NeighbourMessage, run: u64) -> Vec<u8> {
    let mut w = Writer::default();
    match message {
        NeighbourMessage::Coverage(m) => {
            w.u8(COVERAGE).u64(run).u64(m.step).u32(m.sender);
            w.u32(m.targets.len() as u32);
            for &(id, mask) in &m.targets {
                w.u32(id).u8(mask);
            }
        }
        NeighbourMessage::Gnn(m) => {
            w.u8(GNN).u64(run).u64(m.step).u32(m.sender);
            w.u16(m.layer).u16(m.hop).u32(m.degree);
            w.u32(m.vector.len() as u32);
            for &v in &m.vector {
                w.f32(v);
            }
        }
    }
    w.0
}

/// Reads a message of run `run`; bytes that do not hold one are [`Discarded::Malformed`], a
/// vector that is not finite is discarded as on shared memory.
pub fn decode_message(bytes: &[u8], run: u64) -> Result<NeighbourMessage, Discarded> {
    let mut r = Reader(bytes);
    let kind = r.u8()?;
    r.run(run)?;
    let (step, sender) = (r.u64()?, r.u32()?);
    let message = match kind {
        COVERAGE => {
            let count = r.u32()? as usize;
            let mut targets = Vec::with_capacity(r.capacity(count, 5));
            for _ in 0..count {
                let (id, mask) = (r.u32()?, r.u8()? & PRIMITIVE_BITS);
                if mask != 0 {
                    targets.push((id, mask));
                }
            }
            NeighbourMessage::Coverage(CoverageMessage {
                step,
                sender,
                targets,
            })
        }
        GNN => {
            let (layer, hop, degree) = (r.u16()?, r.u16()?, r.u32()?);
            let len = r.u32()? as usize;
            let mut vector = Vec::with_capacity(r.capacity(len, 4));
            for _ in 0..len {
                vector.push(r.f32()?);
            }
            if vector.iter().any(|v| !v.is_finite()) {
                return Err(Discarded::NonFiniteVector { sender, step });
            }
            NeighbourMessage::Gnn(GnnMessage {
                step,
                layer,
                hop,
                sender,
                degree,
                vector,
            })
        }
        other => {
            return Err(Discarded::Malformed(format!(
                "unknown message kind {other}"
            )));
        }
    };
    r.end()?;
    Ok(message)
}

#[cfg(test)]
mod tests {
    use super::*;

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
        for m in [gnn(), coverage] {
            assert_eq!(decode_message(&encode_message(&m, 9), 9).unwrap(), m);
        }
    }

    #[test]
    fn bad_bytes_are_discarded_never_misread() {
        let bytes = encode_message(&gnn(), 9);
        assert!(matches!(
            decode_message(&bytes, 8),
            Err(Discarded::ForeignRun { .. })
        ));
        for cut in 0..bytes.len() {
            assert!(decode_message(&bytes[..cut], 9).is_err(), "cut at {cut}");
        }
        let mut long = bytes.clone();
        long.push(0);
        assert!(decode_message(&long, 9).is_err());
        let mut nan = bytes;
        let at = nan.len() - 4;
        nan[at..].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(matches!(
            decode_message(&nan, 9),
            Err(Discarded::NonFiniteVector { .. })
        ));
    }
}
