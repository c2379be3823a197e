//! The world of multi-robot target tracking: scenarios, instances, how the world moves, and
//! what robots' sensors report of it; the episodes it serves, recorded in the `episode`
//! crate's record.
//!
//! This crate is the truth that robots cannot see. It knows nothing of learning: the
//! policies that consume its observations live elsewhere.

pub mod cli;
pub mod compare;
pub mod instance;
pub mod safety_truth;
pub mod scenario;
mod sensing;
pub mod serve;
pub mod world;

pub use instance::{Instance, InstanceError};
pub use scenario::{Scenario, ScenarioError};
pub use world::World;
