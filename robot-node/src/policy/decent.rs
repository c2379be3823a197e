//! The decentralized greedy: a sequential greedy over the 1-hop neighbourhood.
//!
//! Each robot sends its coverage sets to its neighbours, receives theirs, and runs the
//! planner's sequential greedy over the neighbours in ascending id order, itself last. With
//! every neighbour heard this is exactly [`tracking::planner::decent_choice`]; a neighbour
//! silent past the deadline is left out, as if out of range.

use super::{Decision, Policy, PolicyError, neighbours};
use crate::neighbourhood::Neighbourhood;
use tracking::observation::sets_of_masks;
use tracking::planner::neighbourhood_choice;
use tracking::{
    CoverageMessage, CoverageTable, MessageKind, NeighbourMessage, Observation, RobotConfig,
};

/// Decent-gre over the neighbours within the robot's `r_c`.
#[derive(Clone, Copy, Debug)]
pub struct Decent {
    pub robot: RobotConfig,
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
        let near = neighbours(obs, self.robot.communication_range);
        let own = CoverageMessage {
            step: obs.step,
            sender: obs.robot,
            targets: obs.targets.iter().map(|t| (t.id, t.primitives)).collect(),
        };
        // Heard in ascending sender order; the robot itself comes last.
        let heard = hood.exchange(&near, NeighbourMessage::Coverage(own))?;
        let mut sets: Vec<_> = heard
            .iter()
            .filter_map(|m| match m {
                NeighbourMessage::Coverage(c) => Some(sets_of_masks(c.targets.iter().copied())),
                _ => None,
            })
            .collect();
        sets.push(obs.coverage_sets());
        let me = sets.len() - 1;
        let table = CoverageTable::from_sets(sets);
        let order: Vec<usize> = (0..me).collect();
        Ok(Decision::of(neighbourhood_choice(&table, &order, me)))
    }
}
