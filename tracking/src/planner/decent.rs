//! Sequential greedy, and the decentralized greedy built from it.
//!
//! A sequential greedy visits robots in a fixed order and gives each its best primitive
//! given the choices before it. In Decent-gre every robot runs one over its 1-hop
//! neighbours in ascending id order, itself last, and executes its own choice: it needs the
//! coverage sets of its neighbourhood and nothing else.

use super::best_primitive;
use crate::Primitive;
use crate::coverage::{CoverageTable, CoveredTargets};
use crate::graph::CommGraph;

/// Visits `order` (robot indices into `table`) and returns each robot's choice, in order.
pub fn sequential_greedy(table: &CoverageTable, order: &[usize]) -> Vec<Primitive> {
    let mut covered = CoveredTargets::new(table.target_bound());
    order
        .iter()
        .map(|&robot| {
            let (_, p) = best_primitive(table, robot, &covered);
            covered.insert(table.set(robot, p));
            p
        })
        .collect()
}

/// What robot `robot` executes under Decent-gre on `graph`.
pub fn decent_choice(table: &CoverageTable, graph: &CommGraph, robot: usize) -> Primitive {
    let neighbours: Vec<usize> = graph
        .neighbours(robot)
        .iter()
        .map(|&j| j as usize)
        .collect();
    neighbourhood_choice(table, &neighbours, robot)
}

/// What robot `robot` executes under Decent-gre when `neighbours` (indices into `table`, in
/// ascending robot id order) are the neighbours it heard: a sequential greedy over them,
/// itself last. A robot of the runtime calls this with the sets its neighbours sent.
pub fn neighbourhood_choice(
    table: &CoverageTable,
    neighbours: &[usize],
    robot: usize,
) -> Primitive {
    let mut order = neighbours.to_vec();
    order.push(robot);
    *sequential_greedy(table, &order)
        .last()
        .expect("the order holds the robot itself")
}

/// Every robot's Decent-gre choice.
pub fn decent(table: &CoverageTable, graph: &CommGraph) -> Vec<Primitive> {
    (0..table.robots())
        .map(|r| decent_choice(table, graph, r))
        .collect()
}
