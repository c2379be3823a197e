//! What world-sim writes for Foxglove, read back by the `mcap` Python package and decoded
//! with the descriptors the file carries (`tests/python/foxglove_check.py`), not by the
//! writer's code.

use crate::common;

use common::world_sim;
use serde_json::Value;
use std::path::Path;

/// Runs `world-sim` with `args`, which write the MCAP file `path`, and reads it: it must have
/// its summary and every channel.
fn written_mcap(args: &[&str], path: &Path) -> Value {
    let out = world_sim(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let file = tests::python::read_mcap(Path::new(env!("CARGO_TARGET_TMPDIR")), path);
    assert_eq!(file["has_summary"], true);
    assert_channels(&file);
    file
}

/// Asserts that `file` has the record's channels and the view's, each with its schema.
fn assert_channels(file: &Value) {
    for (topic, schema, schema_encoding, encoding) in [
        ("/step", "tracking.Step", "jsonschema", "json"),
        ("/world", "tracking.World", "jsonschema", "json"),
        ("/scene", "foxglove.SceneUpdate", "protobuf", "protobuf"),
        ("/coverage", "tracking.Coverage", "jsonschema", "json"),
        ("/latency", "tracking.Latency", "jsonschema", "json"),
    ] {
        let c = &file["channels"][topic];
        assert_eq!(c["schema"], schema, "{topic}: {c}");
        assert_eq!(c["schema_encoding"], schema_encoding, "{topic}: {c}");
        assert_eq!(c["message_encoding"], encoding, "{topic}: {c}");
    }
}

#[test]
fn a_played_episode_in_mcap_has_a_scene_per_step_that_colours_what_was_covered() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("greedy.mcap");
    let file = written_mcap(
        &[
            "play",
            "--robots",
            "6",
            "--steps",
            "8",
            "--seed",
            "3",
            "--record",
            path.to_str().unwrap(),
        ],
        &path,
    );
    let steps: Vec<u64> = (0..8).collect();
    assert_eq!(file["scene_steps"], serde_json::json!(steps));
    for topic in ["/step", "/world", "/scene", "/coverage", "/latency"] {
        assert_eq!(file["counts"][topic], 8, "{topic}");
    }
    let coverage = file["coverage"].as_array().unwrap();
    let scenes = file["scene_covered"].as_array().unwrap();
    for (c, covered) in coverage.iter().zip(scenes) {
        // The team is the greedy: every step covers what greedy covers.
        assert_eq!(c["ratio_to_greedy"], 1.0, "{c}");
        assert_eq!(&c["covered"], covered, "the scene's green targets: {c}");
    }
    let scene = &file["last_scene"];
    assert_eq!(scene["robots"]["spheres"], 6, "{scene}");
    assert_eq!(scene["robots"]["texts"], 6, "{scene}");
    assert_eq!(scene["sweeps"]["cubes"], 6, "{scene}");
    assert_eq!(scene["area"]["line_points"], 4, "{scene}");
    assert!(scene["targets"]["cubes"].as_u64().unwrap() > 0, "{scene}");
    for entity in ["area", "targets", "sweeps", "links", "robots"] {
        assert_eq!(scene[entity]["frame_id"], "world", "{entity}");
    }
}

#[test]
fn a_served_episode_is_written_as_mcap_directly_and_logs_the_robots_that_missed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("served.mcap");
    let run = format!("fox-serve-{}", std::process::id());
    // No robot ever connects: every step misses every action, which the log says.
    let file = written_mcap(
        &[
            "serve",
            "--run",
            &run,
            "--robots",
            "3",
            "--steps",
            "4",
            "--deadline-ms",
            "10",
            "--startup-timeout-ms",
            "0",
            "--record",
            path.to_str().unwrap(),
        ],
        &path,
    );
    assert_eq!(file["scene_steps"], serde_json::json!([0, 1, 2, 3]));
    assert_eq!(file["channels"]["/log"]["schema"], "foxglove.Log");
    let logs = file["logs"].as_array().unwrap();
    assert_eq!(logs.len(), 4, "{logs:?}");
    for (step, log) in logs.iter().enumerate() {
        let message = log["message"].as_str().unwrap();
        assert!(
            message.starts_with(&format!("step {step}: robots [0, 1, 2] missed")),
            "{message}"
        );
        assert_eq!(log["level"], 3, "WARNING: {log}");
    }
    // world-sim's own reader takes the file it wrote as a record.
    let out = world_sim(&[
        "render",
        "--record",
        path.to_str().unwrap(),
        "--png",
        dir.path().join("png").to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_shipped_layout_draws_topics_and_fields_the_view_has() {
    let layout: Value = serde_json::from_str(include_str!("../../../docs/foxglove-layout.json"))
        .expect("the layout is JSON");
    let channels = episode::view::channels();
    let schema_of = |topic: &str| {
        let c = channels
            .iter()
            .find(|c| c.topic == topic)
            .unwrap_or_else(|| panic!("the layout draws {topic}, which the view lacks"));
        c.schema.clone()
    };
    let panels = layout["configById"].as_object().unwrap();
    let mut drawn = Vec::new();
    for (id, config) in panels {
        if id.starts_with("3D!") {
            drawn.extend(config["topics"].as_object().unwrap().keys().cloned());
        } else if id.starts_with("Plot!") {
            for path in config["paths"].as_array().unwrap() {
                let value = path["value"].as_str().unwrap();
                let (topic, fields) = value.split_once('.').unwrap();
                let schema: Value = serde_json::from_slice(&schema_of(topic).data).unwrap();
                // The first field of the path, before any slice or filter.
                let field = fields.split(['[', '{', '.']).next().unwrap();
                assert!(
                    schema["properties"].get(field).is_some(),
                    "{value}: {topic} has no field {field}"
                );
                drawn.push(topic.to_owned());
            }
        } else if id.starts_with("RosOut!") {
            drawn.push(config["topicToRender"].as_str().unwrap().to_owned());
        }
    }
    for topic in &drawn {
        schema_of(topic);
    }
    drawn.sort();
    drawn.dedup();
    assert_eq!(drawn, ["/coverage", "/latency", "/log", "/scene"]);
    // Every panel is placed in the layout.
    let placed = layout["layout"].to_string();
    for id in panels.keys() {
        assert!(placed.contains(id.as_str()), "{id} is not placed");
    }
}

#[test]
fn serving_on_a_taken_address_is_bad_input_and_leaves_an_earlier_record_alone() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let address = taken.local_addr().unwrap().to_string();
    let dir = tempfile::tempdir().unwrap();
    let record = dir.path().join("earlier.jsonl");
    std::fs::write(&record, "an earlier run's record\n").unwrap();
    let run = format!("fox-taken-{}", std::process::id());
    let out = world_sim(&[
        "serve",
        "--run",
        &run,
        "--robots",
        "2",
        "--steps",
        "2",
        "--foxglove",
        &address,
        "--record",
        record.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("Foxglove live view") && stderr.contains(&address),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(&record).unwrap(),
        "an earlier run's record\n"
    );
}
