//! Which policy a robot runs; the names are robot-node's `--policy` values.

use serde::{Deserialize, Serialize};

/// A robot's decision rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Policy {
    /// The learned GNN, exchanging messages with neighbours in range.
    Gnn,
    /// Sequential greedy over 1-hop neighbours' coverage sets.
    Decent,
    /// Own best primitive, no communication.
    Myopic,
    /// A uniformly random move.
    Random,
}

impl Policy {
    /// The name robot-node expects after `--policy`.
    pub fn as_str(self) -> &'static str {
        match self {
            Policy::Gnn => "gnn",
            Policy::Decent => "decent",
            Policy::Myopic => "myopic",
            Policy::Random => "random",
        }
    }
}

impl std::fmt::Display for Policy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}
