//! The evaluation: the GNN against the classical planners on shared random instances, or
//! over shared seeded episodes where each policy meets the states its own moves lead to.
//!
//! Evaluation runs the per-robot staged inference, the code each robot process runs, over
//! every robot's own features; `world_sim::compare` supplies the instances, the planners and
//! the tables, so the GNN's rows are computed exactly as every other row.

use crate::inputs::TeamInputs;
use crate::{WriteFileError, write_file};
use models::{Bundle, BundleError, FeatureConfig, StagedModel, argmax, simulate_team};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;
use tracking::graph::CommGraph;
use tracking::planner::PLANNERS;
use tracking::safety::{Steering, steer_team};
use tracking::{PolicyKind, Primitive, Rules};
use world_sim::compare::{
    Case, Classical, CompareError, CompareSpec, Decision, EpisodeSpec, Policy, Report, compare,
    compare_episodes,
};
use world_sim::{Scenario, ScenarioError};

/// The staged GNN as a [`Policy`].
///
/// Its time is one robot's share of the team's compute (feature extraction, MLP, combining
/// neighbours' vectors, head), the team's total divided by N: robots decide in parallel.
/// Waiting on the radio is not included; the runtime measures that.
pub struct GnnPolicy {
    name: String,
    model: Arc<StagedModel>,
    features: FeatureConfig,
    messages: Messages,
    /// The safety rules between each robot's choice and its motors, with the scenario's
    /// parameters: the geometric ones (`tracking::safety::steer_team`), as a team of
    /// robot-nodes flies them.
    safety: Rules,
}

/// How the GNN's robots decide in an evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GnnSetup {
    pub messages: Messages,
    /// The safety rules applied to their choices (none: the network's choices as they are,
    /// the paper's setting).
    pub safety: Rules,
}

/// Whether the GNN's robots talk: the team's communication graph, or none at all.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Messages {
    /// Neighbours within `r_c` exchange every hop, as in the runtime.
    #[default]
    Exchanged,
    /// Every message is cut: each robot decides from its own features alone (its neighbours
    /// still appear in them). What talking is worth is the difference.
    Cut,
}

impl GnnPolicy {
    pub fn new(name: impl Into<String>, bundle: &Bundle, messages: Messages) -> GnnPolicy {
        GnnPolicy {
            name: name.into(),
            model: Arc::new(StagedModel::new(bundle)),
            features: bundle.manifest().features,
            messages,
            safety: Rules::NONE,
        }
    }

    /// The same network, its choices passed through the safety rules `rules`.
    pub fn with_safety(self, rules: Rules) -> GnnPolicy {
        GnnPolicy {
            safety: rules,
            ..self
        }
    }
}

impl Policy for GnnPolicy {
    fn name(&self) -> &str {
        &self.name
    }

    fn decide(&mut self, case: &Case<'_>) -> Decision {
        let observations = case.world.observations(0);
        let start = Instant::now();
        let graph = match self.messages {
            Messages::Exchanged => case.graph.clone(),
            Messages::Cut => CommGraph::from_neighbours(vec![Vec::new(); case.graph.len()]),
        };
        let team = TeamInputs::from_observations(&observations, graph, &self.features);
        let targets: Vec<&[tracking::SensedTarget]> =
            observations.iter().map(|o| &o.targets[..]).collect();
        let logits = simulate_team(&self.model, &team.features, &targets, &team.graph)
            .expect("features have the model's width");
        let world = case.world;
        let chosen: Vec<Primitive> = logits.iter().map(|l| argmax(l)).collect();
        let actions = match self.safety.is_empty() {
            true => chosen,
            false => {
                let scores: Vec<[f32; Primitive::COUNT]> = logits
                    .iter()
                    .map(|l| l[..].try_into().expect("a score per primitive"))
                    .collect();
                let steering = Steering {
                    rules: self.safety,
                    config: &world.safety,
                    robot: &world.robot,
                };
                steer_team(steering, &observations, &chosen, Some(&scores))
                    .into_iter()
                    .map(|(primitive, _)| primitive)
                    .collect()
            }
        };
        let elapsed = start.elapsed();
        let robots = logits.len().max(1) as u32;
        Decision {
            actions,
            time: elapsed / robots,
        }
    }
}

/// An evaluation that could not run or be written.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error("loading the weights {}", path.display())]
    Weights {
        path: PathBuf,
        #[source]
        source: BundleError,
    },
    #[error("--trials must be at least 1")]
    NoTrials,
    #[error("--episodes and --steps must be at least 1")]
    NoEpisodes,
    #[error("--robots needs team sizes of at least 1")]
    NoTeamSizes,
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Compare(#[from] CompareError),
    #[error(transparent)]
    Planner(#[from] tracking::planner::NotAPlanner),
    #[error("the network `{name}` does not fit scenario `{scenario}`: {source}")]
    OtherRobots {
        name: String,
        scenario: String,
        #[source]
        source: models::features::FeatureConfigError,
    },
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    #[error(transparent)]
    Write(#[from] WriteFileError),
}

/// What `coordinator eval` compares.
#[derive(Clone, Debug)]
pub struct EvalSpec {
    pub weights: Option<PathBuf>,
    pub scenario: String,
    pub robots: Vec<usize>,
    pub trials: Trials,
    pub seed: u64,
    pub planners: Vec<PolicyKind>,
    pub setup: GnnSetup,
    pub json: Option<PathBuf>,
}

/// What every policy is played on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Trials {
    /// This many random instances per team size, one decision each.
    Instances(usize),
    /// This many seeded episodes of `steps` steps per team size (episode `e` seeded
    /// `seed + e`, as `launch --seed` seeds its one episode).
    Episodes { episodes: usize, steps: u64 },
}

/// The planners compared by default, the paper's: the optimum joins when every team is
/// small enough for it (`polished` only when asked for).
pub fn default_planners(robots: &[usize]) -> Vec<PolicyKind> {
    let small = robots.iter().all(|&n| n <= 10);
    PLANNERS
        .into_iter()
        .filter(|&p| p != PolicyKind::Polished && (small || p != PolicyKind::Optimum))
        .collect()
}

/// The bundle at `path`, or the one shipped for `scenario`'s robots.
pub fn load_bundle(path: Option<&Path>, scenario: &str) -> Result<Bundle, EvalError> {
    match path {
        Some(p) => Bundle::load(p).map_err(|source| EvalError::Weights {
            path: p.to_path_buf(),
            source,
        }),
        None => Ok(models::shipped_bundle(
            &Scenario::resolve(scenario)?.robot_config(1),
        )),
    }
}

/// `planners` and the GNN bundles `gnn` (named) on `trials` instances of each team size of
/// `scenario`; the GNN rows come right after greedy's, as in the paper's plots.
pub fn compare_with_gnn(
    scenario: &str,
    robots: &[usize],
    trials: usize,
    seed: u64,
    planners: &[PolicyKind],
    gnn: &[(&str, &Bundle)],
    setup: GnnSetup,
) -> Result<Report, EvalError> {
    let trials = Trials::Instances(trials);
    compare_policies(scenario, robots, trials, seed, planners, gnn, setup)
}

/// `planners` and the GNN bundles `gnn` (named) played on `trials` of each team size of
/// `scenario`; the GNN rows come right after greedy's.
pub fn compare_policies(
    scenario: &str,
    robots: &[usize],
    trials: Trials,
    seed: u64,
    planners: &[PolicyKind],
    gnn: &[(&str, &Bundle)],
    setup: GnnSetup,
) -> Result<Report, EvalError> {
    match trials {
        Trials::Instances(0) => return Err(EvalError::NoTrials),
        Trials::Episodes { episodes, steps } if episodes == 0 || steps == 0 => {
            return Err(EvalError::NoEpisodes);
        }
        _ => {}
    }
    if robots.is_empty() || robots.contains(&0) {
        return Err(EvalError::NoTeamSizes);
    }
    let resolved = Scenario::resolve(scenario)?;
    check_bundles(gnn, scenario, &resolved)?;
    let mut classical = planners
        .iter()
        .map(|&p| Classical::new(p))
        .collect::<Result<Vec<_>, _>>()?;
    let mut learned: Vec<GnnPolicy> = gnn
        .iter()
        .map(|(name, b)| GnnPolicy::new(*name, b, setup.messages).with_safety(setup.safety))
        .collect();
    let mut policies: Vec<&mut dyn Policy> = Vec::new();
    let mut learned_iter = learned.iter_mut();
    for c in classical.iter_mut() {
        let is_greedy = c.kind() == PolicyKind::Greedy;
        policies.push(c);
        if is_greedy {
            for l in learned_iter.by_ref() {
                policies.push(l);
            }
        }
    }
    for l in learned_iter {
        policies.push(l);
    }
    let progress = progress_bar(trials, robots.len(), policies.len());
    let on_progress = |done: usize, _| progress.set_position(done as u64);
    let report = match trials {
        Trials::Instances(trials) => {
            let spec = CompareSpec {
                scenario: resolved,
                scenario_name: scenario.to_owned(),
                robots: robots.to_vec(),
                trials,
                seed,
            };
            compare(&spec, &mut policies, on_progress)?
        }
        Trials::Episodes { episodes, steps } => {
            let spec = EpisodeSpec {
                scenario: resolved,
                scenario_name: scenario.to_owned(),
                robots: robots.to_vec(),
                episodes,
                steps,
                seed,
            };
            compare_episodes(&spec, &mut policies, on_progress)?
        }
    };
    progress.finish_and_clear();
    Ok(report)
}

/// Fails if a bundle's features were made for robots other than the scenario's; warns if it
/// was trained on another scenario.
fn check_bundles(
    gnn: &[(&str, &Bundle)],
    scenario: &str,
    resolved: &Scenario,
) -> Result<(), EvalError> {
    for (name, bundle) in gnn {
        bundle
            .manifest()
            .features
            .check_robots(&resolved.robot_config(1))
            .map_err(|source| EvalError::OtherRobots {
                name: (*name).to_owned(),
                scenario: scenario.to_owned(),
                source,
            })?;
        let training = &bundle.manifest().training;
        if !training.trained_on(&resolved.name) {
            tracing::warn!(
                "`{name}` was trained on scenario `{}`, not `{}`",
                training.scenario,
                resolved.name
            );
        }
    }
    Ok(())
}

/// The progress of a comparison of `policies` policies over `sizes` team sizes.
fn progress_bar(trials: Trials, sizes: usize, policies: usize) -> indicatif::ProgressBar {
    let (total, unit) = match trials {
        Trials::Instances(n) => (sizes * n, "instances"),
        Trials::Episodes { episodes, .. } => (sizes * episodes * policies, "episodes"),
    };
    indicatif::ProgressBar::new(total as u64).with_style(
        indicatif::ProgressStyle::with_template(&format!(
            "comparing [{{bar:40}}] {{pos}}/{{len}} {unit}, eta {{eta}}"
        ))
        .expect("a valid template")
        .progress_chars("=> "),
    )
}

/// `coordinator eval`: the GNN against the classical planners, its JSON written to
/// `spec.json`.
pub fn eval(spec: &EvalSpec) -> Result<Report, EvalError> {
    let bundle = load_bundle(spec.weights.as_deref(), &spec.scenario)?;
    let report = compare_policies(
        &spec.scenario,
        &spec.robots,
        spec.trials,
        spec.seed,
        &spec.planners,
        &[("gnn", &bundle)],
        spec.setup,
    )?;
    if let Some(path) = &spec.json {
        write_file(path, serde_json::to_string_pretty(&report)?.as_bytes())?;
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bundle_built_for_other_robots_is_refused() {
        let bundle = models::default_bundle();
        let err = compare_with_gnn(
            "paper-text",
            &[4],
            1,
            0,
            &[],
            &[("gnn", &bundle)],
            GnnSetup::default(),
        )
        .unwrap_err();
        assert!(
            matches!(&err, EvalError::OtherRobots { name, .. } if name == "gnn"),
            "{err}"
        );
        assert!(err.to_string().contains("paper-text"), "{err}");
    }

    #[test]
    fn cut_messages_decide_from_own_features_alone() {
        let bundle = models::default_bundle();
        let run = |messages| {
            let setup = GnnSetup {
                messages,
                ..GnnSetup::default()
            };
            compare_with_gnn("paper", &[20], 20, 3, &[], &[("gnn", &bundle)], setup)
                .unwrap()
                .rows[0]
                .mean_covered
        };
        let (talking, silent) = (run(Messages::Exchanged), run(Messages::Cut));
        assert!(talking != silent, "20 instances of 20 robots have links");
    }
}
