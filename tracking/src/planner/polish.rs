//! Local search from a joint choice: robots in turn take their best primitive with every
//! other robot held, until no robot alone can add a target.
//!
//! Greedy commits robots one at a time, so a robot chosen early may end up sharing its
//! targets with robots chosen after it while another primitive of its own was free. One
//! robot switching never loses coverage here (it switches only for a strictly larger gain),
//! so the search ends, at a joint choice no robot can improve alone: at least greedy's
//! coverage, at most the optimum's. It is the expert `coordinator train --expert polished`
//! imitates.

use super::greedy;
use crate::Primitive;
use crate::coverage::{CoverCounts, CoverageTable};

/// Greedy's choices, then [`polish`]ed.
pub fn polished(table: &CoverageTable) -> Vec<Primitive> {
    let mut actions = greedy(table);
    polish(table, &mut actions);
    actions
}

/// Improves `actions` in place until no robot alone can add a target; returns how many
/// switches it made. Robots are visited in id order, and a robot switches only for a
/// strictly larger gain, to the lowest such primitive of largest gain, so the result is a
/// function of the input.
pub fn polish(table: &CoverageTable, actions: &mut [Primitive]) -> usize {
    debug_assert_eq!(actions.len(), table.robots());
    let mut cover = CoverCounts::new(table.target_bound());
    for (robot, &p) in actions.iter().enumerate() {
        cover.add(table.set(robot, p));
    }
    let mut switches = 0;
    loop {
        let mut switched = false;
        for (robot, action) in actions.iter_mut().enumerate() {
            cover.remove(table.set(robot, *action));
            let held = cover.gain(table.set(robot, *action));
            let mut best = (held, *action);
            for p in Primitive::ALL {
                let gain = cover.gain(table.set(robot, p));
                if gain > best.0 {
                    best = (gain, p);
                }
            }
            if best.1 != *action {
                *action = best.1;
                switched = true;
                switches += 1;
            }
            cover.add(table.set(robot, *action));
        }
        if !switched {
            return switches;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::optimum;

    #[test]
    fn a_robot_greedy_committed_early_moves_to_what_is_left() {
        // Greedy gives robot 0 Stay ({0, 1, 2}), after which robots 1 and 2 add nothing;
        // with them held, robot 0's Up ({0, 3}) adds target 3: one switch, the optimum.
        let empty: &[u32] = &[];
        let table = CoverageTable::from_sets([
            [&[0u32, 1, 2][..], &[0, 3], empty, empty, empty],
            [&[1u32, 2][..], empty, empty, empty, empty],
            [&[0u32, 1][..], empty, empty, empty, empty],
        ]);
        let greedy_choice = greedy(&table);
        assert_eq!(table.objective(&greedy_choice), 3);
        let polished_choice = polished(&table);
        assert_eq!(table.objective(&polished_choice), 4);
        assert_eq!(
            table.objective(&polished_choice),
            table.objective(&optimum(&table))
        );
    }

    #[test]
    fn polishing_a_choice_no_robot_can_improve_changes_nothing() {
        let empty: &[u32] = &[];
        let table = CoverageTable::from_sets([
            [&[0u32][..], &[1], empty, empty, empty],
            [&[2u32][..], empty, empty, empty, empty],
        ]);
        let mut actions = vec![Primitive::Stay, Primitive::Stay];
        assert_eq!(polish(&table, &mut actions), 0);
        assert_eq!(actions, [Primitive::Stay, Primitive::Stay]);
    }
}
