//! One seeded episode: the world and the random stream that moves its targets.
//!
//! The instance is drawn from `seed` and the same stream then drives target motion, so the
//! whole episode is a function of (scenario, robots, seed, actions): a test can replay a
//! recorded episode state by state.

use crate::{Scenario, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tracking::Primitive;

/// An episode in progress.
#[derive(Clone, Debug)]
pub struct Episode {
    world: World,
    rng: ChaCha8Rng,
    step: u64,
}

impl Episode {
    /// The episode of `robots` robots drawn from `seed`, or `None` if the scenario cannot
    /// give a linked instance.
    pub fn new(scenario: &Scenario, robots: usize, seed: u64) -> Option<Episode> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let world = World::try_generate(scenario, robots, &mut rng)?;
        Some(Episode {
            world,
            rng,
            step: 0,
        })
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    /// The current step, from 0.
    pub fn step(&self) -> u64 {
        self.step
    }

    /// Executes `actions` (robot `i` takes `actions[i]`) and moves the targets.
    pub fn advance(&mut self, actions: &[Primitive]) {
        self.world.advance(actions, &mut self.rng);
        self.step += 1;
    }
}
