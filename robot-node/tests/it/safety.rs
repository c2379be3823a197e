//! The safety layer between a policy and the actuator, one rule at a time: each test fails
//! with its rule off (it runs both ways and checks the difference).

use nalgebra::Vector2;
use robot_node::{
    Decision, InProcessNet, Neighbourhood, Policy, PolicyError, Robot, SafetyStage, Sensed, Sensor,
    SensorError,
};
use std::time::Duration;
use tracking::{
    ActionReport, Detections, MessageKind, Observation, Primitive, Reading, RobotConfig, Rule,
    Rules, SafetyConfig, SensedRobot,
};

/// A policy that always chooses `primitive`, after `delay` from step 1 on.
struct Always {
    primitive: Primitive,
    delay: Duration,
    talks: bool,
}

impl Policy for Always {
    fn decide(
        &mut self,
        obs: &Observation,
        hood: &mut Neighbourhood,
    ) -> Result<Decision, PolicyError> {
        if obs.step > 0 {
            std::thread::sleep(self.delay);
        }
        if self.talks {
            let near = robot_node::policy::neighbours(obs, RobotConfig::PAPER.communication_range);
            let message = tracking::NeighbourMessage::Coverage(tracking::CoverageMessage {
                step: obs.step,
                sender: obs.robot,
                targets: Vec::new(),
            });
            hood.exchange(&near, message)?;
        }
        Ok(Decision::of(self.primitive))
    }

    fn message_kind(&self) -> Option<MessageKind> {
        self.talks.then_some(MessageKind::Coverage)
    }
}

/// Readings of robot `robot` at `pose` for steps `0..steps`, with `others` at their offsets,
/// each acquired at the step `acquired` says.
struct Script {
    robot: u32,
    pose: Vector2<f32>,
    others: Vec<SensedRobot>,
    steps: std::ops::Range<u64>,
    acquired: fn(u64) -> Option<u64>,
}

impl Sensor for Script {
    fn next(&mut self) -> Result<Option<Sensed>, SensorError> {
        Ok(self.steps.next().map(|step| {
            let detections = Detections {
                step,
                robot: self.robot,
                pose: self.pose,
                robots: self.others.clone(),
                targets: Vec::new(),
            };
            let reading = Reading {
                detections,
                acquired_step: (self.acquired)(step),
                ..Reading::default()
            };
            Sensed::at(reading, std::time::Instant::now())
        }))
    }
}

fn fresh(_: u64) -> Option<u64> {
    None
}

/// What `policy` on `sensor` sends its actuator with safety `rules` (deadline 20 ms, hop
/// deadline 10 ms, lost links after 3 steps).
fn fly(sensor: Script, policy: Always, rules: &str, net: &InProcessNet) -> Vec<ActionReport> {
    fly_as(
        RobotConfig::PAPER,
        SafetyConfig::PAPER,
        sensor,
        policy,
        rules,
        net,
    )
}

/// [`fly`] with the robot configured as `config`, the rules' parameters `parameters`.
fn fly_as(
    config: RobotConfig,
    parameters: SafetyConfig,
    sensor: Script,
    policy: Always,
    rules: &str,
    net: &InProcessNet,
) -> Vec<ActionReport> {
    let rules: Rules = rules.parse().unwrap();
    let safety = SafetyStage::new(rules, parameters, config, Duration::from_millis(20));
    let hood = Neighbourhood::new(Box::new(net.radio(sensor.robot)), Duration::from_millis(10))
        .with_lost_links(safety.lost_link_steps());
    let mut robot = Robot {
        id: sensor.robot,
        sensor,
        actuator: Vec::new(),
        policy: Box::new(policy),
        hood,
        config,
        safety,
        slow: None,
        weights: None,
        decisions: None,
        sensor_log: None,
    };
    robot.run().expect("the robot runs its script");
    robot.actuator
}

fn lone(robot: u32, x: f32, y: f32, steps: u64) -> Script {
    Script {
        robot,
        pose: Vector2::new(x, y),
        others: Vec::new(),
        steps: 0..steps,
        acquired: fresh,
    }
}

fn always(primitive: Primitive) -> Always {
    Always {
        primitive,
        delay: Duration::ZERO,
        talks: false,
    }
}

fn flown(reports: &[ActionReport]) -> Vec<Primitive> {
    reports.iter().map(|r| r.primitive).collect()
}

#[test]
fn a_policy_that_flies_out_of_the_area_is_kept_inside() {
    let net = InProcessNet::new();
    let out = fly(
        lone(0, 95.0, 40.0, 3),
        always(Primitive::Right),
        "all",
        &net,
    );
    assert!(out.iter().all(|r| r.primitive != Primitive::Right));
    assert!(out.iter().all(|r| r.safety.contains(Rule::Geofence)));
    let off = fly(
        lone(0, 95.0, 40.0, 3),
        always(Primitive::Right),
        "off",
        &net,
    );
    assert_eq!(flown(&off), [Primitive::Right; 3]);
}

#[test]
fn a_policy_that_flies_into_a_no_fly_zone_is_kept_out() {
    let net = InProcessNet::new();
    let zone = SafetyConfig {
        no_fly: vec!["40,40:60,40:60,60:40,60".parse().unwrap()],
        ..SafetyConfig::PAPER
    };
    let fly = |rules| {
        let sensor = lone(0, 30.0, 50.0, 3);
        let policy = always(Primitive::Right);
        fly_as(
            RobotConfig::PAPER,
            zone.clone(),
            sensor,
            policy,
            rules,
            &net,
        )
    };
    let kept = fly("all");
    assert!(kept.iter().all(|r| r.primitive != Primitive::Right));
    assert!(kept.iter().all(|r| r.safety.contains(Rule::Geofence)));
    assert_eq!(flown(&fly("off")), [Primitive::Right; 3]);
}

#[test]
fn two_robots_steered_at_the_same_cell_end_apart() {
    // 40 cells apart head on: beyond r_s, within the proximity range. Both mean (50, 50).
    let ends = |rules: &'static str| {
        let net = InProcessNet::new();
        let sensor = |robot, x, dx| Script {
            others: vec![SensedRobot {
                id: 1 - robot,
                offset: Vector2::new(dx, 0.0),
            }],
            ..lone(robot, x, 50.0, 1)
        };
        let (left, right) = std::thread::scope(|s| {
            let a = s.spawn(|| fly(sensor(0, 30.0, 40.0), always(Primitive::Right), rules, &net));
            let b = s.spawn(|| fly(sensor(1, 70.0, -40.0), always(Primitive::Left), rules, &net));
            (a.join().unwrap()[0], b.join().unwrap()[0])
        });
        let g = RobotConfig::PAPER.geometry;
        let a = g.destination(tracking::Cell::new(30, 50), left.primitive);
        let b = g.destination(tracking::Cell::new(70, 50), right.primitive);
        (a.distance_squared(b), left.safety, right.safety)
    };
    let min = i64::from(SafetyConfig::PAPER.min_separation);
    let (d2, a, b) = ends("all");
    assert!(d2 >= min * min, "endpoints {d2} apart (squared)");
    assert!(a.contains(Rule::Separation) || b.contains(Rule::Separation));
    assert_eq!(
        ends("off").0,
        0,
        "without the rule both fly to the same cell"
    );
}

#[test]
fn robots_in_radio_range_agree_by_their_intents() {
    // Head on 40 cells apart, both steered at (50, 50), with radios reaching 45 cells or 10.
    let team = |communication_range| {
        let config = RobotConfig {
            communication_range,
            ..RobotConfig::PAPER
        };
        let net = InProcessNet::new();
        // Both inboxes exist before either robot sends.
        let _ = (net.radio(0), net.radio(1));
        let sensor = |robot, x, dx| Script {
            others: vec![SensedRobot {
                id: 1 - robot,
                offset: Vector2::new(dx, 0.0),
            }],
            ..lone(robot, x, 50.0, 3)
        };
        std::thread::scope(|s| {
            let fly = |robot, x, dx, primitive| {
                let net = &net;
                let (sensor, policy) = (sensor(robot, x, dx), always(primitive));
                s.spawn(move || fly_as(config, SafetyConfig::PAPER, sensor, policy, "all", net))
            };
            let a = fly(0, 30.0, 40.0, Primitive::Right);
            let b = fly(1, 70.0, -40.0, Primitive::Left);
            [a.join().unwrap(), b.join().unwrap()]
        })
    };
    let [a, b] = team(45.0);
    // Robot 0 heard robot 1 means to give way, and keeps its choice; robot 1 gives way.
    assert_eq!(flown(&a), [Primitive::Right; 3]);
    assert!(a.iter().all(|r| r.safety.is_empty() && r.sent.local == 1));
    assert!(b.iter().all(|r| r.safety.contains(Rule::Separation)));
    assert!(b.iter().all(|r| r.primitive != Primitive::Left));
    // Out of radio range, robot 0 judges robot 1 by its whole reach: it does not keep it.
    let [a, _] = team(10.0);
    assert!(a.iter().all(|r| r.safety.contains(Rule::Separation)));
    assert!(a.iter().all(|r| r.sent.local == 0));
}

#[test]
fn a_sensor_that_stops_updating_makes_the_robot_hover() {
    let net = InProcessNet::new();
    // Acquired at step 2 and never again after it.
    let stuck = || Script {
        acquired: |step| Some(step.min(2)),
        ..lone(0, 50.0, 50.0, 7)
    };
    let out = fly(stuck(), always(Primitive::Up), "all", &net);
    let up = Primitive::Up;
    let stay = Primitive::Stay;
    assert_eq!(flown(&out), [up, up, up, up, stay, stay, stay]);
    assert!(
        out[4..]
            .iter()
            .all(|r| r.safety == Rules::from_iter([Rule::Stale]))
    );
    let off = fly(stuck(), always(Primitive::Up), "geofence,separation", &net);
    assert_eq!(flown(&off), [up; 7]);
}

#[test]
fn with_every_message_dropped_the_robot_decides_alone() {
    // Robot 1 is sensed within r_c but never answers.
    let silent = || Script {
        others: vec![SensedRobot {
            id: 1,
            offset: Vector2::new(5.0, 0.0),
        }],
        ..lone(0, 50.0, 50.0, 8)
    };
    let talker = || Always {
        talks: true,
        ..always(Primitive::Stay)
    };
    let net = InProcessNet::new();
    let _deaf = net.radio(1);
    let out = fly(silent(), talker(), "all", &net);
    let alone: Vec<bool> = out
        .iter()
        .map(|r| r.safety.contains(Rule::LostLinks))
        .collect();
    assert_eq!(alone, [false, false, false, true, true, true, true, true]);
    assert!(out[3..].iter().all(|r| r.wait < Duration::from_millis(10)));
    let off = fly(silent(), talker(), "geofence,separation", &net);
    assert!(off.iter().all(|r| !r.safety.contains(Rule::LostLinks)));
    assert!(
        off[1..].iter().all(|r| r.missed == 1),
        "every step waits for robot 1"
    );
}

#[test]
fn a_decision_past_its_deadline_is_not_flown() {
    let slow = || Always {
        delay: Duration::from_millis(40),
        ..always(Primitive::Down)
    };
    let net = InProcessNet::new();
    let out = fly(lone(0, 50.0, 50.0, 3), slow(), "all", &net);
    // Step 0 is a robot's first decision (its links mapped), spared by the rule.
    assert_eq!(
        flown(&out),
        [Primitive::Down, Primitive::Stay, Primitive::Stay]
    );
    assert!(
        out[1..]
            .iter()
            .all(|r| r.safety == Rules::from_iter([Rule::Deadline]))
    );
    let off = fly(lone(0, 50.0, 50.0, 3), slow(), "geofence,separation", &net);
    assert_eq!(flown(&off), [Primitive::Down; 3]);
}
