//! The comparison over whole episodes: every policy plays the same seeded episodes, its own
//! moves shaping the states it meets, scored on every state it visits against what the
//! centralized greedy covers on that same state, as `launch` scores a running team.
//!
//! Episode `e` of a team of N starts from the instance `world-sim serve --seed (seed + e)`
//! starts from, so an in-process episode of a deterministic policy is the episode its robot
//! processes play. A row's `ratio_to_greedy` is the ratio of sums over all visited states;
//! `ratio_ci95` is the 95 % half-width of the per-episode ratios' mean.

use super::policy::{Case, Decision, Policy, with_case};
use super::report::{Mode, Report, Tally, average_rows, ratio};
use super::{CompareError, policy_rng_key};
use crate::Scenario;
use crate::serve::Episode;
use tracking::Primitive;
use tracking::planner::greedy;

/// What to compare over episodes.
#[derive(Clone, Debug)]
pub struct EpisodeSpec {
    pub scenario: Scenario,
    /// How the scenario was named (preset name or path), for the report.
    pub scenario_name: String,
    /// Team sizes, one table each, in this order.
    pub robots: Vec<usize>,
    /// Episodes per team size.
    pub episodes: usize,
    /// Steps per episode.
    pub steps: u64,
    /// Episode `e` is seeded `seed + e`.
    pub seed: u64,
}

/// Plays every policy over `spec`'s episodes and reports a row per (team size, policy).
///
/// `progress` is called after every episode of every policy with `(done, total)`.
pub fn compare_episodes(
    spec: &EpisodeSpec,
    policies: &mut [&mut dyn Policy],
    mut progress: impl FnMut(usize, usize),
) -> Result<Report, CompareError> {
    super::check_policies(&spec.robots, spec.episodes, policies)?;
    if spec.steps == 0 {
        return Err(CompareError::NoSteps);
    }
    let total = spec.robots.len() * spec.episodes * policies.len();
    let mut done = 0;
    let mut rows = Vec::new();
    let mut greedy_means = Vec::new();
    for &n in &spec.robots {
        let mut greedy_all = 0.0;
        for policy in policies.iter_mut() {
            let mut tally = Tally::default();
            let mut ratios = Vec::new();
            let mut greedy_sum = 0u64;
            for e in 0..spec.episodes {
                let seed = spec.seed + e as u64;
                let (covered, greedy_covered) =
                    play_episode(&spec.scenario, n, seed, spec.steps, &mut **policy, |v| {
                        tally.seconds.push(v.decision.time.as_secs_f64())
                    })?;
                tally.covered.push(covered as f64 / spec.steps as f64);
                ratios.push(ratio(covered as f64, greedy_covered as f64));
                greedy_sum += greedy_covered;
                done += 1;
                progress(done, total);
            }
            let greedy_mean = greedy_sum as f64 / (spec.episodes as u64 * spec.steps) as f64;
            greedy_all += greedy_mean;
            let mut row = tally.row(n, policy.name(), greedy_mean);
            row.mode = Mode::Episode;
            row.ratio_ci95 = Some(ci95(&ratios));
            rows.push(row);
        }
        greedy_means.push(greedy_all / policies.len() as f64);
    }
    let mut average = average_rows(&spec.robots, &greedy_means, policies, &rows);
    for (a, policy) in average.iter_mut().zip(policies.iter()) {
        // Each policy against greedy on its own states, averaged over the team sizes.
        let mine = rows.iter().filter(|r| r.planner == policy.name());
        a.ratio_to_greedy = mine.map(|r| r.ratio_to_greedy).sum::<f64>() / spec.robots.len() as f64;
        a.mode = Mode::Episode;
    }
    Ok(Report {
        scenario: spec.scenario_name.clone(),
        trials: spec.episodes,
        seed: spec.seed,
        steps: Some(spec.steps),
        rows,
        average,
    })
}

/// One state of an episode as it was played: the case the policy decided on, its decision,
/// and greedy's actions on the same state.
pub struct Visited<'a, 'c> {
    pub case: &'a Case<'c>,
    pub decision: &'a Decision,
    pub greedy: &'a [Primitive],
}

/// Plays `steps` steps of the episode of `robots` robots seeded `seed` on `scenario` with
/// `policy`, handing every visited state to `visit`; returns the targets the policy covered
/// and what greedy covers on the same states, summed over the steps.
pub fn play_episode(
    scenario: &Scenario,
    robots: usize,
    seed: u64,
    steps: u64,
    policy: &mut dyn Policy,
    mut visit: impl FnMut(Visited<'_, '_>),
) -> Result<(u64, u64), CompareError> {
    let mut episode =
        Episode::new(scenario, robots, seed).ok_or_else(|| CompareError::Unlinkable {
            robots,
            scenario: scenario.name.clone(),
        })?;
    let (mut covered, mut greedy_covered) = (0u64, 0u64);
    for step in 0..steps {
        let key = policy_rng_key(seed, robots, step as usize);
        let actions = with_case(episode.world(), key, |case| {
            let decision = super::decide(policy, case, robots)?;
            let greedy = greedy(case.table);
            covered += case.table.objective(&decision.actions) as u64;
            greedy_covered += case.table.objective(&greedy) as u64;
            visit(Visited {
                case,
                decision: &decision,
                greedy: &greedy,
            });
            Ok(decision.actions)
        })?;
        episode.advance(&actions);
    }
    Ok((covered, greedy_covered))
}

/// The 95 % half-width of the mean of `values`.
fn ci95(values: &[f64]) -> f64 {
    let n = values.len();
    if n < 2 {
        return 0.0;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    1.96 * (var / n as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::Classical;
    use tracking::PolicyKind;

    fn spec(steps: u64) -> EpisodeSpec {
        EpisodeSpec {
            scenario: Scenario::resolve("paper").unwrap(),
            scenario_name: "paper".into(),
            robots: vec![6],
            episodes: 3,
            steps,
            seed: 11,
        }
    }

    #[test]
    fn greedy_is_its_own_reference_and_random_falls_below_it_on_its_own_states() {
        let mut g = Classical::new(PolicyKind::Greedy).unwrap();
        let mut r = Classical::new(PolicyKind::Random).unwrap();
        let report = compare_episodes(&spec(20), &mut [&mut g, &mut r], |_, _| {}).unwrap();
        assert_eq!(report.steps, Some(20));
        let (greedy, random) = (&report.rows[0], &report.rows[1]);
        assert_eq!(greedy.mode, Mode::Episode);
        assert_eq!(greedy.ratio_to_greedy, 1.0);
        assert_eq!(greedy.ratio_ci95, Some(0.0));
        assert_eq!(greedy.trials, 3);
        assert!(random.ratio_to_greedy < 0.95, "{random:?}");
        assert!(random.ratio_ci95.unwrap() > 0.0, "{random:?}");
        // Seeded: the same episodes again give the same rows.
        let mut g2 = Classical::new(PolicyKind::Greedy).unwrap();
        let again = compare_episodes(&spec(20), &mut [&mut g2], |_, _| {}).unwrap();
        assert_eq!(again.rows[0].mean_covered, greedy.mean_covered);
    }

    #[test]
    fn an_episode_without_steps_is_refused() {
        let mut g = Classical::new(PolicyKind::Greedy).unwrap();
        let err = compare_episodes(&spec(0), &mut [&mut g], |_, _| {}).unwrap_err();
        assert!(matches!(err, CompareError::NoSteps), "{err}");
    }
}
