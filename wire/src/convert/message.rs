//! Neighbour messages <-> [`WireCoverage`] and a [`WireGnnHeader`] over its vector.

use super::{Discarded, same_run};
use crate::payload::{MAX_SENSED_TARGETS, WireCoverage, WireCoverageEntry, WireGnnHeader};
use tracking::observation::validate::PRIMITIVE_BITS;
use tracking::{CoverageMessage, GnnMessage};

/// Writes `m` into `out`; whether it had to be clipped to the payload's capacity.
pub fn encode_coverage(m: &CoverageMessage, run: u64, out: &mut WireCoverage) -> bool {
    out.run = run;
    out.step = m.step;
    out.sender = m.sender;
    out.count = m.targets.len().min(MAX_SENSED_TARGETS) as u32;
    for (slot, &(id, primitives)) in out.targets.iter_mut().zip(&m.targets) {
        *slot = WireCoverageEntry {
            id,
            primitives,
            _pad: [0; 3],
        };
    }
    m.targets.len() > MAX_SENSED_TARGETS
}

/// Reads a coverage message of run `run`; entries whose mask names no primitive are left out.
pub fn decode_coverage(wire: &WireCoverage, run: u64) -> Result<CoverageMessage, Discarded> {
    same_run(run, wire.run)?;
    let count = (wire.count as usize).min(MAX_SENSED_TARGETS);
    Ok(CoverageMessage {
        step: wire.step,
        sender: wire.sender,
        targets: wire.targets[..count]
            .iter()
            .map(|e| (e.id, e.primitives & PRIMITIVE_BITS))
            .filter(|&(_, mask)| mask != 0)
            .collect(),
    })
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
        let mut wire = WireCoverage::empty();
        assert!(!encode_coverage(&coverage, 9, &mut wire));
        let back = decode_coverage(&wire, 9).unwrap();
        assert_eq!(back.targets, vec![(7, 0x03), (9, 0x01)]);
    }
}
