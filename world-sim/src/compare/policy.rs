//! What takes part in a comparison: a [`Policy`] decides on a [`Case`]; the classical
//! planners are [`Classical`], a closure is a [`FnPolicy`].

use crate::world::World;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::time::{Duration, Instant};
use tracking::PolicyKind;
use tracking::graph::CommGraph;
use tracking::planner::{
    NotAPlanner, as_planner, decent_choice, greedy, myopic_choice, optimum, parse_planner,
    polished, random_moves,
};
use tracking::{CoverageTable, Primitive};

/// One instance, as a policy sees it.
pub struct Case<'a> {
    pub world: &'a World,
    pub table: &'a CoverageTable,
    pub graph: &'a CommGraph,
    /// Seed of the policy's own randomness for this instance (see [`Case::rng`]).
    pub rng_key: [u8; 32],
}

impl Case<'_> {
    /// A fresh RNG for the policy's randomness on this instance: the same for every policy
    /// and every run with the same seed.
    pub fn rng(&self) -> ChaCha8Rng {
        ChaCha8Rng::from_seed(self.rng_key)
    }
}

/// Runs `decide` on `world` as a case of a comparison: its coverage table and communication
/// graph computed once, and `rng_key` the seed of the policy's own randomness.
pub fn with_case<R>(world: &World, rng_key: [u8; 32], decide: impl FnOnce(&Case<'_>) -> R) -> R {
    let table = world.coverage_table();
    let graph = world.graph();
    decide(&Case {
        world,
        table: &table,
        graph: &graph,
        rng_key,
    })
}

/// A policy's choice on one instance and the time it counts for it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Decision {
    pub actions: Vec<Primitive>,
    pub time: Duration,
}

/// Anything that can take part in a comparison.
pub trait Policy {
    /// The row label (`greedy`, `gnn`, ...).
    fn name(&self) -> &str;

    /// One primitive per robot for `case`, with the time to report for it.
    fn decide(&mut self, case: &Case<'_>) -> Decision;
}

/// A classical planner as a [`Policy`].
///
/// Centralized planners are timed as one call; `decent` and `myopic` as the slowest robot's
/// own decision, each robot timed alone, since on a team they run in parallel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Classical(PolicyKind);

impl Classical {
    /// `kind` if it is a classical planner.
    pub fn new(kind: PolicyKind) -> Result<Classical, NotAPlanner> {
        as_planner(kind).map(Classical)
    }

    pub fn kind(self) -> PolicyKind {
        self.0
    }
}

impl std::str::FromStr for Classical {
    type Err = NotAPlanner;

    fn from_str(name: &str) -> Result<Classical, NotAPlanner> {
        parse_planner(name).map(Classical)
    }
}

impl Policy for Classical {
    fn name(&self) -> &str {
        self.0.name()
    }

    fn decide(&mut self, case: &Case<'_>) -> Decision {
        let table = case.table;
        let n = table.robots();
        let whole = |plan: &dyn Fn() -> Vec<Primitive>| {
            let start = Instant::now();
            let actions = plan();
            Decision {
                actions,
                time: start.elapsed(),
            }
        };
        let per_robot = |choose: &dyn Fn(usize) -> Primitive| {
            let mut slowest = Duration::ZERO;
            let actions = (0..n)
                .map(|r| {
                    let start = Instant::now();
                    let p = choose(r);
                    slowest = slowest.max(start.elapsed());
                    p
                })
                .collect();
            Decision {
                actions,
                time: slowest,
            }
        };
        match self.0 {
            PolicyKind::Optimum => whole(&|| optimum(table)),
            PolicyKind::Greedy => whole(&|| greedy(table)),
            PolicyKind::Polished => whole(&|| polished(table)),
            PolicyKind::Random => whole(&|| random_moves(n, &mut case.rng())),
            PolicyKind::Decent => per_robot(&|r| decent_choice(table, case.graph, r)),
            PolicyKind::Myopic => per_robot(&|r| myopic_choice(table, r)),
            PolicyKind::Gnn => unreachable!("Classical::new refuses learned policies"),
        }
    }
}

/// A named closure as a [`Policy`]: `decide(world, table, graph)` returns the actions and
/// the time to report.
pub struct FnPolicy<F> {
    name: String,
    decide: F,
}

impl<F> FnPolicy<F>
where
    F: FnMut(&World, &CoverageTable, &CommGraph) -> (Vec<Primitive>, Duration),
{
    pub fn new(name: impl Into<String>, decide: F) -> FnPolicy<F> {
        FnPolicy {
            name: name.into(),
            decide,
        }
    }
}

impl<F> Policy for FnPolicy<F>
where
    F: FnMut(&World, &CoverageTable, &CommGraph) -> (Vec<Primitive>, Duration),
{
    fn name(&self) -> &str {
        &self.name
    }

    fn decide(&mut self, case: &Case<'_>) -> Decision {
        let (actions, time) = (self.decide)(case.world, case.table, case.graph);
        Decision { actions, time }
    }
}
