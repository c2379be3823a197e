//! Planners: each chooses one primitive per robot from the team's coverage sets.
//!
//! They are written once and called by the comparison, the data set, the evaluation and the
//! robot runtime alike, and named by the registry ([`PolicyKind`], [`PLANNERS`]). [`greedy`]
//! is the paper's expert (Centrl-gre), [`polished`] greedy improved by local search,
//! [`optimum`] the exact optimum (Opt), [`decent_choice`] what one robot of the
//! decentralized greedy (Decent-gre) decides from its neighbourhood, [`myopic_choice`] what
//! a robot decides alone, and [`random_moves`] the random baseline (Rand).

mod decent;
mod greedy;
mod optimum;
mod polish;

pub use decent::{decent, decent_choice, neighbourhood_choice, sequential_greedy};
pub use greedy::greedy;
pub use optimum::optimum;
pub use polish::{polish, polished};

use crate::Primitive;
use crate::coverage::{CoverageTable, CoveredTargets};
use crate::policy::{PolicyKind, UnknownPolicy};
use rand::{Rng, RngExt};

/// The classical planners of the registry ([`PolicyKind`]), in the order reports list them.
pub const PLANNERS: [PolicyKind; 6] = [
    PolicyKind::Optimum,
    PolicyKind::Greedy,
    PolicyKind::Polished,
    PolicyKind::Decent,
    PolicyKind::Myopic,
    PolicyKind::Random,
];

/// A name that is not one of the classical [`PLANNERS`].
#[derive(Debug, thiserror::Error)]
pub enum NotAPlanner {
    #[error(transparent)]
    Unknown(#[from] UnknownPolicy),
    #[error("{0} is learned, not a classical planner (`coordinator eval` evaluates it)")]
    Learned(PolicyKind),
}

/// `name` as a classical planner: the parser of every `--planner` and `--planners`.
pub fn parse_planner(name: &str) -> Result<PolicyKind, NotAPlanner> {
    as_planner(name.parse()?)
}

/// `kind`, if it is a classical planner.
pub fn as_planner(kind: PolicyKind) -> Result<PolicyKind, NotAPlanner> {
    if kind.is_planner() {
        Ok(kind)
    } else {
        Err(NotAPlanner::Learned(kind))
    }
}

/// Robot `robot`'s primitive of largest marginal gain over `covered`, and that gain; ties
/// go to the lowest primitive index.
pub fn best_primitive(
    table: &CoverageTable,
    robot: usize,
    covered: &CoveredTargets,
) -> (usize, Primitive) {
    let mut best = (0, Primitive::Stay);
    for (i, p) in Primitive::ALL.into_iter().enumerate() {
        let gain = covered.gain(table.set(robot, p));
        if i == 0 || gain > best.0 {
            best = (gain, p);
        }
    }
    best
}

/// Robot `robot`'s best primitive on its own, ignoring every other robot.
pub fn myopic_choice(table: &CoverageTable, robot: usize) -> Primitive {
    sequential_greedy(table, &[robot])[0]
}

/// Every robot's [`myopic_choice`].
pub fn myopic(table: &CoverageTable) -> Vec<Primitive> {
    (0..table.robots())
        .map(|r| myopic_choice(table, r))
        .collect()
}

/// A uniformly random move (never stay) for each of `robots` robots, as the paper's Rand.
pub fn random_moves(robots: usize, rng: &mut impl Rng) -> Vec<Primitive> {
    (0..robots)
        .map(|_| Primitive::MOVES[rng.random_range(0..Primitive::MOVES.len())])
        .collect()
}
