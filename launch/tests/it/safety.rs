//! The safety layer in a launched team, judged by world-sim's truth: a policy that flies
//! anywhere (random) keeps inside the area, out of a no-fly zone and apart with the layer,
//! and leaves the area without it.

use serde_json::Value;
use std::process::Command;

/// The paper's scenario with its robots' ranges `(r_s, r_c)` and `extra` TOML after it,
/// written to `dir` as `name.toml`: the path.
fn paper_scenario(dir: &std::path::Path, name: &str, ranges: (f32, f32), extra: &str) -> String {
    let (sensing, communication) = ranges;
    let text = format!(
        "name = \"{name}\"\n\
         description = \"the paper's, changed by a test\"\n\
         [map]\nrule = \"area-per-robot\"\narea_per_robot = 500\n\
         [targets]\ndensity = 0.020202020202020204\nmotion = \"random-walk\"\nspeed = 1\n\
         [robots]\nmove_length = 20\nhalf_width = 6\nsensing_range = {sensing:.1}\n\
         communication_range = {communication:.1}\nrequire_link = true\n{extra}"
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_owned()
}

/// The report of a random team of 12 for 150 steps with `--safety rules`, in the scenario
/// with a no-fly zone.
fn report(test: &str, rules: &str) -> Value {
    let run = format!("safety-{test}-{}", std::process::id());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("report.json");
    // The paper's ranges, and a no-fly square in the middle of a team of 12's area.
    let no_fly = "[safety]\nno_fly = [[[30, 30], [45, 30], [45, 45], [30, 45]]]\n";
    let scenario = paper_scenario(dir.path(), "no-fly", (20.0, 10.0), no_fly);
    let mut launcher = Command::new(env!("CARGO_BIN_EXE_launch"));
    launcher
        .args([
            "--run", &run, "--robots", "12", "--steps", "150", "--seed", "4",
        ])
        .args(["--policy", "random", "--safety", rules, "--scenario"])
        .arg(&scenario)
        .arg("--report")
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

#[test]
fn robots_that_can_meet_agree_by_intents_over_shared_memory_and_zenoh() {
    use crate::common::{Setup, Team, assert_no_deadline_missed};
    use tracking::safety::{Steering, steer_team};
    use tracking::{Primitive, RobotConfig, Rules};

    let dir = tempfile::tempdir().unwrap();
    // Radios (and the robot sensor) reaching 40 cells: robots that can talk can also meet.
    let scenario_path = paper_scenario(dir.path(), "long-radios", (40.0, 40.0), "");
    let scenario_name = scenario_path.as_str();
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
