//! The shared domain of decentralized multi-robot target tracking.
//!
//! Everything that both the simulated world and a real robot need lives here: the motion
//! [`Primitive`]s, the grid [`geometry`], the [`CoverageSet`]s a primitive sweeps, the
//! [`Detections`] a robot's sensors report, the [`Observation`] a robot makes of them and
//! their validation, the [`ActionReport`] a robot
//! sends, the [`NeighbourMessage`]s neighbours exchange, the communication [`graph`], the
//! [`safety`] rules between a policy's choice and the motors, and the submodular
//! [`planner`]s that choose one primitive per robot.
//!
//! The crate knows nothing about learning and nothing about transport: it is plain data and
//! algorithms with no I/O, so that the simulator, the data set, the evaluation and the robot
//! runtime all call the same code, and every transport converts to and from the same types.

pub mod action;
pub mod coverage;
pub mod geometry;
pub mod graph;
pub mod message;
pub mod observation;
pub mod planner;
pub mod policy;
pub mod primitive;
pub mod robot_config;
pub mod rollout;
pub mod safety;

pub use action::{ActionReport, MessagesSent};
pub use coverage::{CoverCounts, CoverageSet, CoverageTable, CoveredTargets};
pub use geometry::{Cell, Geometry, Grid, Rect};
pub use message::{
    Control, CoverageMessage, GnnMessage, IntentMessage, MessageKind, NeighbourMessage, Tag,
};
pub use observation::{
    DetectedTarget, Detections, Observation, Reading, SensedRobot, SensedTarget,
};
pub use policy::PolicyKind;
pub use primitive::{Action, Primitive};
pub use robot_config::RobotConfig;
pub use safety::{Rule, Rules, SafetyConfig, SafetyCounts};

/// Index of a robot in its team, `0..N`.
pub type RobotId = u32;

/// Index of a target in its world, `0..M`. Stable across the steps of an episode, so that
/// robots can tell whether two of them see the same target.
pub type TargetId = u32;
