//! The safety layer in a launched team, judged by world-sim's truth: a policy that flies
//! anywhere (random) keeps inside the area and apart with the layer, and leaves the area
//! without it.

use serde_json::Value;
use std::process::Command;

/// The report of a random team of 12 for 150 steps with `--safety rules`.
fn report(test: &str, rules: &str) -> Value {
    let run = format!("safety-{test}-{}", std::process::id());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("report.json");
    let mut launcher = Command::new(env!("CARGO_BIN_EXE_launch"));
    launcher
        .args([
            "--run", &run, "--robots", "12", "--steps", "150", "--seed", "4",
        ])
        .args(["--policy", "random", "--safety", rules, "--report"])
        .arg(&path);
    crate::common::run_for_report(&mut launcher, &path)
}

#[test]
fn a_random_team_keeps_inside_and_apart_only_with_the_layer() {
    let on = report("on", "on");
    let safety = &on["safety"];
    assert_eq!(safety["outside"], 0, "{safety}");
    assert_eq!(safety["too_close_pairs"], 0, "{safety}");
    assert!(
        safety["closest_robots"].as_f64().unwrap() >= 2.0,
        "{safety}"
    );
    assert!(
        safety["overrides"]["geofence"].as_u64().unwrap() > 0,
        "{safety}"
    );
    assert_eq!(on["safety_rules_off"], "none");

    let off = report("off", "off");
    let safety = &off["safety"];
    assert!(safety["outside"].as_u64().unwrap() > 0, "{safety}");
    assert_eq!(safety["overrides"]["geofence"], 0, "{safety}");
    assert_eq!(off["safety_rules_off"], "all");
}

/// The paper's scenario with radios (and the robot sensor) reaching 40 cells: robots that
/// can talk can also meet, so intents are told and heard.
const LONG_RADIOS: &str = r#"
name = "long-radios"
description = "the paper's, with r_s = r_c = 40"

[map]
rule = "area-per-robot"
area_per_robot = 500

[targets]
density = 0.020202020202020204
motion = "random-walk"
speed = 1

[robots]
move_length = 20
half_width = 6
sensing_range = 40.0
communication_range = 40.0
require_link = true
"#;

#[test]
fn robots_that_can_meet_agree_by_intents_over_shared_memory_and_zenoh() {
    use crate::common::{Setup, Team, assert_no_deadline_missed};
    use tracking::safety::{Steering, steer_team};
    use tracking::{Primitive, RobotConfig, Rules};

    let dir = tempfile::tempdir().unwrap();
    let scenario_path = dir.path().join("long-radios.toml");
    std::fs::write(&scenario_path, LONG_RADIOS).unwrap();
    let scenario_name = scenario_path.to_str().unwrap();
    let run = wire::RunName::new(&format!("intents-{}", std::process::id())).unwrap();
    let (robots, steps, seed) = (12, 80, 3);
    let setup = Setup {
        hosts: 2,
        policy: &["--policy", "myopic"],
        decisions: true,
        scenario: scenario_name,
        ..Setup::decent(robots, steps, seed, 5_000)
    };
    let mut team = Team::start(&run, &setup);
    team.wait(std::time::Duration::from_secs(120));
    assert!(team.sim.wait().unwrap().success());
    let lines = team.lines();
    assert_eq!(lines.len(), steps as usize);
    assert_no_deadline_missed(&lines);
    let chosen_by: Vec<Vec<serde_json::Value>> =
        (0..robots as usize).map(|i| team.decisions(i)).collect();

    let scenario = world_sim::Scenario::resolve(scenario_name).unwrap();
    let mut episode = world_sim::serve::Episode::new(&scenario, robots as usize, seed).unwrap();
    let mut agreed = 0;
    for line in &lines {
        assert_eq!((line.too_close, line.outside), (0, 0), "step {}", line.step);
        let world = episode.world();
        let observations = world.observations(line.step);
        let chosen: Vec<Primitive> = chosen_by
            .iter()
            .map(|robot| {
                let index = robot[line.step as usize]["primitive"].as_u64().unwrap();
                Primitive::from_index(index as usize).unwrap()
            })
            .collect();
        let steering = Steering {
            rules: Rules::ALL,
            config: &world.safety,
            robot: &world.robot,
        };
        let flown: Vec<Primitive> = steer_team(steering, &observations, &chosen, None)
            .into_iter()
            .map(|(p, _)| p)
            .collect();
        let actions = line.primitives().unwrap();
        assert_eq!(actions, flown, "step {}", line.step);
        // What the team would have flown had no robot heard an intent.
        let deaf = RobotConfig {
            communication_range: 0.0,
            ..world.robot
        };
        let alone = steer_team(
            Steering {
                robot: &deaf,
                ..steering
            },
            &observations,
            &chosen,
            None,
        );
        agreed += flown
            .iter()
            .zip(&alone)
            .filter(|(f, (a, _))| *f != a)
            .count();
        episode.advance(&actions);
    }
    assert!(
        agreed > 0,
        "no robot-step where an intent changed what was flown"
    );
    eprintln!("{agreed} robot-steps flew a choice kept by intents");
}
