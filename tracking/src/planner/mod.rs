//! Planners: each chooses one primitive per robot from the team's coverage sets.
//!
//! They are written once and called by the comparison, the data set, the evaluation and the
//! robot runtime alike. [`greedy`] is the paper's expert (Centrl-gre), [`optimum`] the exact
//! optimum (Opt), [`decent_choice`] what one robot of the decentralized greedy (Decent-gre)
//! decides from its neighbourhood, [`myopic_choice`] what a robot decides alone, and
//! [`random_moves`] the random baseline (Rand).

mod decent;
mod exhaustive;
mod greedy;

pub use decent::{decent, decent_choice, neighbourhood_choice, sequential_greedy};
pub use exhaustive::optimum;
pub use greedy::greedy;

use crate::Primitive;
use crate::coverage::{CoverageTable, CoveredTargets};
use crate::graph::CommGraph;
use rand::{Rng, RngExt};
use std::fmt;
use std::str::FromStr;

/// The classical planners, by the names used on command lines and in reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Planner {
    /// Exact optimum by branch and bound (the paper's Opt).
    Opt,
    /// Centralized lazy greedy, the expert (Centrl-gre).
    Greedy,
    /// Decentralized greedy over 1-hop neighbourhoods (Decent-gre).
    Decent,
    /// Each robot its own best primitive, no communication.
    Myopic,
    /// A uniformly random move (Rand).
    Random,
}

impl Planner {
    pub const ALL: [Planner; 5] = [
        Planner::Opt,
        Planner::Greedy,
        Planner::Decent,
        Planner::Myopic,
        Planner::Random,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Planner::Opt => "opt",
            Planner::Greedy => "greedy",
            Planner::Decent => "decent",
            Planner::Myopic => "myopic",
            Planner::Random => "random",
        }
    }

    /// The planner's choice for every robot. `graph` is used by `decent` only, `rng` by
    /// `random` only.
    pub fn plan(
        self,
        table: &CoverageTable,
        graph: &CommGraph,
        rng: &mut impl Rng,
    ) -> Vec<Primitive> {
        match self {
            Planner::Opt => optimum(table),
            Planner::Greedy => greedy(table),
            Planner::Decent => decent(table, graph),
            Planner::Myopic => myopic(table),
            Planner::Random => random_moves(table.robots(), rng),
        }
    }
}

impl fmt::Display for Planner {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A planner name that is not one of [`Planner::ALL`].
#[derive(Debug, thiserror::Error)]
#[error("unknown planner `{0}` (expected one of opt, greedy, decent, myopic, random)")]
pub struct UnknownPlanner(pub String);

impl FromStr for Planner {
    type Err = UnknownPlanner;

    fn from_str(s: &str) -> Result<Planner, UnknownPlanner> {
        Planner::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| UnknownPlanner(s.to_owned()))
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
