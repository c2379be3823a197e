//! `launch --foxglove`: the running team served live over Foxglove's WebSocket protocol,
//! watched by a client that is not ours (`tests/python/foxglove_check.py`, on the
//! `websockets` package), and the flag's bad input refused before anything starts.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};

fn target_tmp() -> &'static Path {
    Path::new(env!("CARGO_TARGET_TMPDIR"))
}

#[test]
fn a_foxglove_client_of_the_live_view_gets_a_scene_for_every_step_it_watched() {
    // Made before the launch, so the client starts at once once the server listens.
    tests::python::interpreter(target_tmp());
    let dir = tempfile::tempdir().unwrap();
    let report_path = dir.path().join("report.json");
    let run = format!("fox-live-{}", std::process::id());
    // Long enough (6 s) for the client to start and subscribe on a busy machine.
    let steps = 60;
    let mut launch = Command::new(env!("CARGO_BIN_EXE_launch"))
        .args(["--robots", "4", "--policy", "decent", "--period-ms", "100"])
        .args(["--steps", &steps.to_string(), "--run", &run])
        .args(["--foxglove", "127.0.0.1:0", "--report"])
        .arg(&report_path)
        .env_remove("RUST_LOG")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the launcher runs");
    let (address_tx, address_rx) = std::sync::mpsc::channel();
    let stderr = BufReader::new(launch.stderr.take().unwrap());
    // Reads the launcher's stderr to its end, so that it never blocks on a full pipe.
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        for line in stderr.lines().map_while(Result::ok) {
            if let Some(address) = line.split("Foxglove live view on ws://").nth(1) {
                let _ = address_tx.send(address.trim().to_owned());
            }
            text.push_str(&line);
            text.push('\n');
        }
        text
    });
    let address = address_rx.recv();
    // Two viewers: one offering the SDK's subprotocol, one the older name Lichtblick offers.
    let clients: Vec<_> = SUBPROTOCOLS
        .iter()
        .filter_map(|p| {
            let a = address.as_ref().ok()?;
            Some(tests::python::watch_live_offering(target_tmp(), a, p))
        })
        .collect();
    let status = launch.wait().unwrap();
    let stderr = reader.join().unwrap();
    assert!(status.success(), "{stderr}");
    let address = address.unwrap_or_else(|_| panic!("no address on stderr: {stderr}"));
    for (client, subprotocol) in clients.into_iter().zip(SUBPROTOCOLS) {
        let seen = tests::python::finish(client);
        assert_eq!(seen["subprotocol"], subprotocol, "{seen}");
        assert_watched_every_step(&seen, steps);
    }

    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report_path).unwrap()).unwrap();
    assert_eq!(report["foxglove_address"], address.as_str());
    assert_eq!(report["steps"], steps);
}

/// The subprotocols a viewer may offer: the SDK's, and the older name of the same protocol.
const SUBPROTOCOLS: [&str; 2] = ["foxglove.sdk.v1", "foxglove.websocket.v1"];

/// What a viewer saw: every channel, and one scene a step from the step it subscribed at.
fn assert_watched_every_step(seen: &serde_json::Value, steps: u64) {
    assert_eq!(seen["server"], "world-sim", "{seen}");
    for (topic, schema, encoding) in [
        ("/scene", "foxglove.SceneUpdate", "protobuf"),
        ("/coverage", "tracking.Coverage", "json"),
        ("/latency", "tracking.Latency", "json"),
        ("/log", "foxglove.Log", "protobuf"),
    ] {
        let c = &seen["channels"][topic];
        assert_eq!(c["schema"], schema, "{topic}: {seen}");
        assert_eq!(c["encoding"], encoding, "{topic}: {seen}");
    }
    // From the step the client subscribed at to the last, one scene each, in order.
    let scenes: Vec<u64> = serde_json::from_value(seen["scene_steps"].clone()).unwrap();
    let first = *scenes.first().unwrap_or_else(|| panic!("no scene: {seen}"));
    assert_eq!(scenes, (first..steps).collect::<Vec<_>>(), "{seen}");
    assert!(scenes.len() >= 10, "watched only {} steps", scenes.len());
    assert_eq!(seen["coverage_steps"], seen["scene_steps"], "{seen}");
    assert_eq!(seen["counts"]["/latency"], scenes.len(), "{seen}");
}

/// Asserts a launch refused with exit code 2 and an error naming all of `words`.
fn assert_refused(args: &[&str], words: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_launch"))
        .args(args)
        .env_remove("RUST_LOG")
        .output()
        .expect("the launcher runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for w in words {
        assert!(stderr.contains(w), "`{w}` missing from {stderr}");
    }
}

#[test]
fn a_foxglove_address_that_cannot_be_listened_on_is_refused_before_the_team_starts() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let address = taken.local_addr().unwrap().to_string();
    assert_refused(
        &["--robots", "2", "--steps", "2", "--foxglove", &address],
        &["--foxglove", &address, "cannot listen"],
    );
    assert_refused(&["--foxglove", "localhost"], &["--foxglove"]);
}
