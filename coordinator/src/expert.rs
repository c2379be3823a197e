//! The expert the network imitates.
//!
//! Data sets and DAgger store greedy's labels (the paper's expert). Training can learn
//! instead from greedy's choices improved by local search ([`tracking::planner::polish`]):
//! a joint choice no robot alone can improve, which covers at least as much as greedy's.
//! Coverage ratios stay against greedy either way, so they compare across experts; accuracy
//! is against the labels learned.

use serde::Serialize;
use tracking::{CoverageTable, Primitive, planner};

/// Which labels the network learns from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Expert {
    /// Centralized greedy, the paper's expert: the labels as stored.
    #[default]
    Greedy,
    /// Greedy's choices, then every robot in turn to its best primitive with the others
    /// held, until none can add a target.
    Polished,
}

impl Expert {
    /// This expert's labels of a team whose greedy labels are `greedy`.
    pub fn labels(self, table: &CoverageTable, greedy: &[Primitive]) -> Vec<Primitive> {
        let mut labels = greedy.to_vec();
        if self == Expert::Polished {
            planner::polish(table, &mut labels);
        }
        labels
    }
}
