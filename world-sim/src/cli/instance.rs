//! `world-sim instance` and `world-sim solve`: one instance, drawn or read from its file.

use super::CliError;
use crate::compare::{Classical, Policy, draw_instance, policy_rng_key, with_case};
use crate::{Instance, Scenario};
use serde::Serialize;
use std::path::Path;

/// Prints trial `trial` of `compare` as an instance file, or writes it to `out`.
pub(super) fn instance(
    scenario: &str,
    robots: usize,
    seed: u64,
    trial: usize,
    out: Option<&Path>,
) -> Result<(), CliError> {
    let s = Scenario::resolve(scenario)?;
    let world = draw_instance(&s, seed, robots, trial)?;
    let file = Instance::from_world(scenario, &world);
    match out {
        Some(path) => file.save(path)?,
        None => println!("{}", serde_json::to_string(&file)?),
    }
    Ok(())
}

#[derive(Serialize)]
struct Solution<'a> {
    planner: &'a str,
    actions: Vec<usize>,
    covered: usize,
    seconds: f64,
}

/// Prints `planner`'s choice on the instance file at `path`.
pub(super) fn solve(path: &Path, mut planner: Classical, seed: u64) -> Result<(), CliError> {
    let (file, scenario) = Instance::load(path)?;
    let world = file.world(&scenario);
    // The random planner draws as on trial 0 of `compare --seed S` at this team size.
    let rng_key = policy_rng_key(seed, world.robots.len(), 0);
    let solution = with_case(&world, rng_key, |case| {
        let decision = planner.decide(case);
        Solution {
            planner: planner.name(),
            actions: decision.actions.iter().map(|p| p.index()).collect(),
            covered: case.table.objective(&decision.actions),
            seconds: decision.time.as_secs_f64(),
        }
    });
    println!("{}", serde_json::to_string(&solution)?);
    Ok(())
}
