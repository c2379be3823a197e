//! One robot process: [`Sensor`] -> [`Policy`] (talking through a [`Radio`]) -> [`Actuator`].
//!
//! A robot sees only what its sensor reports and talks only to the robots within
//! communication range, so this crate never depends on the simulator: the simulated sensor is
//! one [`Sensor`] among others, and the same loop runs against a real one.
//!
//! - [`sensor`]: where readings come from (world-sim over iceoryx2, a sensor log), and the
//!   sensor log itself.
//! - [`team_clock`]: the steps of a team without a simulator.
//! - [`radio`]: neighbour messaging (iceoryx2, zenoh, in-process).
//! - [`neighbourhood`]: tagged exchanges with per-hop deadlines on top of a radio.
//! - [`policy`]: `gnn` (staged inference hop by hop), `decent`, `myopic`, `random`.
//! - [`safety`]: what stands between the policy and the actuator (geofence, separation,
//!   stale readings, lost links, the decision deadline).
//! - [`actuator`]: where the chosen primitive goes, with its timings.
//! - [`robot`]: the loop, and what each step cost.
//! - [`weights`]: pushed weights bundles, held until the team switches.
//! - [`ipc`]: the iceoryx2 sensor, radio, actuator and weights inbox.
//! - [`net`]: over zenoh, for a team spread over hosts: the radio to other hosts' robots,
//!   and the sensor, actuator and weights inbox of a robot on another host than world-sim.
//! - [`ros2`]: a robot inside a ROS 2 system: its pose and detections from ROS 2 topics, its
//!   goal and diagnostics to them.
//! - [`host_radio`]: iceoryx2 to the robot's own host, zenoh to the others, in one radio.
//! - [`cli`]: the process's arguments and entry point, hostable by another binary.

pub mod actuator;
pub mod cli;
pub mod decision_log;
pub mod host_radio;
pub mod ipc;
pub mod neighbourhood;
pub mod net;
pub mod policy;
pub mod radio;
pub mod robot;
pub mod ros2;
pub mod safety;
pub mod sensor;
pub mod team_clock;
pub mod weights;
mod world_link;

pub use actuator::{Actuator, ActuatorError};
pub use decision_log::DecisionLog;
pub use host_radio::HostRadio;
pub use neighbourhood::{Neighbourhood, StepTiming};
pub use policy::{Decision, Policy, PolicyError};
pub use radio::{InProcessNet, InProcessRadio, Radio, RadioError};
pub use robot::{Robot, RobotError, RunSummary};
pub use safety::SafetyStage;
pub use sensor::{ReplaySensor, ScriptedSensor, Sensed, Sensor, SensorError};
pub use team_clock::{ClockedSensor, TeamClock};
pub use weights::{PushedWeights, WeightsInbox, WeightsInboxError};
