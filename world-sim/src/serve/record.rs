//! The per-step record of a served episode: one JSON object per line, flushed per step so
//! that a crash loses at most the step in progress.
//!
//! `{"step", "covered", "greedy_covered", "missing": [ids], "late", "team_latency_us",
//!   "weights_version", "robots": [{"id", "decision_us", "compute_us", "wait_us",
//!   "weights_version", "neighbours", "missed", "staged_version"?, "rejected_version"?}],
//!   "actions": [primitive index per robot, missing ones 0]}`
//!
//! The step's `weights_version` is the one world-sim told the team to use (0: each robot's
//! initial weights); each robot's is the one it decided with.

use serde::{Deserialize, Serialize};

/// What one robot reported at a step (times in microseconds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotRecord {
    pub id: u32,
    pub decision_us: f64,
    pub compute_us: f64,
    pub wait_us: f64,
    pub weights_version: u32,
    /// Neighbours within communication range.
    pub neighbours: u32,
    /// Neighbour messages that missed their hop deadline.
    pub missed: u32,
    /// A pushed weights version the robot validated and holds for the switch.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub staged_version: u32,
    /// The last pushed weights version the robot rejected.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub rejected_version: u32,
}

fn is_zero(v: &u32) -> bool {
    *v == 0
}

/// One line of the record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    pub step: u64,
    /// `f(U)` of the executed actions.
    pub covered: usize,
    /// What the centralized greedy covers on the same state.
    pub greedy_covered: usize,
    /// Robots whose action missed the deadline; they stayed in place.
    pub missing: Vec<u32>,
    /// Actions of earlier steps that arrived during this one.
    pub late: u32,
    /// Observations published -> last action received.
    pub team_latency_us: f64,
    /// The weights version the team was told to decide with (0: initial weights).
    #[serde(default)]
    pub weights_version: u32,
    /// The robots that answered, ascending id.
    pub robots: Vec<RobotRecord>,
    /// The executed primitive of every robot (index, see `tracking::Primitive`).
    pub actions: Vec<u8>,
}
