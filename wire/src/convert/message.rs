//! Neighbour messages <-> [`WireCoverage`] and [`WireGnnMessage`].

use super::{Discarded, same_run};
use crate::payload::{
    MAX_SENSED_TARGETS, MAX_VECTOR, WireCoverage, WireCoverageEntry, WireGnnMessage,
};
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

/// Writes `m` into `out`; whether its vector had to be clipped to the payload's capacity.
pub fn encode_gnn(m: &GnnMessage, run: u64, out: &mut WireGnnMessage) -> bool {
    let len = m.vector.len().min(MAX_VECTOR);
    out.run = run;
    out.step = m.step;
    out.layer = m.layer;
    out.hop = m.hop;
    out.sender = m.sender;
    out.degree = m.degree;
    out.len = len as u32;
    out.vector[..len].copy_from_slice(&m.vector[..len]);
    m.vector.len() > MAX_VECTOR
}

/// Reads a GNN message of run `run`; a vector with a non-finite value is discarded.
pub fn decode_gnn(wire: &WireGnnMessage, run: u64) -> Result<GnnMessage, Discarded> {
    same_run(run, wire.run)?;
    let len = (wire.len as usize).min(MAX_VECTOR);
    let vector = &wire.vector[..len];
    if vector.iter().any(|v| !v.is_finite()) {
        return Err(Discarded::NonFiniteVector {
            sender: wire.sender,
            step: wire.step,
        });
    }
    Ok(GnnMessage {
        step: wire.step,
        layer: wire.layer,
        hop: wire.hop,
        sender: wire.sender,
        degree: wire.degree,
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
        let mut wire = WireGnnMessage::empty();
        assert!(!encode_gnn(&gnn, 9, &mut wire));
        assert_eq!(decode_gnn(&wire, 9).unwrap(), gnn);
        assert!(matches!(
            decode_gnn(&wire, 8),
            Err(Discarded::ForeignRun { .. })
        ));
        wire.vector[1] = f32::NAN;
        assert!(matches!(
            decode_gnn(&wire, 9),
            Err(Discarded::NonFiniteVector { sender: 4, step: 3 })
        ));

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
