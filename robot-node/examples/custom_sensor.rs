//! A robot whose observations come from its own hardware instead of world-sim.
//!
//! `HardwareSensor` stands in for a driver: it turns (here: synthetic) range and camera
//! readings into an [`Observation`]. The rest of the robot is unchanged: the same policy,
//! neighbourhood and loop, with actions printed as JSON lines.
//!
//! Run: `cargo run -p robot-node --example custom_sensor`

use nalgebra::Vector2;
use robot_node::actuator::JsonLinesActuator;
use robot_node::policy::Myopic;
use robot_node::{InProcessNet, Neighbourhood, Robot, Sensed, Sensor, SensorError};
use std::time::{Duration, Instant};
use tracking::{Observation, SensedRobot, SensedTarget};

/// A stand-in for a range sensor and a down-facing camera.
struct HardwareSensor {
    step: u64,
    steps: u64,
}

impl HardwareSensor {
    /// What a driver would read from the devices at this instant.
    fn read_devices(&self) -> Observation {
        let t = self.step as f32;
        Observation {
            step: self.step,
            robot: 0,
            robots: vec![SensedRobot {
                id: 1,
                offset: Vector2::new(15.0, -t),
            }],
            targets: vec![
                SensedTarget {
                    id: 7,
                    offset: Vector2::new(0.0, -12.0),
                    // Covered by staying (bit 0) and by moving up (bit 1).
                    primitives: 0b00011,
                },
                SensedTarget {
                    id: 8,
                    offset: Vector2::new(14.0, t),
                    primitives: 0b10000,
                },
                SensedTarget {
                    id: 9,
                    offset: Vector2::new(16.0, 2.0),
                    primitives: 0b10000,
                },
            ],
        }
    }
}

impl Sensor for HardwareSensor {
    fn next(&mut self) -> Result<Option<Sensed>, SensorError> {
        if self.step == self.steps {
            return Ok(None);
        }
        // A real driver blocks here until the next frame.
        let observation = self.read_devices();
        self.step += 1;
        Ok(Some(Sensed {
            observation,
            received: Instant::now(),
            // No team-wide weights switch outside a world-sim run.
            weights_version: 0,
        }))
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let net = InProcessNet::new();
    let mut robot = Robot {
        id: 0,
        sensor: HardwareSensor { step: 0, steps: 3 },
        actuator: JsonLinesActuator(std::io::stdout().lock()),
        policy: Box::new(Myopic),
        hood: Neighbourhood::new(Box::new(net.radio(0)), Duration::from_millis(10)),
        config: tracking::RobotConfig::PAPER,
        slow: None,
        weights: None,
        decisions: None,
    };
    let summary = robot.run()?;
    eprintln!("{} steps", summary.steps);
    Ok(())
}
