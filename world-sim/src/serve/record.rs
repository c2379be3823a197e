//! The per-step record of a served episode: one JSON object per line, flushed per step so
//! that a crash loses at most the step in progress.
//!
//! `{"step", "covered", "greedy_covered", "missing": [ids], "late", "team_latency_us",
//!   "robots": [{"id", "decision_us", "compute_us", "wait_us", "weights_version",
//!   "neighbours", "missed"}], "actions": [primitive index per robot, missing ones 0]}`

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
    /// The robots that answered, ascending id.
    pub robots: Vec<RobotRecord>,
    /// The executed primitive of every robot (index, see `tracking::Primitive`).
    pub actions: Vec<u8>,
}
