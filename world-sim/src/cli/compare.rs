//! `world-sim compare` and `world-sim throughput`: planners over many drawn instances.

use super::{CliError, progress_bar};
use crate::Scenario;
use crate::compare::{Classical, CompareError, CompareSpec, Policy, draw_instance};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;
use tracking::PolicyKind;
use tracking::planner::greedy;

/// Largest team `compare` runs the optimum on without `--force`: measured on `paper`, its
/// median per instance is about 6 ms at N = 14 and 25 ms at N = 16, and it grows by about 4x
/// per two robots, so 1000 trials at N = 20 already take hours.
const OPTIMUM_LIMIT: usize = 16;

/// Prints the comparison's tables, and writes its JSON to `json`.
pub(super) fn compare(
    scenario: &str,
    robots: Vec<usize>,
    trials: usize,
    planners: &[Classical],
    seed: u64,
    json: Option<&Path>,
    force: bool,
) -> Result<(), CliError> {
    let s = Scenario::resolve(scenario)?;
    if let Some(&n) = robots.iter().find(|&&n| n > OPTIMUM_LIMIT)
        && planners.iter().any(|p| p.kind() == PolicyKind::Optimum)
        && !force
    {
        return Err(CliError::OptimumTooLarge {
            robots: n,
            limit: OPTIMUM_LIMIT,
        });
    }
    let spec = CompareSpec {
        scenario: s,
        scenario_name: scenario.to_owned(),
        robots,
        trials,
        seed,
    };
    let mut classical: Vec<Classical> = planners.to_vec();
    let mut policies: Vec<&mut dyn Policy> =
        classical.iter_mut().map(|p| p as &mut dyn Policy).collect();
    let bar = progress_bar((spec.robots.len() * trials) as u64, "instances");
    let report = crate::compare::compare(&spec, &mut policies, |done, _| {
        bar.set_position(done as u64)
    })?;
    bar.finish_and_clear();
    print!("{}", report.table());
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&report)?;
        support::write_atomically(path, text.as_bytes())?;
        tracing::info!(path = %path.display(), "report written");
    }
    Ok(())
}

#[derive(Serialize)]
struct Throughput {
    scenario: String,
    robots: usize,
    instances: usize,
    threads: usize,
    seconds: f64,
    instances_per_second: f64,
    mean_covered: f64,
}

/// Prints how fast `threads` threads draw and solve `instances` instances with greedy.
pub(super) fn throughput(
    scenario: &str,
    robots: usize,
    instances: usize,
    seed: u64,
    threads: usize,
) -> Result<(), CliError> {
    let s = Scenario::resolve(scenario)?;
    let start = Instant::now();
    let per_thread: Vec<Result<usize, CompareError>> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|t| {
                let s = &s;
                scope.spawn(move || {
                    let mut covered = 0;
                    for trial in (t..instances).step_by(threads) {
                        let world = draw_instance(s, seed, robots, trial)?;
                        let table = world.coverage_table();
                        covered += table.objective(&greedy(&table));
                    }
                    Ok(covered)
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|w| w.join().expect("a worker does not panic"))
            .collect()
    });
    let seconds = start.elapsed().as_secs_f64();
    let mut covered = 0;
    for c in per_thread {
        covered += c?;
    }
    let report = Throughput {
        scenario: scenario.to_owned(),
        robots,
        instances,
        threads,
        seconds,
        instances_per_second: instances as f64 / seconds,
        mean_covered: covered as f64 / instances as f64,
    };
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}
