//! The decentralized greedy: a sequential greedy over the 1-hop neighbourhood.
//!
//! Each robot sends its coverage sets to its neighbours, receives theirs, and runs the
//! planner's sequential greedy over the neighbours in ascending id order, itself last. With
//! every neighbour heard this is exactly [`tracking::planner::decent_choice`]; a neighbour
//! silent past the deadline is left out, as if out of range.

use super::{Decision, Policy, PolicyError, neighbours};
use crate::neighbourhood::Neighbourhood;
use crate::radio::{CoverageMessage, Message, MessageKind};
use tracking::planner::sequential_greedy;
use tracking::{CoverageTable, Observation, Primitive, TargetId};

/// Decent-gre with communication range `range`.
#[derive(Clone, Copy, Debug)]
pub struct Decent {
    pub range: f32,
}

impl Policy for Decent {
    fn message_kind(&self) -> Option<MessageKind> {
        Some(MessageKind::Coverage)
    }

    fn decide(
        &mut self,
        obs: &Observation,
        hood: &mut Neighbourhood,
    ) -> Result<Decision, PolicyError> {
        let near = neighbours(obs, self.range);
        let own = CoverageMessage {
            step: obs.step,
            sender: obs.robot,
            targets: obs.targets.iter().map(|t| (t.id, t.primitives)).collect(),
        };
        let heard = hood.exchange(&near, Message::Coverage(own))?;
        let mut sets: Vec<[Vec<TargetId>; Primitive::COUNT]> = heard
            .iter()
            .filter_map(|m| match m {
                Message::Coverage(c) => Some(sets_of(&c.targets)),
                Message::Gnn(_) => None,
            })
            .collect();
        sets.push(obs.coverage_sets());
        let order: Vec<usize> = (0..sets.len()).collect();
        let table = CoverageTable::from_sets(sets);
        let choice = *sequential_greedy(&table, &order)
            .last()
            .expect("the order holds the robot itself");
        Ok(Decision::of(choice))
    }
}

/// The five coverage sets of `(target, mask)` pairs.
fn sets_of(targets: &[(TargetId, u8)]) -> [Vec<TargetId>; Primitive::COUNT] {
    Primitive::ALL.map(|p| {
        targets
            .iter()
            .filter(|(_, mask)| mask >> p.index() & 1 == 1)
            .map(|&(id, _)| id)
            .collect()
    })
}
