//! Robots driven by their own hardware instead of world-sim.
//!
//! Two robots, each in its own thread with its own iceoryx2 node, as two robot processes of
//! one host would be. Each has:
//! - a stand-in for its hardware ([`HardwareSensor`]): a localization fix (its pose in the
//!   area) and raw detections of the targets in its camera's reach and of the robots in
//!   sensing range, ids and offsets, nothing more; which primitive covers which target the
//!   robot computes itself from its configuration;
//! - the team clock: both are given the same epoch and period, and slot k is step k, so
//!   their messages match without anyone numbering the steps;
//! - a real radio: the iceoryx2 one, since the robots share a host (a robot on another host
//!   would use `robot_node::net::ZenohRadio`, or `HostRadio` for both);
//! - a stand-in motor interface ([`Motors`]) that flies the chosen primitive, moving the
//!   robot in the stand-in world its sensor reads.
//!
//! They run the decentralized greedy, so they exchange their coverage sets each step: the
//! robots start 6 cells apart, within communication range.
//!
//! Run: `cargo run -p robot-node --example custom_sensor`

use nalgebra::Vector2;
use robot_node::policy::Decent;
use robot_node::team_clock::TeamClock;
use robot_node::{Actuator, ActuatorError, Neighbourhood, Robot, Sensed, Sensor, SensorError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, SystemTime, UNIX_EPOCH};
use tracking::{ActionReport, DetectedTarget, Detections, RobotConfig, RobotId, SensedRobot};

/// What the devices of both robots look at: where the robots are and the targets on the
/// ground. A real robot has no such thing; its devices measure the world.
struct StandInWorld {
    poses: Vec<Vector2<f32>>,
    targets: Vec<Vector2<f32>>,
}

/// A robot's localization, range sensor and camera, read once per slot of the team clock.
struct HardwareSensor {
    robot: RobotId,
    world: Arc<Mutex<StandInWorld>>,
    clock: TeamClock,
    config: RobotConfig,
    slot: u64,
    slots: u64,
}

impl HardwareSensor {
    /// What the drivers report at this instant: a pose and raw detections.
    fn read_devices(&self) -> Detections {
        let world = self.world.lock().expect("the stand-in world");
        let pose = world.poses[self.robot as usize];
        let reach = tracking::observation::detections::reach(&self.config.geometry);
        let targets = world
            .targets
            .iter()
            .enumerate()
            .map(|(id, &t)| (id as u32, t - pose))
            .filter(|(_, d)| d.x.abs() <= reach && d.y.abs() <= reach)
            .map(|(id, offset)| DetectedTarget { id, offset })
            .collect();
        let robots = world
            .poses
            .iter()
            .enumerate()
            .filter(|&(id, _)| id as RobotId != self.robot)
            .map(|(id, &p)| (id as RobotId, p - pose))
            .filter(|(_, d)| d.norm() <= self.config.sensing_range)
            .map(|(id, offset)| SensedRobot { id, offset })
            .collect();
        Detections {
            step: self.slot,
            robot: self.robot,
            pose,
            robots,
            targets,
        }
    }
}

impl Sensor for HardwareSensor {
    fn next(&mut self) -> Result<Option<Sensed>, SensorError> {
        while self.slot < self.slots {
            // A real driver would trigger its devices at the slot's start.
            match self.clock.wait_for(self.slot) {
                Ok(()) => {
                    let detections = self.read_devices();
                    self.slot += 1;
                    return Ok(Some(Sensed::now(detections)));
                }
                Err(missed) => {
                    eprintln!("robot {}: {missed}", self.robot);
                    self.slot += 1;
                }
            }
        }
        Ok(None)
    }
}

/// A motor interface: flies the chosen primitive and keeps what each decision cost.
struct Motors {
    robot: RobotId,
    world: Arc<Mutex<StandInWorld>>,
    config: RobotConfig,
    reports: Vec<ActionReport>,
}

impl Actuator for Motors {
    fn act(&mut self, report: &ActionReport) -> Result<(), ActuatorError> {
        let mut world = self.world.lock().expect("the stand-in world");
        let pose = &mut world.poses[self.robot as usize];
        let (dx, dy) = report.primitive.direction();
        let d = self.config.geometry.move_length as f32;
        let grid = self.config.geometry.grid;
        pose.x = (pose.x + dx as f32 * d).clamp(0.0, (grid.width - 1) as f32);
        pose.y = (pose.y + dy as f32 * d).clamp(0.0, (grid.height - 1) as f32);
        println!(
            "robot {} step {}: {:?} ({} neighbour, {} messages sent, decided in {:?})",
            self.robot,
            report.step,
            report.primitive,
            report.neighbours,
            report.sent.local,
            report.decision
        );
        self.reports.push(*report);
        Ok(())
    }
}

/// Runs both robots for `slots` slots of `period`; returns each robot's action reports.
fn run_pair(run: &str, slots: u64, period: Duration) -> Vec<Vec<ActionReport>> {
    let run = wire::RunName::new(run).expect("a valid run name");
    let config = RobotConfig::paper(tracking::Grid::new(100, 100));
    let world = Arc::new(Mutex::new(StandInWorld {
        poses: vec![Vector2::new(30.0, 40.0), Vector2::new(36.0, 40.0)],
        targets: (0..60)
            .map(|i| Vector2::new((i * 37 % 100) as f32, (i * 53 % 100) as f32))
            .collect(),
    }));
    // Both robots are given the same epoch: half a second from now, time to start.
    let epoch_ms = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .expect("a clock after 1970")
        .as_millis() as u64
        + 500;
    let links = robot_node::ipc::Links {
        peers: vec![0, 1],
        kind: tracking::MessageKind::Coverage,
    };
    let robots: Vec<_> = (0..2)
        .map(|id| {
            let (run, world, links) = (run.clone(), Arc::clone(&world), links.clone());
            std::thread::spawn(move || {
                let clock = TeamClock::new(epoch_ms, period, 0.2).expect("a valid clock");
                let grace = clock.skew();
                let radio = robot_node::ipc::connect_radio(&run, id, Some(&links))
                    .expect("the robot's iceoryx2 radio");
                let mut robot = Robot {
                    id,
                    sensor: HardwareSensor {
                        robot: id,
                        world: Arc::clone(&world),
                        clock,
                        config,
                        slot: 0,
                        slots,
                    },
                    actuator: Motors {
                        robot: id,
                        world,
                        config,
                        reports: Vec::new(),
                    },
                    policy: Box::new(Decent { robot: config }),
                    hood: Neighbourhood::new(Box::new(radio), Duration::from_millis(20))
                        .with_first_hop_grace(grace),
                    config,
                    safety: robot_node::SafetyStage::paper(config),
                    slow: None,
                    weights: None,
                    decisions: None,
                    sensor_log: None,
                };
                robot.run().expect("the robot runs its slots");
                robot.actuator.reports
            })
        })
        .collect();
    let reports = robots
        .into_iter()
        .map(|r| r.join().expect("a robot thread"))
        .collect();
    let _ = wire::cleanup_run(&run);
    reports
}

fn main() {
    let run = format!("custom-sensor-{}", std::process::id());
    let reports = run_pair(&run, 10, Duration::from_millis(100));
    for (id, r) in reports.iter().enumerate() {
        eprintln!("robot {id}: {} decisions", r.len());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_robots_on_the_team_clock_talk_and_fly() {
        let run = format!("custom-sensor-test-{}", std::process::id());
        let slots = 10;
        let reports = run_pair(&run, slots, Duration::from_millis(100));
        for (id, r) in reports.iter().enumerate() {
            // A slot may be missed on a loaded machine (said on stderr), never played twice.
            let steps: Vec<u64> = r.iter().map(|a| a.step).collect();
            assert!(
                steps.windows(2).all(|w| w[0] < w[1]),
                "robot {id}: {steps:?}"
            );
            assert!(steps.iter().all(|&s| s < slots));
            assert!(!steps.is_empty(), "robot {id} decided");
        }
        // They start 6 cells apart: the first step they both play, they talk.
        let first = reports[0][0];
        assert_eq!(first.neighbours, 1);
        assert!(first.sent.local > 0, "{first:?}");
    }
}
