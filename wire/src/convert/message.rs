//! Neighbour messages <-> [`WireCoverage`] and a [`WireGnnHeader`] over its vector.
//!
//! An intent travels as a vector message too, of layer [`Tag::INTENT_LAYER`], its vector the
//! move's four coordinates (from x, y, then to x, y): it needs no inbox of its own, and on
//! the links a GNN team's exchange has opened already.

use super::{Discarded, Message, SliceMessage, same_run};
use crate::payload::{MAX_SENSED_TARGETS, WireCoverage, WireCoverageEntry, WireGnnHeader};
use std::borrow::Cow;
use tracking::observation::Repair;
use tracking::observation::validate::PRIMITIVE_BITS;
use tracking::{Cell, CoverageMessage, GnnMessage, IntentMessage, NeighbourMessage, Tag};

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

/// A GNN exchange's vector is the sample's slice, as long as the network's layer is wide:
/// the wire does not cap it.
impl SliceMessage for GnnMessage {
    type Header = WireGnnHeader;
    type Value = f32;
    const WHAT: &'static str = "a gnn vector";

    fn to_parts(&self, run: u64) -> (WireGnnHeader, Cow<'_, [f32]>) {
        let header = header(run, self.tag(), self.sender, self.degree);
        (header, Cow::Borrowed(&self.vector))
    }

    fn from_parts(header: &WireGnnHeader, vector: &[f32], run: u64) -> Result<Self, Discarded> {
        finite(header, vector, run)?;
        if header.layer == Tag::INTENT_LAYER {
            return Err(Discarded::Malformed(format!(
                "robot {}'s exchange at step {} is on the intents' layer",
                header.sender, header.step
            )));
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
}

/// An intent's vector is its move: from x, y, then to x, y.
impl SliceMessage for IntentMessage {
    type Header = WireGnnHeader;
    type Value = f32;
    const WHAT: &'static str = "an intent";

    fn to_parts(&self, run: u64) -> (WireGnnHeader, Cow<'_, [f32]>) {
        let header = header(run, Tag::intent(self.step), self.sender, 0);
        // Cells are far inside f32's exact integers (2^24).
        let (from, to) = (self.from, self.endpoint);
        let vector = [from.x, from.y, to.x, to.y].map(|v| v as f32);
        (header, Cow::Owned(vector.to_vec()))
    }

    /// A vector that is not two cells is malformed.
    fn from_parts(header: &WireGnnHeader, vector: &[f32], run: u64) -> Result<Self, Discarded> {
        finite(header, vector, run)?;
        let coordinate =
            |v: f32| (v.fract() == 0.0 && v.abs() <= (1 << 24) as f32).then_some(v as i32);
        let cells: Option<Vec<i32>> = vector.iter().map(|&v| coordinate(v)).collect();
        match (header.layer, cells.as_deref()) {
            (Tag::INTENT_LAYER, Some(&[fx, fy, x, y])) => Ok(IntentMessage {
                step: header.step,
                sender: header.sender,
                from: Cell::new(fx, fy),
                endpoint: Cell::new(x, y),
            }),
            _ => Err(Discarded::Malformed(format!(
                "robot {}'s intent at step {} is not two cells on the intents' layer: {vector:?}",
                header.sender, header.step
            ))),
        }
    }
}

/// The header of a vector message of run `run`.
fn header(run: u64, tag: Tag, sender: u32, degree: u32) -> WireGnnHeader {
    WireGnnHeader {
        run,
        step: tag.step,
        layer: tag.layer,
        hop: tag.hop,
        sender,
        degree,
    }
}

/// Checks that a vector of run `run` is finite.
fn finite(header: &WireGnnHeader, vector: &[f32], run: u64) -> Result<(), Discarded> {
    same_run(run, header.run)?;
    if vector.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Discarded::NonFiniteVector {
            sender: header.sender,
            step: header.step,
        })
    }
}

/// Reads what a robot's GNN inbox carries, by the header's layer: a GNN exchange, or an
/// intent.
pub fn decode_vector(
    header: &WireGnnHeader,
    vector: &[f32],
    run: u64,
) -> Result<NeighbourMessage, Discarded> {
    if header.layer == Tag::INTENT_LAYER {
        IntentMessage::from_parts(header, vector, run).map(NeighbourMessage::Intent)
    } else {
        GnnMessage::from_parts(header, vector, run).map(NeighbourMessage::Gnn)
    }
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
        let (header, _) = gnn.to_parts(9);
        let back = decode_vector(&header, &gnn.vector, 9).unwrap();
        assert_eq!(back, NeighbourMessage::Gnn(gnn.clone()));
        assert!(matches!(
            decode_vector(&header, &gnn.vector, 8),
            Err(Discarded::ForeignRun { .. })
        ));
        assert!(matches!(
            decode_vector(&header, &[0.5, f32::NAN], 9),
            Err(Discarded::NonFiniteVector { sender: 4, step: 3 })
        ));
        // However wide the layer: nothing is clipped.
        let wide = GnnMessage {
            vector: (0..1000).map(|v| v as f32).collect(),
            ..gnn
        };
        let (header, _) = wide.to_parts(9);
        let back = decode_vector(&header, &wide.vector, 9).unwrap();
        assert_eq!(back, NeighbourMessage::Gnn(wide));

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

    #[test]
    fn an_intent_travels_as_a_vector_and_one_that_is_not_a_cell_is_discarded() {
        let intent = IntentMessage {
            step: 5,
            sender: 3,
            from: Cell::new(16, 97),
            endpoint: Cell::new(-4, 97),
        };
        let (header, vector) = intent.to_parts(9);
        let back = decode_vector(&header, &vector, 9).unwrap();
        assert_eq!(back, NeighbourMessage::Intent(intent));
        assert!(matches!(
            GnnMessage::from_parts(&header, &vector, 9),
            Err(Discarded::Malformed(_))
        ));
        for bad in [
            &[1.5, 2.0, 3.0, 4.0][..],
            &[1.0, 2.0],
            &[1.0; 5],
            &[1e30, 0.0, 0.0, 0.0],
        ] {
            assert!(
                matches!(decode_vector(&header, bad, 9), Err(Discarded::Malformed(_))),
                "{bad:?}"
            );
        }
    }
}
