//! `coordinator eval`'s arguments, turned into what [`crate::eval`] compares.

use super::CliError;
use crate::eval::{EvalSpec, GnnSetup, Messages, Trials, default_planners};
use std::path::PathBuf;
use tracking::Rules;

#[derive(clap::Args)]
pub struct EvalArgs {
    /// A weights bundle written by `coordinator train` (default: the shipped bundle).
    #[arg(long)]
    weights: Option<PathBuf>,
    /// A preset name (paper, paper-text) or a scenario TOML file.
    #[arg(long, default_value = "paper")]
    scenario: String,
    /// Team sizes, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "20,30,40,50,100")]
    robots: Vec<usize>,
    /// Random instances per team size (static mode; ignored with --episodes).
    #[arg(long, default_value_t = 1000)]
    trials: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Play every policy over this many seeded episodes per team size instead (episode e
    /// seeded `seed + e`, as `launch --seed` seeds its one): each meets the states its own
    /// moves lead to, scored against greedy on those states.
    #[arg(long, value_name = "E", requires = "steps")]
    episodes: Option<usize>,
    /// Steps per episode (with --episodes).
    #[arg(long, value_name = "T", requires = "episodes")]
    steps: Option<u64>,
    /// Classical planners to compare with (default: greedy, decent, myopic, random, and optimum
    /// when every team has at most 10 robots).
    #[arg(long, value_delimiter = ',')]
    planners: Option<Vec<String>>,
    /// Cut every GNN message: each robot decides from its own features alone, which
    /// measures what talking is worth (the classical planners are unchanged).
    #[arg(long)]
    cut_messages: bool,
    /// Pass the GNN's choices through these safety rules, with the scenario's parameters, as
    /// a robot-node flies them: on, off, or a list of geofence, separation (the rules that
    /// need a clock, stale, lost-links and deadline, are the runtime's; see docs/safety.md).
    #[arg(long, value_name = "RULES", default_value_t = Rules::NONE)]
    safety: Rules,
    /// Also write the report as JSON (the schema of `world-sim compare --json`).
    #[arg(long)]
    json: Option<PathBuf>,
}

impl EvalArgs {
    pub(super) fn into_spec(self) -> Result<EvalSpec, CliError> {
        let planners = match self.planners {
            Some(names) => names
                .iter()
                .map(|n| tracking::planner::parse_planner(n))
                .collect::<Result<Vec<_>, _>>()?,
            None => default_planners(&self.robots),
        };
        Ok(EvalSpec {
            weights: self.weights,
            scenario: self.scenario,
            robots: self.robots,
            setup: GnnSetup {
                messages: if self.cut_messages {
                    Messages::Cut
                } else {
                    Messages::Exchanged
                },
                safety: self.safety,
            },
            trials: match (self.episodes, self.steps) {
                (Some(episodes), Some(steps)) => Trials::Episodes { episodes, steps },
                _ => Trials::Instances(self.trials),
            },
            seed: self.seed,
            planners,
            json: self.json,
        })
    }
}
