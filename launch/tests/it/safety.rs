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
