//! Centralized greedy over the partition matroid (one primitive per robot), made lazy.
//!
//! The plain greedy takes, N times, the (robot, primitive) of largest marginal gain among
//! unassigned robots, ties to the lowest robot and then the lowest primitive. Gains only
//! shrink as the union grows (submodularity), so a robot's last computed best gain is an
//! upper bound: keep robots in a heap by `(bound, lowest id first)`, and only recompute the
//! one on top. When the top's bound is fresh it beats every other bound and hence every other
//! true gain, with the same tie order, so the choices equal the plain greedy's exactly.

use super::best_primitive;
use crate::Primitive;
use crate::coverage::{CoverageTable, CoveredTargets};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The greedy choice of every robot (the paper's Centrl-gre, the expert).
pub fn greedy(table: &CoverageTable) -> Vec<Primitive> {
    let n = table.robots();
    let mut covered = CoveredTargets::new(table.target_bound());
    let mut actions = vec![Primitive::Stay; n];
    let mut assigned = 0u32;
    // (gain bound, robot, its best primitive at that bound, assignments made when computed)
    let mut heap: BinaryHeap<(usize, Reverse<u32>, Primitive, u32)> = (0..n)
        .map(|r| {
            let (gain, p) = best_primitive(table, r, &covered);
            (gain, Reverse(r as u32), p, 0)
        })
        .collect();
    while let Some((gain, Reverse(robot), primitive, computed)) = heap.pop() {
        if computed == assigned || gain == 0 {
            // Fresh, or a zero bound that cannot have shrunk: this is the plain choice.
            actions[robot as usize] = primitive;
            covered.insert(table.set(robot as usize, primitive));
            assigned += 1;
        } else {
            let (gain, primitive) = best_primitive(table, robot as usize, &covered);
            heap.push((gain, Reverse(robot), primitive, assigned));
        }
    }
    actions
}
