//! Bad sensor data at the `Sensor` boundary: every policy keeps deciding, no panic.
//!
//! The script feeds, between good readings: non-finite robot and target offsets, far more
//! robots and targets than the wire holds, a pose off the area, detections far beyond any
//! sensor's reach, a pose that is not a number, the observer listed as its own neighbour,
//! and steps that repeat or go backwards. What cannot be repaired is skipped; everything
//! else reaches the policy repaired.

use nalgebra::Vector2;
use robot_node::policy::{Decent, Gnn, Myopic};
use robot_node::{InProcessNet, Neighbourhood, Policy, Robot, ScriptedSensor};
use std::time::Duration;
use tracking::ActionReport;
use tracking::{DetectedTarget, Detections, Observation, SensedRobot};
use wire::{MAX_SENSED_ROBOTS, MAX_SENSED_TARGETS};

const ME: u32 = 3;

fn good(step: u64) -> Detections {
    Detections {
        step,
        robot: ME,
        pose: Vector2::new(50.0, 50.0),
        robots: vec![SensedRobot {
            id: 1,
            offset: Vector2::new(4.0, -2.0),
        }],
        targets: (0..6)
            .map(|i| DetectedTarget {
                id: i,
                offset: Vector2::new(i as f32 * 5.0 - 15.0, 1.0),
            })
            .collect(),
    }
}

/// The script, and the steps a robot must decide on (the admissible ones).
fn script() -> (Vec<Detections>, Vec<u64>) {
    let mut non_finite = good(1);
    non_finite.robots.push(SensedRobot {
        id: 2,
        offset: Vector2::new(f32::NAN, 0.0),
    });
    non_finite.targets.push(DetectedTarget {
        id: 50,
        offset: Vector2::new(f32::INFINITY, f32::NEG_INFINITY),
    });

    let mut crowded = good(2);
    crowded.robots = (0..MAX_SENSED_ROBOTS as u32 + 40)
        .map(|id| SensedRobot {
            id,
            offset: Vector2::new((id % 17) as f32 - 8.0, (id % 13) as f32 - 6.0),
        })
        .collect();
    crowded.targets = (0..MAX_SENSED_TARGETS as u32 * 2)
        .map(|id| DetectedTarget {
            id,
            offset: Vector2::new((id % 23) as f32 - 11.0, (id % 19) as f32 - 9.0),
        })
        .collect();

    let mut off_area = good(3);
    off_area.pose = Vector2::new(-30.0, 98.0);

    let mut far = good(4);
    far.robots[0].offset = Vector2::new(1e6, 0.0);
    for t in &mut far.targets {
        t.offset = Vector2::new(-1e9, 3e8);
    }

    let mut lost = good(5);
    lost.pose = Vector2::new(f32::NAN, 10.0);

    let backwards = good(1);
    let repeated = good(4);
    let readings = vec![
        good(0),
        non_finite,
        crowded,
        off_area,
        far,
        lost,
        backwards,
        repeated,
        good(7),
    ];
    (readings, vec![0, 1, 2, 3, 4, 7])
}

/// A decision log the test can read back after the robot wrote it.
#[derive(Clone, Default)]
struct SharedLog(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);

impl std::io::Write for SharedLog {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(bytes);
        Ok(bytes.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn run(policy: Box<dyn Policy>) -> Vec<ActionReport> {
    run_logged(policy).0
}

/// The robot's actions on the script, and its decision log (one JSON value per decision).
fn run_logged(policy: Box<dyn Policy>) -> (Vec<ActionReport>, Vec<serde_json::Value>) {
    let (readings, _) = script();
    let log = SharedLog::default();
    let net = InProcessNet::new();
    let mut robot = Robot {
        id: ME,
        sensor: ScriptedSensor::new(readings.into_iter()),
        actuator: Vec::new(),
        policy,
        hood: Neighbourhood::new(Box::new(net.radio(ME)), Duration::from_millis(1)),
        config: tracking::RobotConfig::PAPER,
        safety: robot_node::SafetyStage::off(tracking::RobotConfig::PAPER),
        slow: None,
        weights: None,
        decisions: Some(robot_node::DecisionLog::new(log.clone())),
        sensor_log: None,
    };
    let summary = robot.run().expect("bad readings never stop a robot");
    assert_eq!(summary.policy_errors, 0);
    let text = String::from_utf8(log.0.lock().unwrap().clone()).unwrap();
    let decisions = text
        .lines()
        .map(|l| serde_json::from_str(l).expect("a decision line"))
        .collect();
    (robot.actuator, decisions)
}

fn assert_decides_on_every_admissible_step(policy: Box<dyn Policy>) {
    let (_, expected) = script();
    let steps: Vec<u64> = run(policy).iter().map(|r| r.step).collect();
    assert_eq!(steps, expected);
}

#[test]
fn myopic_keeps_deciding_through_bad_readings() {
    assert_decides_on_every_admissible_step(Box::new(Myopic));
}

#[test]
fn decent_keeps_deciding_through_bad_readings() {
    assert_decides_on_every_admissible_step(Box::new(Decent {
        robot: tracking::RobotConfig::PAPER,
    }));
}

#[test]
fn gnn_keeps_deciding_through_bad_readings() {
    let gnn = || Gnn::new(&models::default_bundle(), &tracking::RobotConfig::PAPER).unwrap();
    assert_decides_on_every_admissible_step(Box::new(gnn()));
    // A NaN that reached the network would give NaN logits, whose argmax falls back to stay
    // and looks like a decision: the logits themselves must be finite.
    let (_, decisions) = run_logged(Box::new(gnn()));
    assert_eq!(decisions.len(), script().1.len());
    for d in &decisions {
        let logits = d["logits"].as_array().expect("gnn logs its logits");
        assert_eq!(logits.len(), 5);
        for l in logits {
            let l = l.as_f64().unwrap_or(f64::NAN);
            assert!(l.is_finite(), "step {}: logit {l}", d["step"]);
        }
    }
}

/// A user's own sensor, written against the `Sensor` trait alone: it validates nothing.
struct RawSensor(std::vec::IntoIter<Detections>);

impl robot_node::Sensor for RawSensor {
    fn next(&mut self) -> Result<Option<robot_node::Sensed>, robot_node::SensorError> {
        Ok(self.0.next().map(robot_node::Sensed::now))
    }
}

/// A policy that keeps what it was shown.
struct Witness(std::rc::Rc<std::cell::RefCell<Vec<Observation>>>);

impl Policy for Witness {
    fn decide(
        &mut self,
        obs: &Observation,
        _: &mut Neighbourhood,
    ) -> Result<robot_node::Decision, robot_node::PolicyError> {
        self.0.borrow_mut().push(obs.clone());
        Ok(robot_node::Decision::of(tracking::Primitive::Stay))
    }
}

#[test]
fn a_custom_sensor_gets_the_same_repairs_and_step_rules() {
    let (mut readings, expected) = script();
    let mut foreign = good(5);
    foreign.robot = ME + 1;
    readings.insert(4, foreign);
    let mut self_listed = good(8);
    self_listed.robots.push(SensedRobot {
        id: ME,
        offset: Vector2::new(1.0, 1.0),
    });
    readings.push(self_listed);
    let seen = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
    let net = InProcessNet::new();
    let mut robot = Robot {
        id: ME,
        sensor: RawSensor(readings.into_iter()),
        actuator: Vec::new(),
        policy: Box::new(Witness(std::rc::Rc::clone(&seen))),
        hood: Neighbourhood::new(Box::new(net.radio(ME)), Duration::from_millis(1)),
        config: tracking::RobotConfig::PAPER,
        safety: robot_node::SafetyStage::off(tracking::RobotConfig::PAPER),
        slow: None,
        weights: None,
        decisions: None,
        sensor_log: None,
    };
    robot.run().expect("bad readings never stop a robot");
    let seen = seen.borrow();
    let steps: Vec<u64> = seen.iter().map(|o| o.step).collect();
    let mut want = expected;
    want.push(8);
    assert_eq!(steps, want, "another robot's and old steps are skipped");
    for obs in seen.iter() {
        assert_eq!(obs.robot, ME);
        assert!(
            obs.robots
                .iter()
                .all(|r| r.id != ME && r.offset.x.is_finite())
        );
        assert!(obs.robots.iter().all(|r| r.offset.y.is_finite()));
        assert!(
            obs.targets
                .iter()
                .all(|t| t.offset.x.is_finite() && t.offset.y.is_finite())
        );
        assert!(
            obs.targets
                .iter()
                .all(|t| t.primitives != 0 && t.primitives < 1 << 5)
        );
    }
    let at = |step| seen.iter().find(|o| o.step == step).unwrap();
    assert_eq!(
        at(8).robots.len(),
        1,
        "the observer is not its own neighbour"
    );
    assert_eq!(at(0).targets.len(), 6);
    assert!(
        at(4).targets.is_empty() && at(4).robots.is_empty(),
        "detections beyond any reach are dropped"
    );
    // Off the area, the robot is moved to its nearest cell, (0, 98): the targets to its left
    // are off the area and no sweep covers them.
    assert!(!at(3).targets.is_empty() && at(3).targets.len() < 6);
}

/// `robot-node --replay` on `text` as robot `ME`: its exit code and stdout.
fn replay(name: &str, text: &str) -> (Option<i32>, String) {
    let path = std::env::temp_dir().join(format!("replay-{}-{name}.jsonl", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let run = format!("replay-{}-{name}", std::process::id());
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_robot-node"))
        .args([
            "--run",
            &run,
            "--id",
            &ME.to_string(),
            "--policy",
            "myopic",
            "--replay",
        ])
        .arg(&path)
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&path);
    let _ = wire::cleanup_run(&wire::RunName::new(&run).unwrap());
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stdout).into_owned(),
    )
}

#[test]
fn a_replay_without_a_valid_line_of_the_robot_is_bad_input() {
    let (code, out) = replay("garbage", "not json\n{\"also\": \"not a reading\"}\n");
    assert_eq!(code, Some(2));
    assert!(out.is_empty());
    let other_robot = serde_json::to_string(&Detections {
        robot: 1,
        ..good(0)
    })
    .unwrap();
    assert_eq!(replay("other", &format!("{other_robot}\n")).0, Some(2));
    let own = serde_json::to_string(&good(0)).unwrap();
    let (code, out) = replay("good", &format!("not json\n{own}\n"));
    assert_eq!(code, Some(0));
    assert_eq!(out.lines().count(), 1, "one action for the one valid line");
}
