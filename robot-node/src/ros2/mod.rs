//! A robot-node inside a ROS 2 system: its readings from ROS 2 topics, its decisions to them.
//!
//! With `--ros2` the robot is a ROS 2 node (`/robot_<id>/target_tracker` unless told)
//! speaking rmw_zenoh's wire ([`wire::ros2`]) on the team's zenoh session:
//!
//! | topic | type | direction |
//! |---|---|---|
//! | `<ns>/pose` | `geometry_msgs/msg/PoseStamped` | the robot's localization -> robot-node |
//! | `<ns>/detections` | `vision_msgs/msg/Detection3DArray` | its detector -> robot-node |
//! | `<ns>/goal` | `geometry_msgs/msg/PoseStamped` | robot-node -> the flight stack |
//! | `<ns>/primitive` | `std_msgs/msg/UInt8` | robot-node -> the flight stack |
//! | `/diagnostics` | `diagnostic_msgs/msg/DiagnosticArray` | robot-node -> monitoring |
//!
//! Steps are the team clock's slots: a reading belongs to the slot of its header stamp
//! ([`Ros2Sensor`]). The K-hop exchange between robots stays on the team's own transport.

mod actuator;
mod sensor;

pub use actuator::Ros2Actuator;
pub use sensor::Ros2Sensor;

use std::cell::Cell;
use std::rc::Rc;
use tracking::RobotId;
use wire::ros2::{NodeName, Participant};

/// The node name a robot-node takes in ROS 2, under its namespace.
pub const NODE_NAME: &str = "target_tracker";

/// The map frame unless told.
pub const DEFAULT_FRAME: &str = "map";

/// How a robot-node joins ROS 2 (`--ros2` and the flags beside it).
#[derive(clap::Args, Clone, Debug, Default, PartialEq)]
pub struct Ros2Args {
    /// Be a ROS 2 node: the pose and detections from ROS 2 topics, the goal and diagnostics
    /// to them, over zenoh as rmw_zenoh speaks it (see docs/ros2.md). Needs the team clock
    /// (--clock-epoch-ms, --clock-period-ms) and a zenoh router (--zenoh-connect).
    #[arg(long)]
    pub ros2: bool,
    /// The ROS domain (`ROS_DOMAIN_ID`).
    #[arg(long, value_name = "ID", default_value_t = 0, requires = "ros2")]
    pub ros_domain: u32,
    /// The node's namespace [default: /robot_<id>].
    #[arg(long, value_name = "NS", requires = "ros2")]
    pub ros_namespace: Option<String>,
    /// The map frame: poses, detections and goals are in it, one metre per cell.
    #[arg(long, value_name = "FRAME", default_value = DEFAULT_FRAME, requires = "ros2")]
    pub ros_frame: String,
    /// Stop at step T of the team clock, after slots 0..T (a robot started late plays fewer)
    /// [default: run until stopped].
    #[arg(long, value_name = "T", requires = "ros2")]
    pub ros_steps: Option<u64>,
}

impl Ros2Args {
    /// A ROS 2 node in domain `domain`, in the default namespace and frame, for `steps`.
    pub fn on(domain: u32, steps: Option<u64>) -> Ros2Args {
        Ros2Args {
            ros2: true,
            ros_domain: domain,
            ros_namespace: None,
            ros_frame: DEFAULT_FRAME.to_owned(),
            ros_steps: steps,
        }
    }

    /// These flags as a command line (none unless `--ros2`).
    pub fn to_args(&self) -> Vec<std::ffi::OsString> {
        let mut line = support::CommandLine::default();
        if self.ros2 {
            line.extend(["--ros2"]);
            line.flag("ros-domain", self.ros_domain.to_string());
            line.optional("ros-namespace", self.ros_namespace.as_ref());
            line.flag("ros-frame", &self.ros_frame);
            line.optional("ros-steps", self.ros_steps.map(|t| t.to_string()));
        }
        line.into_args()
    }

    /// The robot's node, its namespace checked as ROS names are.
    pub fn node(&self, robot: RobotId) -> Result<NodeName, &'static str> {
        let namespace = self
            .ros_namespace
            .clone()
            .unwrap_or_else(|| format!("/robot_{robot}"));
        let valid = namespace.starts_with('/')
            && (namespace == "/" || !namespace.ends_with('/'))
            && !namespace.contains("//")
            && namespace
                .split('/')
                .skip(1)
                .all(|part| !part.starts_with(|c: char| c.is_ascii_digit()))
            && namespace
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/');
        if !valid {
            return Err(
                "--ros-namespace must be a ROS namespace: `/`, or `/`-separated names of A-Z, a-z, 0-9 and `_`, none starting with a digit",
            );
        }
        if self.ros_frame.is_empty() {
            return Err("--ros-frame must name a frame");
        }
        Ok(NodeName {
            domain: self.ros_domain,
            namespace,
            name: NODE_NAME.to_owned(),
        })
    }
}

/// The robot's latest position in the map frame, as the sensor delivered it: where the
/// actuator's goal starts from.
pub type LatestPosition = Rc<Cell<Option<nalgebra::Vector2<f32>>>>;

/// The robot's ROS 2 sensor and actuator, sharing one participant, in a team of `team`.
pub fn connect(
    participant: Participant,
    robot: RobotId,
    team: u32,
    config: tracking::RobotConfig,
    args: &Ros2Args,
    clock: crate::TeamClock,
) -> Result<(Ros2Sensor, Ros2Actuator), wire::WireError> {
    let participant = Rc::new(participant);
    let latest = LatestPosition::default();
    let sensor = Ros2Sensor::new(
        Rc::clone(&participant),
        robot,
        team,
        &args.ros_frame,
        clock,
        args.ros_steps,
        Rc::clone(&latest),
    )?;
    let actuator = Ros2Actuator::new(participant, config, &args.ros_frame, latest)?;
    Ok((sensor, actuator))
}
