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

use crate::scenario::Scenario;
use crate::world::World;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};
use tracking::graph::CommGraph;
use tracking::planner::{Planner, decent_choice, greedy, myopic_choice, optimum, random_moves};
use tracking::{CoverageTable, Primitive};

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

/// The key of [`Case::rng`] for trial `trial` of team size `robots` under `seed`: the key of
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
pub struct Classical(pub Planner);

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
            Planner::Opt => whole(&|| optimum(table)),
            Planner::Greedy => whole(&|| greedy(table)),
            Planner::Random => whole(&|| random_moves(n, &mut case.rng())),
            Planner::Decent => per_robot(&|r| decent_choice(table, case.graph, r)),
            Planner::Myopic => per_robot(&|r| myopic_choice(table, r)),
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

/// One (team size, policy) row of a comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub robots: usize,
    pub planner: String,
    pub trials: usize,
    pub mean_covered: f64,
    /// Sample standard deviation of the targets covered.
    pub std_covered: f64,
    /// Half-width of the 95 % confidence interval of `mean_covered`.
    pub ci95_covered: f64,
    /// `mean_covered` over greedy's mean on the same instances.
    pub ratio_to_greedy: f64,
    pub mean_seconds: f64,
    pub median_seconds: f64,
    pub max_seconds: f64,
}

/// A policy's rows averaged over the team sizes, the paper's small-scale figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AverageRow {
    pub planner: String,
    /// The team sizes averaged over.
    pub robots: Vec<usize>,
    /// Mean over team sizes of `mean_covered`.
    pub mean_covered: f64,
    /// 95 % half-width of that mean (independent instances across sizes).
    pub ci95_covered: f64,
    /// This row's `mean_covered` over greedy's.
    pub ratio_to_greedy: f64,
    /// Mean over team sizes of `mean_seconds`.
    pub mean_seconds: f64,
}

/// A whole comparison: the JSON written by `world-sim compare --json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub scenario: String,
    pub trials: usize,
    pub seed: u64,
    /// One row per (team size, policy), sizes in the order asked, policies in the order given.
    pub rows: Vec<Row>,
    /// One row per policy, over all team sizes.
    pub average: Vec<AverageRow>,
}

/// Running sums of one policy at one team size.
#[derive(Default)]
struct Tally {
    covered: Vec<f64>,
    seconds: Vec<f64>,
}

impl Tally {
    fn mean(&self) -> f64 {
        self.covered.iter().sum::<f64>() / self.covered.len() as f64
    }

    fn std(&self) -> f64 {
        let n = self.covered.len();
        if n < 2 {
            return 0.0;
        }
        let m = self.mean();
        (self.covered.iter().map(|c| (c - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    }

    fn row(mut self, robots: usize, planner: &str, greedy_mean: f64) -> Row {
        let trials = self.covered.len();
        let (mean, std) = (self.mean(), self.std());
        self.seconds.sort_by(f64::total_cmp);
        Row {
            robots,
            planner: planner.to_owned(),
            trials,
            mean_covered: mean,
            std_covered: std,
            ci95_covered: 1.96 * std / (trials as f64).sqrt(),
            ratio_to_greedy: ratio(mean, greedy_mean),
            mean_seconds: self.seconds.iter().sum::<f64>() / trials as f64,
            median_seconds: median(&self.seconds),
            max_seconds: self.seconds.last().copied().unwrap_or(0.0),
        }
    }
}

fn ratio(x: f64, reference: f64) -> f64 {
    if reference == 0.0 {
        if x == 0.0 { 1.0 } else { f64::INFINITY }
    } else {
        x / reference
    }
}

fn median(sorted: &[f64]) -> f64 {
    match sorted.len() {
        0 => 0.0,
        n if n % 2 == 1 => sorted[n / 2],
        n => (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0,
    }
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
    if spec.robots.is_empty() {
        return Err(CompareError::NoTeamSizes);
    }
    if spec.robots.contains(&0) {
        return Err(CompareError::EmptyTeam);
    }
    if spec.trials == 0 {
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
    let total = spec.robots.len() * spec.trials;
    let mut done = 0;
    let mut rows = Vec::new();
    let mut greedy_means = Vec::new();
    for &n in &spec.robots {
        let mut tallies: Vec<Tally> = policies.iter().map(|_| Tally::default()).collect();
        let mut greedy_covered = 0usize;
        for trial in 0..spec.trials {
            let world = draw_instance(&spec.scenario, spec.seed, n, trial)?;
            let table = world.coverage_table();
            let graph = world.graph();
            let case = Case {
                world: &world,
                table: &table,
                graph: &graph,
                rng_key: policy_rng_key(spec.seed, n, trial),
            };
            greedy_covered += table.objective(&greedy(&table));
            for (policy, tally) in policies.iter_mut().zip(&mut tallies) {
                let decision = policy.decide(&case);
                if decision.actions.len() != n {
                    return Err(CompareError::WrongActionCount {
                        policy: policy.name().to_owned(),
                        robots: n,
                        got: decision.actions.len(),
                    });
                }
                tally
                    .covered
                    .push(table.objective(&decision.actions) as f64);
                tally.seconds.push(decision.time.as_secs_f64());
            }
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
        rows,
        average,
    })
}

/// `greedy_means[k]`: greedy's mean at team size `sizes[k]`.
fn average_rows(
    sizes: &[usize],
    greedy_means: &[f64],
    policies: &[&mut dyn Policy],
    rows: &[Row],
) -> Vec<AverageRow> {
    let k = sizes.len() as f64;
    let greedy_average = greedy_means.iter().sum::<f64>() / k;
    policies
        .iter()
        .map(|p| {
            let mine: Vec<&Row> = rows.iter().filter(|r| r.planner == p.name()).collect();
            let mean = mine.iter().map(|r| r.mean_covered).sum::<f64>() / k;
            let var_of_mean = mine
                .iter()
                .map(|r| (r.ci95_covered / 1.96).powi(2))
                .sum::<f64>()
                / (k * k);
            AverageRow {
                planner: p.name().to_owned(),
                robots: sizes.to_vec(),
                mean_covered: mean,
                ci95_covered: 1.96 * var_of_mean.sqrt(),
                ratio_to_greedy: ratio(mean, greedy_average),
                mean_seconds: mine.iter().map(|r| r.mean_seconds).sum::<f64>() / k,
            }
        })
        .collect()
}

impl Report {
    /// The report as plain-text tables: one per team size, then the average over sizes.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut out = String::new();
        let header = format!(
            "{:<10} {:>18} {:>9} {:>12} {:>12}\n",
            "planner", "covered (±95%)", "/greedy", "mean time", "median time"
        );
        let mut sizes: Vec<usize> = Vec::new();
        for r in &self.rows {
            if !sizes.contains(&r.robots) {
                sizes.push(r.robots);
            }
        }
        for n in &sizes {
            let _ = writeln!(
                out,
                "N = {n}, {} instances ({})",
                self.trials, self.scenario
            );
            out.push_str(&header);
            for r in self.rows.iter().filter(|r| r.robots == *n) {
                let _ = writeln!(
                    out,
                    "{:<10} {:>18} {:>9.3} {:>12} {:>12}",
                    r.planner,
                    format!("{:.2} ± {:.2}", r.mean_covered, r.ci95_covered),
                    r.ratio_to_greedy,
                    seconds(r.mean_seconds),
                    seconds(r.median_seconds)
                );
            }
            out.push('\n');
        }
        let shown: Vec<String> = sizes.iter().map(usize::to_string).collect();
        let _ = writeln!(out, "average over N = {}", shown.join(", "));
        let _ = writeln!(
            out,
            "{:<10} {:>18} {:>9} {:>12}",
            "planner", "covered (±95%)", "/greedy", "mean time"
        );
        for a in &self.average {
            let _ = writeln!(
                out,
                "{:<10} {:>18} {:>9.3} {:>12}",
                a.planner,
                format!("{:.2} ± {:.2}", a.mean_covered, a.ci95_covered),
                a.ratio_to_greedy,
                seconds(a.mean_seconds)
            );
        }
        out
    }
}

/// A duration in seconds, in the unit that keeps three significant digits readable.
fn seconds(s: f64) -> String {
    if s >= 1.0 {
        format!("{s:.3} s")
    } else if s >= 1e-3 {
        format!("{:.3} ms", s * 1e3)
    } else {
        format!("{:.2} µs", s * 1e6)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let mut g = Classical(Planner::Greedy);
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
        let mut r = Classical(Planner::Random);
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
        let mut g = Classical(Planner::Greedy);
        assert!(matches!(
            compare(&spec(vec![0], 1), &mut [&mut g], |_, _| {}),
            Err(CompareError::EmptyTeam)
        ));
        assert!(matches!(
            compare(&spec(vec![], 1), &mut [&mut g], |_, _| {}),
            Err(CompareError::NoTeamSizes)
        ));
        let mut h = Classical(Planner::Greedy);
        assert!(matches!(
            compare(&spec(vec![4], 1), &mut [&mut g, &mut h], |_, _| {}),
            Err(CompareError::DuplicatePolicy(_))
        ));
    }
}
