//! A real launch recorded as MCAP, and its report drawn by `launch report`: the files are
//! decoded and checked against the run's own report.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output};

fn launch(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_launch"))
        .args(args)
        .env_remove("RUST_LOG")
        .output()
        .expect("the launcher runs")
}

fn png_size(path: &Path) -> (u32, u32) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    (info.width, info.height)
}

#[test]
fn an_mcap_record_has_the_runs_steps_and_its_report_draws() {
    let dir = tempfile::tempdir().unwrap();
    let mcap_path = dir.path().join("run.mcap");
    let report_path = dir.path().join("run.json");
    let run = format!("mcap-{}", std::process::id());
    let out = launch(&[
        "--robots",
        "3",
        "--steps",
        "5",
        "--policy",
        "decent",
        "--run",
        &run,
        "--record",
        mcap_path.to_str().unwrap(),
        "--report",
        report_path.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report_path).unwrap()).unwrap();
    assert_eq!(report["steps"], 5);
    assert_eq!(report["per_step"].as_array().unwrap().len(), 5);

    let bytes = std::fs::read(&mcap_path).unwrap();
    let mut counts = BTreeMap::<String, u64>::new();
    let mut covered = 0;
    // The steps in which the safety layer chose for a robot: each says so on /log.
    let mut overridden = std::collections::BTreeSet::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        *counts.entry(message.channel.topic.clone()).or_default() += 1;
        let value: serde_json::Value = match message.channel.topic.as_str() {
            "/step" | "/robot" => serde_json::from_slice(&message.data).unwrap(),
            _ => continue,
        };
        match message.channel.topic.as_str() {
            "/step" => covered += value["covered"].as_u64().unwrap(),
            _ if value["safety"].is_array() => {
                overridden.insert(value["step"].as_u64().unwrap());
            }
            _ => {}
        }
    }
    let logged = counts.remove("/log").unwrap_or(0);
    assert_eq!(
        logged,
        overridden.len() as u64,
        "a /log line per step the layer chose"
    );
    let decisions: u64 = report["per_robot"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["steps"].as_u64().unwrap())
        .sum();
    assert_eq!(
        counts,
        BTreeMap::from([
            ("/coverage".to_owned(), 5),
            ("/latency".to_owned(), 5),
            ("/robot".to_owned(), decisions),
            ("/scene".to_owned(), 5),
            ("/step".to_owned(), 5),
            ("/world".to_owned(), 5),
        ])
    );
    assert_eq!(covered, report["covered"].as_u64().unwrap());
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(
        names.len(),
        2,
        "no JSON record or temporary file left: {names:?}"
    );

    let figures = dir.path().join("figures");
    let out = launch(&[
        "report",
        "--in",
        report_path.to_str().unwrap(),
        "--out",
        figures.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed = String::from_utf8(out.stdout).unwrap();
    assert_eq!(printed.lines().count(), 4, "{printed}");
    assert_eq!(png_size(&figures.join("latency.png")), (960, 580));
    assert_eq!(png_size(&figures.join("coverage.png")), (960, 56 + 250));
    let svg = std::fs::read_to_string(figures.join("latency.svg")).unwrap();
    assert!(svg.contains("N = 3") && svg.contains("p99"), "{svg}");
}

#[test]
fn a_report_without_figures_data_is_bad_input_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let old = dir.path().join("old.json");
    std::fs::write(
        &old,
        r#"{"run": "r", "robots": 2, "steps": 1, "steps_requested": 1, "policy": "decent",
            "policies": ["decent"], "scenario": "paper", "end": "completed", "end_reason": null,
            "coverage_ratio": 1.0, "covered": 1, "greedy_covered": 1, "missed_actions": 0,
            "decision_latency_us": {"p50": 1.0, "p90": 1.0, "p99": 1.0, "max": 1.0, "count": 2},
            "compute_us": null, "wait_us": null, "team_step_latency_us": null,
            "weights_versions": [], "mixed_version_steps": 0, "per_robot": [], "deaths": [],
            "respawns": 0, "unreadable_record_lines": 0, "unreaped": []}"#,
    )
    .unwrap();
    let out_dir = dir.path().join("figures");
    let bad_report = |path: &Path, words: [&str; 2]| {
        let out = launch(&[
            "report",
            "--in",
            path.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        for word in words {
            assert!(stderr.contains(word), "`{word}` missing from {stderr}");
        }
    };
    bad_report(&old, ["old.json", "decision latency distribution"]);
    assert!(!out_dir.exists());
    let broken = dir.path().join("broken.json");
    std::fs::write(&broken, "{\"run\": ").unwrap();
    bad_report(&broken, ["broken.json", "line 1"]);
}
