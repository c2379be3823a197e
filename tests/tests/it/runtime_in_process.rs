//! The robot runtime without processes: robot-node's loop and policies over the in-process
//! radio, and world-sim's episode loop driven by such a team, against the planners.

use episode::StepRecord;
use episode::recording::JsonLines;
use robot_node::policy::Decent;
use robot_node::{InProcessNet, Neighbourhood, Policy, Robot, ScriptedSensor};
use std::time::{Duration, Instant};
use tracking::ActionReport;
use tracking::planner::decent;
use tracking::{Detections, Primitive, RobotConfig, RobotId};
use world_sim::Scenario;
use world_sim::serve::{Episode, Pace, Received, ServeError, Team, run_episode};

/// Every robot, configured as `config`, decides on its detections, each in its own thread,
/// over one in-process net.
fn decide_in_threads(
    config: RobotConfig,
    detections: &[Detections],
    policy: impl Fn(RobotConfig) -> Box<dyn Policy> + Sync,
) -> Vec<ActionReport> {
    let net = InProcessNet::new();
    let radios: Vec<_> = (0..detections.len() as u32).map(|i| net.radio(i)).collect();
    std::thread::scope(|scope| {
        let handles: Vec<_> = detections
            .iter()
            .zip(radios)
            .map(|(reading, radio)| {
                let policy = &policy;
                scope.spawn(move || {
                    let mut robot = Robot {
                        id: reading.robot,
                        sensor: ScriptedSensor::new(std::iter::once(reading.clone())),
                        actuator: Vec::new(),
                        policy: policy(config),
                        hood: Neighbourhood::new(Box::new(radio), Duration::from_secs(10)),
                        config,
                        safety: robot_node::SafetyStage::off(config),
                        slow: None,
                        weights: None,
                        decisions: None,
                        sensor_log: None,
                    };
                    robot.run().expect("an in-process robot never fails");
                    robot.actuator
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("robot thread"))
            .collect()
    })
}

fn decent_policy(robot: RobotConfig) -> Box<dyn Policy> {
    Box::new(Decent { robot })
}

#[test]
fn decent_over_the_in_process_radio_equals_the_planner() {
    let scenario = Scenario::resolve("paper").unwrap();
    let mut linked_steps = 0;
    for (seed, robots) in [(1, 8), (2, 20), (3, 30)] {
        let mut episode = Episode::new(&scenario, robots, seed).unwrap();
        for _ in 0..5 {
            let world = episode.world();
            let table = world.coverage_table();
            let graph = world.graph();
            linked_steps += usize::from(graph.edge_count() > 0);
            let expected = decent(&table, &graph);
            let reports = decide_in_threads(
                world.robot,
                &world.detections(episode.step()),
                decent_policy,
            );
            let mut actions = vec![None; robots];
            for r in &reports {
                assert_eq!(r.step, episode.step());
                assert_eq!(r.missed, 0);
                actions[r.robot as usize] = Some(r.primitive);
            }
            let actions: Vec<Primitive> = actions.into_iter().map(Option::unwrap).collect();
            assert_eq!(actions, expected, "seed {seed}, step {}", episode.step());
            episode.advance(&actions);
        }
    }
    assert!(linked_steps > 0, "some steps must exercise communication");
}

/// A team of in-process robots, as world-sim's loop sees it.
struct ThreadTeam {
    config: RobotConfig,
    detections: Vec<Detections>,
}

impl Team for ThreadTeam {
    fn observe(
        &mut self,
        _: u64,
        _: u32,
        detections: &[Detections],
        _: &[Vec<RobotId>],
    ) -> Result<(), ServeError> {
        self.detections = detections.to_vec();
        Ok(())
    }

    fn collect(
        &mut self,
        _: u64,
        _: Instant,
        actions: &mut [Option<Received>],
    ) -> Result<u32, ServeError> {
        // Robot 0 is "dead": its action never arrives.
        for r in decide_in_threads(self.config, &self.detections, decent_policy) {
            if r.robot != 0 {
                actions[r.robot as usize] = Some(Received {
                    action: tracking::ActionReport {
                        decision: r.decision,
                        ..tracking::ActionReport::of(r.step, r.robot, r.primitive)
                    },
                    at: Instant::now(),
                });
            }
        }
        Ok(0)
    }

    fn stop(&mut self, _: u64) -> Result<(), ServeError> {
        Ok(())
    }
}

#[test]
fn the_served_episode_records_what_the_team_did_and_replays() {
    let scenario = Scenario::resolve("paper").unwrap();
    let (robots, seed, steps) = (10, 4, 6);
    let mut episode = Episode::new(&scenario, robots, seed).unwrap();
    let mut record = JsonLines(Vec::new());
    let mut team = ThreadTeam {
        config: episode.world().robot,
        detections: Vec::new(),
    };
    let summary = run_episode(
        &mut episode,
        steps,
        Pace {
            deadline: Duration::from_secs(1),
            period: Duration::ZERO,
            first_deadline: Duration::from_secs(1),
        },
        &mut team,
        &mut [&mut record],
    )
    .unwrap();
    assert_eq!(summary.steps, steps);
    assert_eq!(summary.missing, steps);
    let lines: Vec<StepRecord> = String::from_utf8(record.0)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), steps as usize);
    let mut replay = Episode::new(&scenario, robots, seed).unwrap();
    for line in &lines {
        assert_eq!(line.step, replay.step());
        assert_eq!(line.missing, vec![0]);
        assert_eq!(line.robots.len(), robots - 1);
        let table = replay.world().coverage_table();
        let actions: Vec<Primitive> = line
            .actions
            .iter()
            .map(|&a| Primitive::from_index(a as usize).unwrap())
            .collect();
        assert_eq!(actions[0], Primitive::Stay);
        assert_eq!(line.covered, table.objective(&actions));
        assert_eq!(
            line.greedy_covered,
            table.objective(&tracking::planner::greedy(&table))
        );
        replay.advance(&actions);
    }
    assert_eq!(replay.world(), episode.world());
}
