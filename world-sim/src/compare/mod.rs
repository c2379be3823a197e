//! The comparison of planners on shared random instances, as the paper's tables report it.
//!
//! For each team size N and trial `i`, one instance is drawn from [`instance_rng`]`(seed, N,
//! i)` and every policy of the comparison decides on that same instance, so differences
//! between rows are differences between policies, not between draws. A [`Policy`] is
//! anything that maps an instance to one primitive per robot and says how long it took; the
//! classical planners are [`Classical`], and another crate adds its own (a learned policy)
//! with [`FnPolicy`] or its own type, and gets the same rows, ratios and JSON.
//!
//! Quality is the mean number of targets covered, with a 95 % confidence half-width
//! (`1.96 s / sqrt(T)`), and its ratio to the centralized greedy on the same instances
//! (ratio of means; greedy is always run as the reference, reported or not). Time is what
//! the policy reports: for the decentralized policies the largest time of any one robot's
//! local decision, since robots decide in parallel (as in the paper).

mod episodes;
mod instances;
mod policy;
mod report;

pub use episodes::{EpisodeSpec, Visited, compare_episodes, play_episode};
pub use instances::{Purpose, draw_instance, instance_rng, policy_rng_key, rng_for};
pub use policy::{Case, Classical, Decision, FnPolicy, Policy, with_case};
pub use report::{AverageRow, Mode, Report, Row};

use crate::scenario::Scenario;
use report::{Tally, average_rows};
use tracking::planner::greedy;

/// What to compare on.
#[derive(Clone, Debug)]
pub struct CompareSpec {
    pub scenario: Scenario,
    /// How the scenario was named (preset name or path), for the report.
    pub scenario_name: String,
    /// Team sizes, one table each, in this order.
    pub robots: Vec<usize>,
    /// Instances per team size.
    pub trials: usize,
    pub seed: u64,
}

/// A comparison that cannot run.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error("no team sizes to compare")]
    NoTeamSizes,
    #[error("team size must be at least 1, got 0")]
    EmptyTeam,
    #[error("trials must be at least 1")]
    NoTrials,
    #[error("an episode needs at least 1 step")]
    NoSteps,
    #[error("no policies to compare")]
    NoPolicies,
    #[error("policy `{0}` appears twice")]
    DuplicatePolicy(String),
    #[error(
        "scenario `{scenario}` with {robots} robots: no instance with a communication link within the redraw limit"
    )]
    Unlinkable { robots: usize, scenario: String },
    #[error("policy `{policy}` returned {got} actions for {robots} robots")]
    WrongActionCount {
        policy: String,
        robots: usize,
        got: usize,
    },
}

/// Runs `policies` on `spec`'s instances and reports a row per (team size, policy).
///
/// `progress` is called after every instance with `(done, total)`. Policies run one after
/// another on one thread, so their timings do not compete for cores.
pub fn compare(
    spec: &CompareSpec,
    policies: &mut [&mut dyn Policy],
    mut progress: impl FnMut(usize, usize),
) -> Result<Report, CompareError> {
    check_policies(&spec.robots, spec.trials, policies)?;
    let total = spec.robots.len() * spec.trials;
    let mut done = 0;
    let mut rows = Vec::new();
    let mut greedy_means = Vec::new();
    for &n in &spec.robots {
        let mut tallies: Vec<Tally> = policies.iter().map(|_| Tally::default()).collect();
        let mut greedy_covered = 0usize;
        for trial in 0..spec.trials {
            greedy_covered += play_trial(spec, n, trial, policies, &mut tallies)?;
            done += 1;
            progress(done, total);
        }
        let greedy_mean = greedy_covered as f64 / spec.trials as f64;
        greedy_means.push(greedy_mean);
        for (policy, tally) in policies.iter().zip(tallies) {
            rows.push(tally.row(n, policy.name(), greedy_mean));
        }
    }
    let average = average_rows(&spec.robots, &greedy_means, policies, &rows);
    Ok(Report {
        scenario: spec.scenario_name.clone(),
        trials: spec.trials,
        seed: spec.seed,
        steps: None,
        rows,
        average,
    })
}

/// Whether team sizes `robots`, `trials` per size and `policies` make a comparison.
fn check_policies(
    robots: &[usize],
    trials: usize,
    policies: &[&mut dyn Policy],
) -> Result<(), CompareError> {
    if robots.is_empty() {
        return Err(CompareError::NoTeamSizes);
    }
    if robots.contains(&0) {
        return Err(CompareError::EmptyTeam);
    }
    if trials == 0 {
        return Err(CompareError::NoTrials);
    }
    if policies.is_empty() {
        return Err(CompareError::NoPolicies);
    }
    for (i, p) in policies.iter().enumerate() {
        if policies[..i].iter().any(|q| q.name() == p.name()) {
            return Err(CompareError::DuplicatePolicy(p.name().to_owned()));
        }
    }
    Ok(())
}

/// Draws trial `trial` of team size `n`, adds every policy's decision on it to its tally,
/// and returns what greedy covers on it.
fn play_trial(
    spec: &CompareSpec,
    n: usize,
    trial: usize,
    policies: &mut [&mut dyn Policy],
    tallies: &mut [Tally],
) -> Result<usize, CompareError> {
    let world = draw_instance(&spec.scenario, spec.seed, n, trial)?;
    with_case(&world, policy_rng_key(spec.seed, n, trial), |case| {
        let table = case.table;
        let greedy_covered = table.objective(&greedy(table));
        for (policy, tally) in policies.iter_mut().zip(tallies.iter_mut()) {
            let decision = decide(&mut **policy, case, n)?;
            tally
                .covered
                .push(table.objective(&decision.actions) as f64);
            tally.seconds.push(decision.time.as_secs_f64());
        }
        Ok(greedy_covered)
    })
}

/// `policy`'s decision on `case`, which must be one action for each of the `robots`.
fn decide(
    policy: &mut dyn Policy,
    case: &Case<'_>,
    robots: usize,
) -> Result<Decision, CompareError> {
    let decision = policy.decide(case);
    if decision.actions.len() != robots {
        return Err(CompareError::WrongActionCount {
            policy: policy.name().to_owned(),
            robots,
            got: decision.actions.len(),
        });
    }
    Ok(decision)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::World;
    use std::time::Duration;
    use tracking::PolicyKind;
    use tracking::graph::CommGraph;
    use tracking::{CoverageTable, Primitive};

    fn spec(robots: Vec<usize>, trials: usize) -> CompareSpec {
        CompareSpec {
            scenario: Scenario::resolve("paper").unwrap(),
            scenario_name: "paper".into(),
            robots,
            trials,
            seed: 5,
        }
    }

    #[test]
    fn instances_depend_only_on_seed_size_and_trial() {
        let s = Scenario::resolve("paper").unwrap();
        let a = draw_instance(&s, 9, 6, 3).unwrap();
        let b = draw_instance(&s, 9, 6, 3).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, draw_instance(&s, 9, 6, 4).unwrap());
        assert_ne!(a.robots, draw_instance(&s, 10, 6, 3).unwrap().robots);
    }

    #[test]
    fn greedy_row_has_ratio_one_and_all_policies_see_the_same_instances() {
        let mut g = Classical::new(PolicyKind::Greedy).unwrap();
        let mut seen = Vec::new();
        let mut copy = FnPolicy::new(
            "copy-of-greedy",
            |_w: &World, t: &CoverageTable, _g: &CommGraph| {
                seen.push(t.robots());
                (greedy(t), Duration::from_millis(1))
            },
        );
        let report = compare(&spec(vec![4, 6], 5), &mut [&mut g, &mut copy], |_, _| {}).unwrap();
        assert_eq!(report.rows.len(), 4);
        for r in &report.rows {
            assert_eq!(r.ratio_to_greedy, 1.0, "{r:?}");
            assert_eq!(r.trials, 5);
        }
        assert_eq!(report.rows[0].mean_covered, report.rows[1].mean_covered);
        assert_eq!(report.rows[1].mean_seconds, 0.001);
        assert_eq!(report.average.len(), 2);
        assert_eq!(report.average[0].ratio_to_greedy, 1.0);
        drop(copy);
        assert_eq!(seen, vec![4, 4, 4, 4, 4, 6, 6, 6, 6, 6]);
    }

    #[test]
    fn ratio_is_against_greedy_even_when_greedy_is_not_a_row() {
        let mut r = Classical::new(PolicyKind::Random).unwrap();
        let report = compare(&spec(vec![8], 20), &mut [&mut r], |_, _| {}).unwrap();
        let row = &report.rows[0];
        assert!(
            row.ratio_to_greedy > 0.3 && row.ratio_to_greedy < 1.0,
            "{row:?}"
        );
    }

    #[test]
    fn a_policy_with_the_wrong_number_of_actions_is_an_error() {
        let mut bad = FnPolicy::new("bad", |_: &World, _: &CoverageTable, _: &CommGraph| {
            (vec![Primitive::Stay], Duration::ZERO)
        });
        let err = compare(&spec(vec![4], 1), &mut [&mut bad], |_, _| {}).unwrap_err();
        assert!(matches!(err, CompareError::WrongActionCount { got: 1, .. }));
    }

    #[test]
    fn bad_specs_are_rejected() {
        let mut g = Classical::new(PolicyKind::Greedy).unwrap();
        assert!(matches!(
            compare(&spec(vec![0], 1), &mut [&mut g], |_, _| {}),
            Err(CompareError::EmptyTeam)
        ));
        assert!(matches!(
            compare(&spec(vec![], 1), &mut [&mut g], |_, _| {}),
            Err(CompareError::NoTeamSizes)
        ));
        let mut h = Classical::new(PolicyKind::Greedy).unwrap();
        assert!(matches!(
            compare(&spec(vec![4], 1), &mut [&mut g, &mut h], |_, _| {}),
            Err(CompareError::DuplicatePolicy(_))
        ));
    }
}
