//! Weights without the simulator: a push that names the step from which the team switches
//! is validated, held, and used from that step on, by the robot alone; a signed push whose
//! switch step was changed on the way is rejected like a tampered bundle.

use nalgebra::Vector2;
use robot_node::policy::Gnn;
use robot_node::{
    InProcessNet, Neighbourhood, PushedWeights, Robot, ScriptedSensor, WeightsInbox,
    WeightsInboxError,
};
use std::time::Duration;
use tracking::{DetectedTarget, Detections, RobotConfig};

/// Delivers one push at the first poll, nothing after.
struct OnePush(Option<PushedWeights>);

impl WeightsInbox for OnePush {
    fn poll(&mut self) -> Result<Option<PushedWeights>, WeightsInboxError> {
        Ok(self.0.take())
    }
}

fn reading(step: u64) -> Detections {
    Detections {
        step,
        robot: 0,
        pose: Vector2::new(50.0, 50.0),
        robots: Vec::new(),
        targets: vec![DetectedTarget {
            id: 1,
            offset: Vector2::new(0.0, -10.0),
        }],
    }
}

/// The weights version robot 0 decided each of 10 steps with, given `push` and `key`.
fn versions(push: PushedWeights, key: Option<models::signing::TeamPublicKey>) -> Vec<u32> {
    let net = InProcessNet::new();
    let gnn = Gnn::new(&models::default_bundle(), &RobotConfig::PAPER).unwrap();
    let policy = match key {
        Some(key) => Box::new(gnn.with_team_key(key)) as Box<dyn robot_node::Policy>,
        None => Box::new(gnn),
    };
    let mut robot = Robot {
        id: 0,
        sensor: ScriptedSensor::new((0..10).map(reading)),
        actuator: Vec::new(),
        policy,
        hood: Neighbourhood::new(Box::new(net.radio(0)), Duration::from_millis(1)),
        config: RobotConfig::PAPER,
        safety: robot_node::SafetyStage::off(RobotConfig::PAPER),
        slow: None,
        weights: Some(Box::new(OnePush(Some(push)))),
        decisions: None,
        sensor_log: None,
    };
    robot.run().unwrap();
    robot.actuator.iter().map(|a| a.weights_version).collect()
}

fn push(switch_at: Option<u64>) -> PushedWeights {
    PushedWeights {
        version: 2,
        bytes: models::DEFAULT_BUNDLE.to_vec(),
        signature: None,
        switch_at,
    }
}

#[test]
fn a_push_naming_a_step_switches_the_robot_at_that_step() {
    assert_eq!(
        versions(push(Some(6)), None),
        [1, 1, 1, 1, 1, 1, 2, 2, 2, 2]
    );
    // Without a step and without world-sim, nothing announces a switch: the robot holds it.
    assert_eq!(versions(push(None), None), [1; 10]);
}

#[test]
fn the_signature_covers_the_switch_step() {
    let key = models::signing::TeamKey::from_secret([7; 32]);
    let mut signed = push(Some(4));
    signed.signature = Some(key.sign(&signed.signed_message()));
    assert_eq!(versions(signed.clone(), Some(key.public()))[4..], [2; 6]);
    let mut moved = signed;
    moved.switch_at = Some(2);
    assert_eq!(
        versions(moved, Some(key.public())),
        [1; 10],
        "a moved step is rejected"
    );
}
