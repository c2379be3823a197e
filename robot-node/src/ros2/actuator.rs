//! The robot's decisions to ROS 2: the goal a flight stack flies to, the primitive's index,
//! and the robot's health.

use super::LatestPosition;
use crate::{Actuator, ActuatorError};
use std::rc::Rc;
use tracking::ActionReport;
use tracking::observation::detections::pose_cell;
use wire::ros2::message::{DiagnosticArray, PoseStamped, UInt8};
use wire::ros2::{Participant, RosPublisher, convert};

/// Publishes each decision on `<ns>/goal`, `<ns>/primitive` and `/diagnostics`.
pub struct Ros2Actuator {
    participant: Rc<Participant>,
    config: tracking::RobotConfig,
    frame: String,
    latest: LatestPosition,
    goal: RosPublisher<PoseStamped>,
    primitive: RosPublisher<UInt8>,
    diagnostics: RosPublisher<DiagnosticArray>,
}

impl Ros2Actuator {
    pub fn new(
        participant: Rc<Participant>,
        config: tracking::RobotConfig,
        frame: &str,
        latest: LatestPosition,
    ) -> Result<Ros2Actuator, wire::WireError> {
        Ok(Ros2Actuator {
            goal: participant.publisher("goal")?,
            primitive: participant.publisher("primitive")?,
            diagnostics: participant.publisher("/diagnostics")?,
            participant,
            config,
            frame: frame.to_owned(),
            latest,
        })
    }
}

impl Actuator for Ros2Actuator {
    fn act(&mut self, report: &ActionReport) -> Result<(), ActuatorError> {
        let now = support::unix_time_ns();
        if let Some(position) = self.latest.get() {
            let geometry = &self.config.geometry;
            let to = geometry.destination(pose_cell(position, geometry), report.primitive);
            let destination = nalgebra::Vector2::new(f64::from(to.x), f64::from(to.y));
            self.goal
                .put(&convert::goal(destination, &self.frame, now))?;
        }
        self.primitive.put(&UInt8 {
            data: report.primitive.index() as u8,
        })?;
        let node = self.participant.node().fully_qualified();
        self.diagnostics
            .put(&convert::diagnostics(&node, report, now))?;
        Ok(())
    }
}
