//! The `world-sim` binary: output shapes, and bad input ending in one line and exit code 2.

use crate::common;

use common::world_sim;
use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

/// A fresh scratch directory for one test, removed when dropped.
fn scratch(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("world-sim-cli-{name}-"))
        .tempdir()
        .expect("a scratch directory")
}

/// Asserts exit code 2, no panic, and one stderr line containing every one of `words`.
fn assert_bad_input(out: &Output, words: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(
        stderr.trim_end().lines().count(),
        1,
        "not one line: {stderr:?}"
    );
    for w in words {
        assert!(stderr.contains(w), "`{w}` missing from {stderr:?}");
    }
    assert!(
        out.stdout.is_empty(),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
}

fn write(dir: &std::path::Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    path.display().to_string()
}

const GOOD: &str = r#"{"scenario": "paper", "width": 44, "height": 44,
    "robots": [[10, 10], [16, 10], [30, 30], [5, 40]],
    "targets": [[10, 10], [12, 14], [16, 2], [30, 36], [40, 30], [5, 30], [0, 0]]}"#;

#[test]
fn instance_prints_a_valid_instance_and_is_reproducible() {
    let a = world_sim(&[
        "instance",
        "--scenario",
        "paper",
        "--robots",
        "6",
        "--seed",
        "3",
    ]);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let v: Value = serde_json::from_slice(&a.stdout).unwrap();
    assert_eq!(v["scenario"], "paper");
    assert_eq!(v["width"], 54);
    assert_eq!(v["height"], 54);
    assert_eq!(v["robots"].as_array().unwrap().len(), 6);
    assert!(!v["targets"].as_array().unwrap().is_empty());
    let b = world_sim(&[
        "instance",
        "--scenario",
        "paper",
        "--robots",
        "6",
        "--seed",
        "3",
    ]);
    assert_eq!(a.stdout, b.stdout);
    let c = world_sim(&[
        "instance",
        "--scenario",
        "paper",
        "--robots",
        "6",
        "--seed",
        "4",
    ]);
    assert_ne!(a.stdout, c.stdout);
}

#[test]
fn instance_out_writes_a_file_that_solve_reads() {
    let tmp = scratch("out");
    let dir = tmp.path();
    let file = dir.join("i.json").display().to_string();
    let out = world_sim(&["instance", "--robots", "8", "--seed", "1", "--out", &file]);
    assert!(out.status.success());
    assert!(out.stdout.is_empty());
    let out = world_sim(&["solve", "--instance", &file, "--planner", "greedy"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["actions"].as_array().unwrap().len(), 8);
}

#[test]
fn solve_prints_planner_actions_covered_and_seconds() {
    let tmp = scratch("solve");
    let dir = tmp.path();
    let file = write(dir, "good.json", GOOD);
    let mut covered = std::collections::HashMap::new();
    for planner in [
        "optimum", "greedy", "polished", "decent", "myopic", "random",
    ] {
        let started = std::time::Instant::now();
        let out = world_sim(&[
            "solve",
            "--instance",
            &file,
            "--planner",
            planner,
            "--seed",
            "2",
        ]);
        let wall = started.elapsed().as_secs_f64();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["planner"], planner);
        let actions = v["actions"].as_array().unwrap();
        assert_eq!(actions.len(), 4);
        assert!(actions.iter().all(|a| a.as_u64().is_some_and(|a| a < 5)));
        // The planner's time is part of the process's: a time in other units than seconds,
        // or one that is not the planner's, would not fit in it.
        let seconds = v["seconds"].as_f64().expect("a time in seconds");
        assert!(
            seconds.is_finite() && seconds <= wall,
            "{planner} took {seconds} s in a process of {wall} s"
        );
        covered.insert(planner, v["covered"].as_u64().unwrap());
        if planner == "random" {
            assert!(
                actions.iter().all(|a| a.as_u64() != Some(0)),
                "random never stays"
            );
        }
    }
    assert!(covered["optimum"] >= covered["polished"]);
    assert!(covered["polished"] >= covered["greedy"]);
    assert!(covered["greedy"] >= covered["random"]);
}

#[test]
fn compare_writes_the_json_schema() {
    let tmp = scratch("compare");
    let dir = tmp.path();
    let json = dir.join("r.json").display().to_string();
    let out = world_sim(&[
        "compare",
        "--scenario",
        "paper",
        "--robots",
        "4,6",
        "--trials",
        "5",
        "--planners",
        "optimum,greedy,decent,myopic,random",
        "--seed",
        "1",
        "--json",
        &json,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("average over N"), "{table}");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["scenario"], "paper");
    assert_eq!(v["trials"], 5);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 10);
    for (row, (n, planner)) in rows.iter().zip(
        [4, 6]
            .into_iter()
            .flat_map(|n| ["optimum", "greedy", "decent", "myopic", "random"].map(move |p| (n, p))),
    ) {
        assert_eq!(row["robots"], n);
        assert_eq!(row["planner"], planner);
        for key in ["mean_covered", "ratio_to_greedy", "mean_seconds"] {
            assert!(row[key].as_f64().is_some(), "{key} in {row}");
        }
        if planner == "greedy" {
            assert_eq!(row["ratio_to_greedy"], 1.0);
        }
        if planner == "optimum" {
            assert!(row["ratio_to_greedy"].as_f64().unwrap() >= 1.0);
        }
    }
    assert_eq!(v["average"].as_array().unwrap().len(), 5);
}

#[test]
fn unknown_scenario_is_bad_input() {
    assert_bad_input(
        &world_sim(&["instance", "--scenario", "nope", "--robots", "4"]),
        &["nope"],
    );
    assert_bad_input(
        &world_sim(&[
            "compare",
            "--scenario",
            "nope",
            "--robots",
            "4",
            "--trials",
            "1",
        ]),
        &["nope"],
    );
}

#[test]
fn unknown_planner_is_bad_input() {
    let tmp = scratch("planner");
    let dir = tmp.path();
    let file = write(dir, "good.json", GOOD);
    assert_bad_input(
        &world_sim(&["solve", "--instance", &file, "--planner", "best"]),
        &["best"],
    );
    assert_bad_input(
        &world_sim(&[
            "compare",
            "--robots",
            "4",
            "--trials",
            "1",
            "--planners",
            "greedy,best",
        ]),
        &["best"],
    );
}

#[test]
fn empty_teams_and_bad_team_lists_are_bad_input() {
    assert_bad_input(&world_sim(&["instance", "--robots", "0"]), &["0"]);
    assert_bad_input(
        &world_sim(&["compare", "--robots", "4,0", "--trials", "1"]),
        &["0"],
    );
    assert_bad_input(
        &world_sim(&["compare", "--robots", "4,x", "--trials", "1"]),
        &["x"],
    );
    assert_bad_input(
        &world_sim(&["compare", "--robots", "4,,6", "--trials", "1"]),
        &["team size"],
    );
    assert_bad_input(&world_sim(&["compare", "--trials", "1"]), &["--robots"]);
}

#[test]
fn robot_outside_the_map_is_bad_input() {
    let tmp = scratch("outside");
    let dir = tmp.path();
    let file = write(dir, "outside.json", &GOOD.replace("[5, 40]", "[5, 44]"));
    assert_bad_input(
        &world_sim(&["solve", "--instance", &file, "--planner", "greedy"]),
        &["outside.json", "robots[3]"],
    );
}

#[test]
fn wrong_field_types_are_bad_input() {
    let tmp = scratch("types");
    let dir = tmp.path();
    let file = write(
        dir,
        "types.json",
        &GOOD.replace("\"width\": 44", "\"width\": \"wide\""),
    );
    assert_bad_input(
        &world_sim(&["solve", "--instance", &file, "--planner", "greedy"]),
        &["types.json"],
    );
    let file = write(dir, "trunc.json", &GOOD[..40]);
    assert_bad_input(
        &world_sim(&["solve", "--instance", &file, "--planner", "greedy"]),
        &["trunc.json"],
    );
    let file = write(
        dir,
        "scenario.json",
        &GOOD.replace("\"paper\"", "\"nowhere\""),
    );
    assert_bad_input(
        &world_sim(&["solve", "--instance", &file, "--planner", "greedy"]),
        &["nowhere"],
    );
}

#[test]
fn missing_instance_file_is_bad_input() {
    assert_bad_input(
        &world_sim(&[
            "solve",
            "--instance",
            "/nonexistent/i.json",
            "--planner",
            "optimum",
        ]),
        &["/nonexistent/i.json"],
    );
}

#[test]
fn opt_on_a_large_team_needs_force() {
    assert_bad_input(
        &world_sim(&[
            "compare",
            "--robots",
            "20",
            "--trials",
            "1",
            "--planners",
            "optimum",
        ]),
        &["--force"],
    );
}

/// Runs `world-sim` expecting success and returns its JSON output.
fn succeeds(args: &[&str]) -> Value {
    let out = world_sim(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

#[test]
fn play_then_render_an_mcap_record_to_a_gif_and_pngs() {
    let tmp = scratch("render");
    let dir = tmp.path();
    let record = dir.join("episode.mcap").display().to_string();
    let played = succeeds(&[
        "play", "--robots", "5", "--steps", "6", "--seed", "2", "--record", &record,
    ]);
    assert_eq!(played["steps"], 6);
    let gif = dir.join("e.gif").display().to_string();
    let pngs = dir.join("frames").display().to_string();
    let rendered = succeeds(&[
        "render", "--record", &record, "--out", &gif, "--png", &pngs, "--frames", "1..=3",
    ]);
    assert_eq!(rendered["frames"], 3);
    assert_eq!(rendered["png"].as_array().unwrap().len(), 3);
    assert!(std::fs::read(&gif).unwrap().starts_with(b"GIF89a"));
    assert!(dir.join("frames/step-00003.png").exists());
}

#[test]
fn a_bad_record_line_is_bad_input_naming_file_and_line() {
    let tmp = scratch("bad-record");
    let dir = tmp.path();
    let jsonl = dir.join("r.jsonl").display().to_string();
    succeeds(&["play", "--robots", "3", "--steps", "3", "--record", &jsonl]);
    let text = std::fs::read_to_string(&jsonl).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[1] = r#"{"step": 1, "covered": "many"}"#;
    let bad = write(dir, "bad.jsonl", &(lines.join("\n") + "\n"));
    let gif = dir.join("e.gif").display().to_string();
    let out = world_sim(&["render", "--record", &bad, "--out", &gif]);
    assert_bad_input(&out, &["bad.jsonl", "line 2"]);
    assert!(!Path::new(&gif).exists());

    let out = world_sim(&[
        "render", "--record", &jsonl, "--out", &gif, "--frames", "50..60",
    ]);
    assert_bad_input(&out, &["r.jsonl", "--frames 50..=59", "steps 0 to 2"]);
    let out = world_sim(&["render", "--record", &jsonl]);
    assert_eq!(out.status.code(), Some(2), "no --out nor --png");
    let missing = dir.join("none.jsonl").display().to_string();
    let out = world_sim(&["render", "--record", &missing, "--out", &gif]);
    assert_bad_input(&out, &["none.jsonl"]);
}

/// The rest of the project's exit-code rule (README): 1 for a failure while running, and
/// 128 + n for a serve stopped by signal n; 0 and 2 are above.
///
/// On SIGTERM a serve ends the episode after the step in progress: the record holds every
/// step played, each line whole, the robots are told to stop, and the run's iceoryx2 files
/// are gone, all before it exits with 143. Checked on a serve playing step after step.
#[test]
fn a_failure_while_running_exits_1_and_sigterm_ends_a_serve() {
    // The output's folder does not exist: the instance is drawn, then cannot be written.
    let out = world_sim(&[
        "instance",
        "--robots",
        "4",
        "--out",
        "/proc/no-such-folder/instance.json",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("/proc/no-such-folder/instance.json"),
        "{stderr}"
    );

    use std::time::{Duration, Instant};
    /// How long a step of the test may take before it counts as hung.
    const HANG: Duration = Duration::from_secs(180);
    let tmp = scratch("term");
    let record = tmp.path().join("record.jsonl");
    let run = format!("ws-cli-term-{}", std::process::id());
    // No robot comes and none is waited for: world-sim plays step after step, every action
    // missed, until it is told to stop.
    let mut serve = Command::new(env!("CARGO_BIN_EXE_world-sim"))
        .args([
            "serve", "--run", &run, "--robots", "2", "--steps", "1000000",
        ])
        .args(["--deadline-ms", "10", "--period-ms", "20"])
        .args(["--startup-timeout-ms", "0", "--record"])
        .arg(&record)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let complete = |text: &str| text[..text.rfind('\n').map_or(0, |i| i + 1)].to_owned();
    // The signal lands mid-episode, a few steps in.
    let start = Instant::now();
    let before = loop {
        let text = complete(&std::fs::read_to_string(&record).unwrap_or_default());
        if text.lines().count() >= 3 {
            break text;
        }
        if start.elapsed() > HANG || serve.try_wait().unwrap().is_some() {
            let _ = serve.kill();
            let status = serve.wait().unwrap();
            panic!(
                "world-sim recorded {} steps, not 3, before it ended or {HANG:?} passed \
                 ({status})",
                text.lines().count()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let kill = Command::new("kill")
        .args(["-TERM", &serve.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let signalled = Instant::now();
    let status = loop {
        if let Some(status) = serve.try_wait().unwrap() {
            break status;
        }
        if signalled.elapsed() > HANG {
            let _ = serve.kill();
            let _ = serve.wait();
            panic!("world-sim still ran {HANG:?} after SIGTERM");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let after = std::fs::read_to_string(&record).unwrap();
    let run = wire::RunName::new(&run).unwrap();
    let left = wire::leftover_files(&run).unwrap();
    let _ = wire::cleanup_run(&run);
    assert_eq!(status.code(), Some(143), "{status:?}");
    assert!(
        left.is_empty(),
        "iceoryx2 files left after SIGTERM: {left:?}"
    );
    assert!(
        after.starts_with(&before),
        "the {} steps on file before the signal are not all there as they were",
        before.lines().count()
    );
    assert!(after.ends_with('\n'), "the last step is cut: {after:?}");
    let lines: Vec<episode::StepRecord> = after
        .lines()
        .enumerate()
        .map(|(i, l)| {
            serde_json::from_str(l)
                .unwrap_or_else(|e| panic!("record line {} is not a step ({e}): {l}", i + 1))
        })
        .collect();
    for (i, line) in lines.iter().enumerate() {
        assert_eq!(line.step, i as u64, "the record's steps, in order from 0");
    }
}
