//! A neighbour message as bytes on zenoh: a small little-endian header and the payload, sized
//! to what the message holds (unlike a shared-memory payload, which has a fixed capacity).
//!
//! Layout: kind `u8` (1 coverage, 2 gnn), run `u64`, step `u64`, sender `u32`, then for
//! coverage a count `u32` and `count` entries of (target `u32`, mask `u8`); for gnn layer
//! `u16`, hop `u16`, degree `u32`, a length `u32` and `length` values `f32`.

use crate::convert::Discarded;
use tracking::observation::validate::PRIMITIVE_BITS;
use tracking::{CoverageMessage, GnnMessage, NeighbourMessage};

const COVERAGE: u8 = 1;
const GNN: u8 = 2;

/// The bytes of `message` in run `run`.
pub fn encode_message(message: &NeighbourMessage, run: u64) -> Vec<u8> {
    let mut out = Vec::with_capacity(64);
    match message {
        NeighbourMessage::Coverage(m) => {
            head(&mut out, COVERAGE, run, m.step, m.sender);
            out.extend((m.targets.len() as u32).to_le_bytes());
            for &(id, mask) in &m.targets {
                out.extend(id.to_le_bytes());
                out.push(mask);
            }
        }
        NeighbourMessage::Gnn(m) => {
            head(&mut out, GNN, run, m.step, m.sender);
            out.extend(m.layer.to_le_bytes());
            out.extend(m.hop.to_le_bytes());
            out.extend(m.degree.to_le_bytes());
            out.extend((m.vector.len() as u32).to_le_bytes());
            for v in &m.vector {
                out.extend(v.to_le_bytes());
            }
        }
    }
    out
}

fn head(out: &mut Vec<u8>, kind: u8, run: u64, step: u64, sender: u32) {
    out.push(kind);
    out.extend(run.to_le_bytes());
    out.extend(step.to_le_bytes());
    out.extend(sender.to_le_bytes());
}

/// Reads a message of run `run`; bytes that do not hold one are [`Discarded::Malformed`], a
/// vector that is not finite is discarded as on shared memory.
pub fn decode_message(bytes: &[u8], run: u64) -> Result<NeighbourMessage, Discarded> {
    let mut r = Reader(bytes);
    let kind = r.u8()?;
    let found_run = r.u64()?;
    if found_run != run {
        return Err(Discarded::ForeignRun {
            expected: run,
            found: found_run,
        });
    }
    let (step, sender) = (r.u64()?, r.u32()?);
    let message = match kind {
        COVERAGE => {
            let count = r.u32()? as usize;
            let mut targets = Vec::with_capacity(count.min(r.0.len() / 5));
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
            let mut vector = Vec::with_capacity(len.min(r.0.len() / 4));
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
    if !r.0.is_empty() {
        return Err(Discarded::Malformed(format!(
            "{} bytes after the message",
            r.0.len()
        )));
    }
    Ok(message)
}

/// Little-endian values off the front of a byte slice.
struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], Discarded> {
        let (head, rest) = self
            .0
            .split_first_chunk::<N>()
            .ok_or_else(|| Discarded::Malformed("the message is cut short".to_owned()))?;
        self.0 = rest;
        Ok(*head)
    }

    fn u8(&mut self) -> Result<u8, Discarded> {
        Ok(self.take::<1>()?[0])
    }

    fn u16(&mut self) -> Result<u16, Discarded> {
        self.take().map(u16::from_le_bytes)
    }

    fn u32(&mut self) -> Result<u32, Discarded> {
        self.take().map(u32::from_le_bytes)
    }

    fn u64(&mut self) -> Result<u64, Discarded> {
        self.take().map(u64::from_le_bytes)
    }

    fn f32(&mut self) -> Result<f32, Discarded> {
        self.take().map(f32::from_le_bytes)
    }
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
