//! The shared domain of decentralized multi-robot target tracking.
//!
//! Everything that both the simulated world and a real robot need lives here: the motion
//! [`Primitive`]s, the grid [`geometry`], the [`CoverageSet`]s a primitive sweeps, the
//! [`Observation`] a robot's sensors report, the communication [`graph`], and the
//! submodular [`planner`]s that choose one primitive per robot.
//!
//! The crate knows nothing about learning: it is plain data and algorithms, so that the
//! simulator, the data set, the evaluation and the robot runtime all call the same code. The
//! one piece of transport, [`wire`], is here for the same reason: every process of a run
//! speaks the same payloads and service names.

pub mod coverage;
pub mod geometry;
pub mod graph;
pub mod observation;
pub mod planner;
pub mod primitive;
pub mod wire;

pub use coverage::{CoverageSet, CoverageTable, CoveredTargets};
pub use geometry::{Cell, Geometry, Grid, Rect};
pub use observation::{Observation, SensedRobot, SensedTarget};
pub use primitive::{Action, Primitive};

/// Index of a robot in its team, `0..N`.
pub type RobotId = u32;

/// Index of a target in its world, `0..M`. Stable across the steps of an episode, so that
/// robots can tell whether two of them see the same target.
pub type TargetId = u32;
