//! Neighbour messages <-> [`WireCoverage`] and a [`WireGnnHeader`] over its vector.

use super::{Discarded, Message, same_run};
use crate::payload::{MAX_SENSED_TARGETS, WireCoverage, WireCoverageEntry, WireGnnHeader};
use tracking::observation::Repair;
use tracking::observation::validate::PRIMITIVE_BITS;
use tracking::{CoverageMessage, GnnMessage};

impl Message for CoverageMessage {
    type Payload = WireCoverage;

    fn to_payload(&self, run: u64, out: &mut WireCoverage) -> Vec<Repair> {
        out.run = run;
        out.step = self.step;
        out.sender = self.sender;
        out.targets.fill(
            self.targets
                .iter()
                .map(|&(id, primitives)| WireCoverageEntry {
                    id,
                    primitives,
                    ..WireCoverageEntry::default()
                }),
        );
        if self.targets.len() <= MAX_SENSED_TARGETS {
            return Vec::new();
        }
        vec![Repair::TooManyTargets {
            found: self.targets.len(),
            capacity: MAX_SENSED_TARGETS,
        }]
    }

    /// Entries whose mask names no primitive are left out.
    fn from_payload(wire: &WireCoverage, run: u64) -> Result<CoverageMessage, Discarded> {
        same_run(run, wire.run)?;
        Ok(CoverageMessage {
            step: wire.step,
            sender: wire.sender,
            targets: wire
                .targets
                .as_slice()
                .iter()
                .map(|e| (e.id, e.primitives & PRIMITIVE_BITS))
                .filter(|&(_, mask)| mask != 0)
                .collect(),
        })
    }
}

/// The header of `m` in run `run`. Its vector travels as the sample's payload, as long as
/// the network's layer is wide: the wire does not cap it.
pub fn encode_gnn(m: &GnnMessage, run: u64) -> WireGnnHeader {
    WireGnnHeader {
        run,
        step: m.step,
        layer: m.layer,
        hop: m.hop,
        sender: m.sender,
        degree: m.degree,
    }
}

/// Reads a GNN message of run `run` from a sample's header and payload; a vector with a
/// non-finite value is discarded.
pub fn decode_gnn(
    header: &WireGnnHeader,
    vector: &[f32],
    run: u64,
) -> Result<GnnMessage, Discarded> {
    same_run(run, header.run)?;
    if vector.iter().any(|v| !v.is_finite()) {
        return Err(Discarded::NonFiniteVector {
            sender: header.sender,
            step: header.step,
        });
    }
    Ok(GnnMessage {
        step: header.step,
        layer: header.layer,
        hop: header.hop,
        sender: header.sender,
        degree: header.degree,
        vector: vector.to_vec(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_round_trip_and_bad_ones_are_cleaned_or_discarded() {
        let gnn = GnnMessage {
            step: 3,
            layer: 1,
            hop: 2,
            sender: 4,
            degree: 2,
            vector: vec![0.5, -1.0, 2.0],
        };
        let header = encode_gnn(&gnn, 9);
        assert_eq!(decode_gnn(&header, &gnn.vector, 9).unwrap(), gnn);
        assert!(matches!(
            decode_gnn(&header, &gnn.vector, 8),
            Err(Discarded::ForeignRun { .. })
        ));
        assert!(matches!(
            decode_gnn(&header, &[0.5, f32::NAN], 9),
            Err(Discarded::NonFiniteVector { sender: 4, step: 3 })
        ));
        // However wide the layer: nothing is clipped.
        let wide = GnnMessage {
            vector: (0..1000).map(|v| v as f32).collect(),
            ..gnn
        };
        let header = encode_gnn(&wide, 9);
        assert_eq!(decode_gnn(&header, &wide.vector, 9).unwrap(), wide);

        let coverage = CoverageMessage {
            step: 1,
            sender: 2,
            targets: vec![(7, 0x03), (8, 0xe0), (9, 0xe1)],
        };
        let mut wire = Box::<WireCoverage>::default();
        assert!(coverage.to_payload(9, &mut wire).is_empty());
        let back = CoverageMessage::from_payload(&wire, 9).unwrap();
        assert_eq!(back.targets, vec![(7, 0x03), (9, 0x01)]);
    }
}
