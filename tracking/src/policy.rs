//! The registry of decision rules: every way this project chooses primitives, by its one
//! name, with what it needs.
//!
//! The classical planners, the robot runtime and the launcher all name policies through
//! [`PolicyKind`], so a name means the same thing on every command line, in every launch file
//! and in every report.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// A decision rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PolicyKind {
    /// Exact optimum by branch and bound (the paper's Opt).
    Optimum,
    /// Centralized lazy greedy, the expert (the paper's Centrl-gre).
    Greedy,
    /// Greedy improved by local search until no robot alone can add a target.
    Polished,
    /// Decentralized greedy over 1-hop neighbourhoods (the paper's Decent-gre).
    Decent,
    /// Each robot its own best primitive, no communication.
    Myopic,
    /// A uniformly random move (the paper's Rand).
    Random,
    /// The learned graph neural network.
    Gnn,
}

impl PolicyKind {
    pub const ALL: [PolicyKind; 7] = [
        PolicyKind::Optimum,
        PolicyKind::Greedy,
        PolicyKind::Polished,
        PolicyKind::Decent,
        PolicyKind::Myopic,
        PolicyKind::Random,
        PolicyKind::Gnn,
    ];

    /// The name on command lines, in launch files and in reports.
    pub fn name(self) -> &'static str {
        match self {
            PolicyKind::Optimum => "optimum",
            PolicyKind::Greedy => "greedy",
            PolicyKind::Polished => "polished",
            PolicyKind::Decent => "decent",
            PolicyKind::Myopic => "myopic",
            PolicyKind::Random => "random",
            PolicyKind::Gnn => "gnn",
        }
    }

    /// Whether a robot running it exchanges messages with its neighbours.
    pub fn communicates(self) -> bool {
        matches!(self, PolicyKind::Decent | PolicyKind::Gnn)
    }

    /// Whether it needs a trained weights bundle.
    pub fn needs_weights(self) -> bool {
        self == PolicyKind::Gnn
    }

    /// Whether one robot can run it from its own observation and its neighbours' messages;
    /// the others need the whole team's coverage sets at once.
    pub fn runs_on_a_robot(self) -> bool {
        !matches!(
            self,
            PolicyKind::Optimum | PolicyKind::Greedy | PolicyKind::Polished
        )
    }

    /// The policies one robot can run, in registry order.
    pub fn on_a_robot() -> impl Iterator<Item = PolicyKind> + Clone {
        PolicyKind::ALL.into_iter().filter(|k| k.runs_on_a_robot())
    }

    /// Whether it is one of the classical planners (`tracking::planner`), not learned.
    pub fn is_planner(self) -> bool {
        !self.needs_weights()
    }

    /// The names of `kinds`, for error messages.
    pub fn names(kinds: impl IntoIterator<Item = PolicyKind>) -> String {
        kinds
            .into_iter()
            .map(PolicyKind::name)
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl fmt::Display for PolicyKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not one of [`PolicyKind::ALL`].
#[derive(Debug, thiserror::Error)]
#[error("unknown policy `{0}` (expected one of {all})", all = PolicyKind::names(PolicyKind::ALL))]
pub struct UnknownPolicy(pub String);

impl FromStr for PolicyKind {
    type Err = UnknownPolicy;

    fn from_str(s: &str) -> Result<PolicyKind, UnknownPolicy> {
        PolicyKind::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| UnknownPolicy(s.to_owned()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_properties_are_consistent() {
        for kind in PolicyKind::ALL {
            assert_eq!(kind.name().parse::<PolicyKind>().unwrap(), kind);
            if kind.needs_weights() {
                assert!(kind.runs_on_a_robot() && !kind.is_planner());
            }
        }
        assert_eq!(
            PolicyKind::names(PolicyKind::on_a_robot()),
            "decent, myopic, random, gnn"
        );
        assert!("opt".parse::<PolicyKind>().is_err());
    }
}
