//! The per-step record of a served episode: one JSON object per line, flushed per step so
//! that a crash loses at most the step in progress.
//!
//! `{"step", "covered", "greedy_covered", "missing": [ids], "late", "team_latency_us",
//!   "weights_version", "robots": [{"id", "decision_us", "compute_us", "wait_us",
//!   "weights_version", "neighbours", "missed", "first_contacts_missed"?, "staged_version"?,
//!   "rejected_version"?, "safety"?}], "closest_robots"?, "too_close"?, "outside"?,
//!   "actions": [primitive index per robot, missing ones 0]}`
//!
//! The step's `weights_version` is the one world-sim told the team to use (versions start
//! at 1, the weights every robot starts with; 0 in records written before versions were
//! recorded); each robot's is the one it decided with (0 for a policy without weights). See
//! `tracking::rollout`. The JSON Schemas of the lines and of the MCAP channels are generated
//! from these types ([`crate::schema`]): their doc comments are the schemas' descriptions.
//!
//! A line also carries `"time_unix_ns"` (when the observations went out) and `"world"`, the
//! world at the start of the step with its geometry (see [`WorldSnapshot`]), so that a record
//! is drawn and re-scored on its own, without the scenario: a record a real team wrote
//! renders the same way. Both are absent from records written before they existed.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use tracking::coverage::TargetIndex;
use tracking::graph::CommGraph;
use tracking::{Cell, CoverageTable, Geometry, Grid, MessagesSent, Primitive, RobotConfig, Rule};

/// What one robot reported at a step (times in microseconds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct RobotRecord {
    /// Robot id, 0..N.
    pub id: u32,
    /// Observation received to action sent.
    pub decision_us: f64,
    /// Time spent computing (features, network layers, planner).
    pub compute_us: f64,
    /// Time spent waiting for neighbours' messages.
    pub wait_us: f64,
    /// Of the decision, time the robot's thread was runnable but not running: queued for a
    /// CPU behind this host's other processes (absent from records before it was measured).
    #[serde(default)]
    pub runnable_us: f64,
    /// The weights version the robot decided with (0: a policy without weights).
    pub weights_version: u32,
    /// Neighbours within communication range.
    pub neighbours: u32,
    /// Neighbour messages that missed their hop deadline, first contacts apart.
    pub missed: u32,
    /// First contacts that missed their hop deadline (once per pair at most).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub first_contacts_missed: u32,
    /// A pushed weights version the robot validated and holds for the switch (absent: none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub staged_version: u32,
    /// The last pushed weights version the robot rejected (absent: none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub rejected_version: u32,
    /// Neighbour messages the robot sent in the step, by transport.
    #[serde(default)]
    pub sent: MessagesSent,
    /// The safety rules that decided the robot's primitive instead of its policy (absent:
    /// the policy's own choice; see docs/safety.md).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub safety: Vec<Rule>,
}

fn is_zero(v: &u32) -> bool {
    *v == tracking::rollout::NO_VERSION
}

/// One step of an episode, one line of the record: what the team covered, what the
/// centralized greedy covers on the same state, the executed actions, and the robots'
/// reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct StepRecord {
    /// Step number, from 0.
    pub step: u64,
    /// Distinct targets covered by the executed actions, `f(U)`.
    pub covered: usize,
    /// What the centralized greedy covers on the same state.
    pub greedy_covered: usize,
    /// Robots whose action missed the deadline; they stayed in place.
    pub missing: Vec<u32>,
    /// Actions of earlier steps that arrived during this one.
    pub late: u32,
    /// Observations published to the last action received, in microseconds.
    pub team_latency_us: f64,
    /// The weights version the team was told to decide with: from 1, the weights every
    /// robot starts with (0: a record from before versions were recorded).
    #[serde(default)]
    pub weights_version: u32,
    /// The robots that answered, ascending id.
    pub robots: Vec<RobotRecord>,
    /// Observations world-sim sent and actions it received in the step, by transport.
    #[serde(default)]
    pub messages: MessagesSent,
    /// The smallest distance between two robots during the step's moves (flown together,
    /// each straight at constant speed), in cells (absent: fewer than two robots, or a
    /// record from before it was measured).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closest_robots: Option<f32>,
    /// Pairs of robots that came closer than the scenario's minimum separation during the
    /// step's moves.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub too_close: u32,
    /// Robots whose move left the geofence (the area less its margin): the simulator stops
    /// them at the map's edge, a real robot would have flown out.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub outside: u32,
    /// The executed primitive of robot `i`: 0 stay, 1 up (`y - d_m`), 2 down, 3 left
    /// (`x - d_m`), 4 right (`tracking::Primitive`).
    pub actions: Vec<u8>,
    /// When the step's observations were published, in nanoseconds since the Unix epoch
    /// (0: not recorded).
    #[serde(default, skip_serializing_if = "is_zero_u64")]
    pub time_unix_ns: u64,
    /// The world at the start of the step (`None` in records from before it was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world: Option<WorldSnapshot>,
}

fn is_zero_u64(v: &u64) -> bool {
    *v == 0
}

/// Nominal time between steps of a record without times, in nanoseconds.
const NOMINAL_STEP_NS: u64 = 100_000_000;

impl StepRecord {
    /// When the step happened, as tools that order messages by time want it: nanoseconds
    /// since the Unix epoch, or `step x 100 ms` for a record without times.
    pub fn log_time_ns(&self) -> u64 {
        if self.time_unix_ns > 0 {
            self.time_unix_ns
        } else {
            self.step.saturating_mul(NOMINAL_STEP_NS)
        }
    }

    /// The executed primitives, or why an index is not one.
    pub fn primitives(&self) -> Result<Vec<Primitive>, String> {
        self.actions
            .iter()
            .enumerate()
            .map(|(i, &a)| {
                Primitive::from_index(a.into())
                    .ok_or_else(|| format!("actions[{i}] is {a}, not a primitive index (0..5)"))
            })
            .collect()
    }

    /// Checks what a reader relies on beyond the JSON's shape: primitive indices, and a world
    /// whose robots are the actions' and whose cells lie on its map.
    pub fn check(&self) -> Result<(), String> {
        self.primitives()?;
        if let Some(world) = &self.world {
            world.check()?;
            if world.robots.len() != self.actions.len() {
                return Err(format!(
                    "world has {} robots but actions has {} entries",
                    world.robots.len(),
                    self.actions.len()
                ));
            }
        }
        Ok(())
    }
}

/// The world at the start of a step, with the geometry that turns it into coverage: the map,
/// the sweep of a primitive, and the radio range. Flat, since it is the file's form; a
/// simulator's world has its `tracking::RobotConfig`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct WorldSnapshot {
    /// Width of the map, in cells.
    pub width: u32,
    /// Height of the map, in cells.
    pub height: u32,
    /// Cells flown by a moving primitive (`d_m`).
    pub move_length: u32,
    /// Cells the camera sees on each side of the flown segment.
    pub half_width: u32,
    /// Range of the radio (`r_c`).
    pub communication_range: f32,
    /// Robot `i`'s cell, `[x, y]`.
    pub robots: Vec<[i32; 2]>,
    /// Target `i`'s cell, `[x, y]`; a target's id is its index.
    pub targets: Vec<[i32; 2]>,
}

impl WorldSnapshot {
    /// The snapshot of a world with `config`'s map and ranges, its robots and its targets
    /// (target `i` has id `i`).
    pub fn new(config: &RobotConfig, robots: &[Cell], targets: &[Cell]) -> WorldSnapshot {
        let g = config.geometry;
        WorldSnapshot {
            width: g.grid.width,
            height: g.grid.height,
            move_length: g.move_length,
            half_width: g.half_width,
            communication_range: config.communication_range,
            robots: robots.iter().map(|c| [c.x, c.y]).collect(),
            targets: targets.iter().map(|c| [c.x, c.y]).collect(),
        }
    }

    /// The map and the sweep of a primitive.
    pub fn geometry(&self) -> Geometry {
        Geometry {
            grid: Grid::new(self.width, self.height),
            move_length: self.move_length,
            half_width: self.half_width,
        }
    }

    /// Robot `i`'s cell.
    pub fn robot_cells(&self) -> Vec<Cell> {
        self.robots.iter().map(|&[x, y]| Cell::new(x, y)).collect()
    }

    /// Target `i`'s cell.
    pub fn target_cells(&self) -> Vec<Cell> {
        self.targets.iter().map(|&[x, y]| Cell::new(x, y)).collect()
    }

    /// Every robot's five coverage sets; target ids are the snapshot's indices.
    pub fn coverage_table(&self) -> CoverageTable {
        CoverageTable::build(
            &self.geometry(),
            &self.robot_cells(),
            &TargetIndex::new(&self.target_cells(), self.height),
            self.targets.len(),
        )
    }

    /// The communication graph.
    pub fn graph(&self) -> CommGraph {
        CommGraph::new(&self.robot_cells(), self.communication_range)
    }

    fn check(&self) -> Result<(), String> {
        if self.width == 0 || self.height == 0 {
            return Err(format!("world map is {} x {}", self.width, self.height));
        }
        if !(self.communication_range.is_finite() && self.communication_range >= 0.0) {
            return Err(format!(
                "world communication_range is {}",
                self.communication_range
            ));
        }
        let grid = Grid::new(self.width, self.height);
        for (what, cells) in [("robots", &self.robots), ("targets", &self.targets)] {
            if let Some(i) = cells
                .iter()
                .position(|&[x, y]| !grid.contains(Cell::new(x, y)))
            {
                return Err(format!(
                    "world {what}[{i}] = {:?} is off the {} x {} map",
                    cells[i], self.width, self.height
                ));
            }
        }
        Ok(())
    }
}
