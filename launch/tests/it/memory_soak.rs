//! A short soak: a real team of four runs 3,000 steps with its memory sampled, and no
//! process's private memory grows beyond a bound that a per-step leak would cross. The long
//! soak (20 robots, 20,000 steps) is the documented command of docs/reliability.md.

use serde_json::Value;
use std::process::Command;

/// Steps of the short soak: a few seconds of a team of four.
const STEPS: u64 = 3000;

/// Private memory a process may gain over the soak. What it measures is far below it (at
/// most 48 kB for a robot, 4 kB for the launcher; docs/reliability.md); a leak of 400 bytes
/// a step, under half a record line of this team, crosses it.
const GROWTH_BOUND_KB: i64 = 1024;

#[cfg(target_os = "linux")]
#[test]
fn a_short_soak_samples_every_process_and_none_grows() {
    let dir = tempfile::tempdir().unwrap();
    let report_path = dir.path().join("soak.json");
    let run = format!("soak-{}", std::process::id());
    let out = Command::new(env!("CARGO_BIN_EXE_launch"))
        .args(["--robots", "4", "--steps", &STEPS.to_string()])
        .args(["--policy", "decent", "--run", &run])
        .args(["--memory-sample-ms", "100"])
        .arg("--report")
        .arg(&report_path)
        .env_remove("RUST_LOG")
        .output()
        .expect("the launcher runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(&report_path).unwrap()).unwrap();
    assert_eq!(report["steps"], STEPS);
    let memory = &report["memory"];
    assert_eq!(memory["not_sampled"], Value::Null, "{memory}");
    assert_eq!(memory["interval_ms"], 100);

    let mut tracks: Vec<(String, &Value)> = vec![
        ("launcher".into(), &memory["launcher"]),
        ("world-sim".into(), &memory["world_sim"]),
    ];
    let robots = memory["robots"].as_array().unwrap();
    let ids: Vec<u64> = robots.iter().map(|r| r["id"].as_u64().unwrap()).collect();
    assert_eq!(ids, [0, 1, 2, 3]);
    tracks.extend(robots.iter().map(|r| (format!("robot {}", r["id"]), r)));
    for (name, track) in tracks {
        let kb = |sample: &str, field: &str| track[sample][field].as_i64().unwrap();
        assert!(track["samples"].as_u64().unwrap() >= 2, "{name}: {track}");
        assert_eq!(
            track["pids"].as_array().unwrap().len(),
            1,
            "{name}: {track}"
        );
        let (first_step, last_step) = (kb("first", "step"), kb("last", "step"));
        assert!(
            1 <= first_step && first_step < last_step && last_step <= STEPS as i64,
            "{name}: samples are tied to steps of the clean part: {track}"
        );
        assert!(kb("first", "anon_kb") > 0, "{name}: {track}");
        assert!(
            kb("max", "rss_kb") >= kb("last", "rss_kb"),
            "{name}: {track}"
        );
        let growth = kb("last", "anon_kb") - kb("first", "anon_kb");
        assert!(
            growth < GROWTH_BOUND_KB,
            "{name} gained {growth} kB of private memory over {STEPS} steps: {track}"
        );
    }
    let peak = memory["launcher_peak_kb"].as_i64().unwrap();
    let launcher_last = memory["launcher"]["last"]["rss_kb"].as_i64().unwrap();
    assert!(peak >= launcher_last, "{memory}");
    let team_first = memory["team_first"]["pss_kb"].as_u64().unwrap();
    assert!(team_first > 0, "{memory}");
    let printed = String::from_utf8_lossy(&out.stdout);
    assert!(
        printed.contains("memory          world-sim "),
        "the summary has the memory line: {printed}"
    );
}
