//! The shared instances of a comparison: which RNG draws trial `i` of team size N, so that
//! every policy, run and tool sees the same instance.

use super::CompareError;
use crate::scenario::Scenario;
use crate::world::World;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// What an RNG derived by [`rng_for`] is used for; the last word of its seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub enum Purpose {
    /// Drawing the instance (robots and targets).
    Instance = 0,
    /// A policy's own randomness (the random baseline's draws).
    Policy = 1,
}

/// The RNG for `purpose` on trial `trial` of team size `robots` under `seed`.
///
/// It is `ChaCha8Rng::from_seed(k)` with the 32-byte key `k` the little-endian `u64`s
/// `[seed, robots, trial, purpose]`: each (N, trial) has its own stream, independent of the
/// others and of how many trials or sizes a run asks for, so any tool can regenerate
/// instance `i` of a comparison on its own (`world-sim instance --seed S --robots N --trial
/// i` does exactly that).
pub fn rng_for(seed: u64, robots: usize, trial: usize, purpose: Purpose) -> ChaCha8Rng {
    ChaCha8Rng::from_seed(key(seed, robots, trial, purpose))
}

/// The 32-byte ChaCha key of [`rng_for`].
fn key(seed: u64, robots: usize, trial: usize, purpose: Purpose) -> [u8; 32] {
    let mut key = [0u8; 32];
    for (chunk, word) in
        key.chunks_exact_mut(8)
            .zip([seed, robots as u64, trial as u64, purpose as u64])
    {
        chunk.copy_from_slice(&word.to_le_bytes());
    }
    key
}

/// The key of [`Case::rng`](super::Case::rng) for trial `trial` of team size `robots` under `seed`: the key of
/// [`rng_for`] with [`Purpose::Policy`].
pub fn policy_rng_key(seed: u64, robots: usize, trial: usize) -> [u8; 32] {
    key(seed, robots, trial, Purpose::Policy)
}

/// The RNG that draws instance `trial` of team size `robots` under `seed`.
pub fn instance_rng(seed: u64, robots: usize, trial: usize) -> ChaCha8Rng {
    rng_for(seed, robots, trial, Purpose::Instance)
}

/// Instance `trial` of team size `robots` under `seed`, as every comparison draws it.
pub fn draw_instance(
    scenario: &Scenario,
    seed: u64,
    robots: usize,
    trial: usize,
) -> Result<World, CompareError> {
    World::try_generate(scenario, robots, &mut instance_rng(seed, robots, trial)).ok_or(
        CompareError::Unlinkable {
            robots,
            scenario: scenario.name.clone(),
        },
    )
}
