//! `coordinator eval --episodes` plays the policies in one process; for a deterministic
//! policy its episode must be the one the robot processes play under `launch`.

use crate::common;

use coordinator::eval::{GnnSetup, Trials, compare_policies};
use std::process::Command;
use tracking::PolicyKind;

#[test]
fn decent_played_in_process_covers_what_its_robot_processes_cover() {
    let (robots, steps, seed) = (8, 30, 5);
    let dir = tempfile::tempdir().unwrap();
    let report_path = dir.path().join("report.json");
    let record_path = dir.path().join("record.jsonl");
    let run = format!("episode-eval-{}", std::process::id());
    let mut launcher = Command::new(env!("CARGO_BIN_EXE_launch"));
    launcher
        // The classical planners play in process as the paper defines them, without the
        // safety layer (docs/safety.md): so do the robots here.
        .args(["--policy", "decent", "--run", &run, "--safety", "off"])
        .args([
            "--robots",
            &robots.to_string(),
            "--steps",
            &steps.to_string(),
        ])
        .args(["--seed", &seed.to_string(), "--report"])
        .arg(&report_path)
        .arg("--record")
        .arg(&record_path);
    let launched = common::run_for_report(&mut launcher, &report_path);
    let record = std::fs::read_to_string(&record_path).unwrap();
    assert_eq!(record.lines().count() as u64, steps, "every step recorded");
    // The in-process episode waits for nothing: the exact comparison below holds only if no
    // message of the launched run missed its deadline (the default 50 ms hop deadline here).
    let lines: Vec<episode::StepRecord> = record
        .lines()
        .map(|l| serde_json::from_str(l).expect("a record line"))
        .collect();
    common::assert_no_deadline_missed(&lines);
    let trials = Trials::Episodes { episodes: 1, steps };
    let report = compare_policies(
        "paper",
        &[robots],
        trials,
        seed,
        &[PolicyKind::Decent],
        &[],
        GnnSetup::default(),
    )
    .unwrap();
    let row = &report.rows[0];
    assert_eq!(serde_json::to_value(row.mode).unwrap(), "episode");
    let covered = (row.mean_covered * steps as f64).round() as u64;
    assert_eq!(covered, launched["covered"].as_u64().unwrap());
    let ratio = launched["coverage_ratio"].as_f64().unwrap();
    assert!(
        (row.ratio_to_greedy - ratio).abs() < 1e-12,
        "{} vs {ratio}",
        row.ratio_to_greedy
    );
}
