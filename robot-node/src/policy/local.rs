//! Policies that use no communication: the robot's own best primitive, and a random move.

use super::{Decision, Policy, PolicyError};
use crate::neighbourhood::Neighbourhood;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tracking::planner::{myopic_choice, random_moves};
use tracking::{CoverageTable, Observation};

/// The primitive of largest coverage, ignoring every other robot.
#[derive(Clone, Copy, Debug, Default)]
pub struct Myopic;

impl Policy for Myopic {
    fn decide(
        &mut self,
        obs: &Observation,
        _: &mut Neighbourhood,
    ) -> Result<Decision, PolicyError> {
        let table = CoverageTable::from_sets([obs.coverage_sets()]);
        Ok(Decision::of(myopic_choice(&table, 0)))
    }
}

/// A uniformly random move, as the paper's Rand, from a per-robot seeded stream.
#[derive(Clone, Debug)]
pub struct Random {
    rng: ChaCha8Rng,
}

impl Random {
    /// Robot `robot`'s stream of a run seeded `seed`: distinct per robot, reproducible.
    pub fn new(seed: u64, robot: u32) -> Random {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(u64::from(robot));
        Random { rng }
    }
}

impl Policy for Random {
    fn decide(&mut self, _: &Observation, _: &mut Neighbourhood) -> Result<Decision, PolicyError> {
        Ok(Decision::of(random_moves(1, &mut self.rng)[0]))
    }
}
