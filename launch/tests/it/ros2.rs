//! A team of ROS 2 robots: every robot-node driven over ROS 2 topics, in rmw_zenoh's wire
//! format, by its own Python driver (`examples/ros2_driver.py`: eclipse-zenoh and rosbags,
//! no code of this project) playing that robot's recorded sensor log makes the recorded
//! episode's decisions step by step (those of the same logs replayed without ROS 2 too),
//! publishes them as goals, primitives and diagnostics,
//! and shows in the ROS graph as rmw_zenoh's design says; bad ROS input is skipped with one
//! warning a kind, and the team goes on deciding.

use crate::common::{finish, spawn};
use crate::sensor_logs::{ROBOTS, Scratch, assert_same_actions, lines, record_steps, succeeded};
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use tracking::Primitive;
use wire::ros2::RosMessage;
use wire::ros2::message::{Detection3DArray, DiagnosticArray, PoseStamped, UInt8};

/// Slots long enough, and clocks allowed far enough apart, that a team sharing two cores
/// with the other tests keeps its slots; the 200-step, 100 ms goal is measured on a quiet
/// machine (`scripts/ros2_latency.py`, docs/results.md).
const PERIOD_MS: u64 = 250;
const CLOCK_SKEW: &str = "0.3";

/// Robot `id`'s sensor log in `logs`.
fn log(logs: &Path, id: u32) -> PathBuf {
    logs.join(format!("robot-{id}.jsonl"))
}

/// `launch router` on a free loopback port, killed when dropped.
struct Router {
    child: Child,
    endpoint: String,
}

impl Router {
    fn start() -> Router {
        let mut child = Command::new(env!("CARGO_BIN_EXE_launch"))
            .args(["router", "--zenoh-listen", "tcp/127.0.0.1:0"])
            .stdout(Stdio::piped())
            .spawn()
            .expect("the router starts");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let endpoint = line
            .trim()
            .strip_prefix("zenoh router listening on ")
            .unwrap_or_else(|| panic!("the router says where it listens: {line}"))
            .to_owned();
        Router { child, endpoint }
    }
}

impl Drop for Router {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// What a ROS 2 team did: the launcher's output and record, and each driver's view.
struct Driven {
    launch: Output,
    record: Vec<Value>,
    report: Value,
    /// `heard[id]`: what robot `id`'s driver read on its goal, primitive and diagnostics.
    heard: Vec<Vec<Value>>,
    graph: Value,
}

/// Runs the team of `logs` over ROS 2 for `steps` slots on `hosts` simulated hosts:
/// `launch --ros2` and one driver process per robot, on one router and one team clock.
fn drive(s: &Scratch, what: &str, logs: &Path, steps: u64, hosts: u32, misbehave: bool) -> Driven {
    let router = Router::start();
    let python = tests::python::interpreter(Path::new(env!("CARGO_TARGET_TMPDIR")));
    // Time for eight robot processes and eight Python interpreters to start.
    let epoch_ms = support::unix_time_ns() / 1_000_000 + 8_000 + 500 * u64::from(ROBOTS);
    let launcher = spawn(
        s.launch(what)
            .args([
                "--robots",
                &ROBOTS.to_string(),
                "--steps",
                &steps.to_string(),
                "--hosts",
                &hosts.to_string(),
            ])
            .args(["--policy", "gnn", "--period-ms", &PERIOD_MS.to_string()])
            .args([
                "--hop-deadline-us",
                "200000",
                "--clock-skew",
                CLOCK_SKEW,
                "--ros2",
            ])
            .args(["--ros-router", &router.endpoint])
            .args(["--clock-epoch-ms", &epoch_ms.to_string()])
            .arg("--record")
            .arg(s.path(&format!("{what}.jsonl")))
            .arg("--report")
            .arg(s.path(&format!("{what}.json"))),
    );
    let out = |id: u32| s.path(&format!("{what}-heard-{id}.jsonl"));
    let drivers: Vec<(u32, Child)> = (0..ROBOTS)
        .map(|id| {
            let mut driver = Command::new(&python);
            driver
                .arg(tests::python::ROS2_DRIVER)
                .arg("--log")
                .arg(log(logs, id))
                .args(["--robot", &id.to_string(), "--connect", &router.endpoint])
                .args(["--epoch-ms", &epoch_ms.to_string()])
                .args(["--period-ms", &PERIOD_MS.to_string()])
                .args(["--steps", &steps.to_string()])
                .arg("--out")
                .arg(out(id))
                .stderr(Stdio::piped());
            if id == 0 {
                driver
                    .arg("--graph")
                    .arg(s.path(&format!("{what}-graph.json")));
            }
            if misbehave {
                driver.arg("--misbehave");
            }
            (id, driver.spawn().expect("python runs"))
        })
        .collect();
    for (id, driver) in drivers {
        let done = driver.wait_with_output().unwrap();
        assert!(
            done.status.success(),
            "driver {id}: {}",
            String::from_utf8_lossy(&done.stderr)
        );
    }
    let launch = finish(launcher, what);
    succeeded(&launch);
    let report = std::fs::read_to_string(s.path(&format!("{what}.json"))).unwrap();
    let graph = std::fs::read_to_string(s.path(&format!("{what}-graph.json"))).unwrap();
    Driven {
        record: lines(&s.path(&format!("{what}.jsonl"))),
        report: serde_json::from_str(&report).unwrap(),
        heard: (0..ROBOTS).map(|id| lines(&out(id))).collect(),
        graph: serde_json::from_str(&graph).unwrap(),
        launch,
    }
}

/// The record of the team replaying `logs` on the same clock (`launch --replay-sensors`).
fn replay(s: &Scratch, logs: &Path) -> Vec<Value> {
    let record = s.path("replayed.jsonl");
    let launcher = spawn(
        s.launch("replayed")
            .args(["--policy", "gnn", "--period-ms", &PERIOD_MS.to_string()])
            .args(["--hop-deadline-us", "200000", "--clock-skew", CLOCK_SKEW])
            .arg("--replay-sensors")
            .arg(logs)
            .arg("--record")
            .arg(&record),
    );
    succeeded(&finish(launcher, "replayed"));
    lines(&record)
}

/// What the drivers read matches the record: a goal, a primitive and a diagnostic a step,
/// the goal where the primitive flies from the logged pose.
fn assert_heard_the_decisions(driven: &Driven, served: &[Value], logs: &Path) {
    let geometry = world_sim::Scenario::resolve("paper")
        .unwrap()
        .robot_config(ROBOTS as usize)
        .geometry;
    for (id, heard) in driven.heard.iter().enumerate() {
        let of =
            |topic: &str| -> Vec<&Value> { heard.iter().filter(|l| l["topic"] == topic).collect() };
        let (goals, primitives, diagnostics) = (of("goal"), of("primitive"), of("diagnostics"));
        assert_eq!(goals.len(), served.len(), "robot {id}: a goal a step");
        let poses = lines(&log(logs, id as u32));
        for (step, s) in served.iter().enumerate() {
            let action = s["actions"][id].as_u64().unwrap();
            assert_eq!(
                primitives[step]["primitive"], action,
                "robot {id} step {step}"
            );
            let values = &diagnostics[step]["values"];
            assert_eq!(values["step"], step.to_string(), "robot {id}: {values}");
            assert_eq!(values["primitive"], action.to_string());
            // WARN exactly when a safety rule chose, the rules the served robot applied.
            let rules: Vec<&str> = s["robots"][id]["safety"]
                .as_array()
                .map(|r| r.iter().map(|r| r.as_str().unwrap()).collect())
                .unwrap_or_default();
            assert_eq!(values["safety"], rules.join(","), "robot {id} step {step}");
            let level = if rules.is_empty() { 0 } else { 1 };
            assert_eq!(diagnostics[step]["level"], level, "robot {id} step {step}");
            let pose = &poses[step]["pose"];
            let from = tracking::Cell::new(
                pose[0].as_f64().unwrap() as i32,
                pose[1].as_f64().unwrap() as i32,
            );
            let primitive = Primitive::from_index(action as usize).unwrap();
            let to = geometry.destination(from, primitive);
            let goal = goals[step];
            assert_eq!(goal["frame"], "map");
            assert_eq!(
                (goal["x"].as_f64().unwrap(), goal["y"].as_f64().unwrap()),
                (f64::from(to.x), f64::from(to.y)),
                "robot {id} step {step}"
            );
        }
    }
}

/// The ROS graph as the first driver saw it: every robot-node a node with the publishers and
/// subscriptions rmw_zenoh would declare, with ROS 2 Jazzy's type hashes.
fn assert_graph(graph: &Value) {
    let hashes = &graph["hashes"];
    for (name, hash) in [
        (PoseStamped::NAME, PoseStamped::HASH),
        (Detection3DArray::NAME, Detection3DArray::HASH),
        (UInt8::NAME, UInt8::HASH),
        (DiagnosticArray::NAME, DiagnosticArray::HASH),
    ] {
        assert_eq!(hashes[name], hash, "rosbags' RIHS01 of {name}");
    }
    let tokens: Vec<Vec<&str>> = graph["tokens"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap().split('/').collect())
        .collect();
    for id in 0..ROBOTS {
        let ns = format!("%robot_{id}");
        let of_node: Vec<&Vec<&str>> = tokens
            .iter()
            .filter(|t| t.len() >= 9 && t[7] == ns && t[8] == "target_tracker")
            .collect();
        assert!(
            of_node
                .iter()
                .all(|t| t[0] == "@ros2_lv" && t[1] == "0" && t[6] == "%"),
            "{of_node:?}"
        );
        let node = of_node
            .iter()
            .filter(|t| t.len() == 9 && t[5] == "NN")
            .count();
        assert_eq!(node, 1, "robot {id}'s node: {of_node:?}");
        let (zid, nid) = (of_node[0][2], of_node[0][3]);
        assert!(of_node.iter().all(|t| t[2] == zid && t[3] == nid));
        for (kind, topic, type_name, hash) in [
            (
                "MS",
                format!("{ns}%pose"),
                PoseStamped::dds_name(),
                PoseStamped::HASH,
            ),
            (
                "MS",
                format!("{ns}%detections"),
                Detection3DArray::dds_name(),
                Detection3DArray::HASH,
            ),
            (
                "MP",
                format!("{ns}%goal"),
                PoseStamped::dds_name(),
                PoseStamped::HASH,
            ),
            (
                "MP",
                format!("{ns}%primitive"),
                UInt8::dds_name(),
                UInt8::HASH,
            ),
            (
                "MP",
                "%diagnostics".to_owned(),
                DiagnosticArray::dds_name(),
                DiagnosticArray::HASH,
            ),
        ] {
            let found = of_node.iter().any(|t| {
                t.len() == 13
                    && t[5] == kind
                    && t[9] == topic
                    && t[10] == type_name
                    && t[11] == hash
                    && t[12] == "::,10:,:,:,,"
            });
            assert!(found, "robot {id}: no {kind} token of {topic}: {of_node:?}");
        }
    }
}

/// One test, two teams in turn (not side by side: two teams of eight robots and eight Python
/// drivers on two cores would test the machine's load, not the runtime).
#[test]
fn a_team_driven_over_ros2_makes_the_recorded_decisions_even_through_bad_input() {
    const STEPS: u64 = 60;
    let s = Scratch::new("ros2");
    let logs = record_steps(&s, "gnn", None, STEPS);
    let served = lines(&s.path("served.jsonl"));
    let driven = drive(&s, "ros2", &logs, STEPS, 1, false);
    assert_eq!(driven.report["mode"], "ros2");
    assert_eq!(driven.report["steps"], STEPS);
    assert_eq!(driven.report["missed_actions"], 0);
    assert_same_actions(&served, &driven.record);
    assert_heard_the_decisions(&driven, &served, &logs);
    assert_graph(&driven.graph);
    // The same readings replayed from the sensor logs, with no ROS 2: the same decisions.
    let replayed = replay(&s, &logs);
    assert_eq!(replayed.len(), driven.record.len());
    for (r, d) in replayed.iter().zip(&driven.record) {
        assert_eq!(r["actions"], d["actions"], "replayed {r}\ndriven {d}");
    }
    let stderr = String::from_utf8_lossy(&driven.launch.stderr);
    assert!(!stderr.contains("WARN"), "{stderr}");

    // Over two hosts (robots on the second send their messages and actions over zenoh), each
    // driver also publishing one bad message a step before the good ones.
    const BAD_STEPS: u64 = 20;
    let driven = drive(&s, "ros2-bad", &logs, BAD_STEPS, 2, true);
    assert_same_actions(&served[..BAD_STEPS as usize], &driven.record);
    let stderr = String::from_utf8_lossy(&driven.launch.stderr);
    for (topic, problem) in [
        ("/robot_0/pose", "malformed samples"),
        ("/robot_0/pose", "samples of another type"),
        ("/robot_0/pose", "samples in another frame"),
        ("/robot_0/pose", "positions that are not finite"),
        ("/robot_0/detections", "stamps from the future"),
        ("/robot_0/pose", "old stamps"),
    ] {
        let said = stderr
            .lines()
            .filter(|l| l.contains(&format!("{topic}: ")) && l.contains(problem))
            .count();
        assert_eq!(said, 1, "{topic} {problem}: {stderr}");
    }
}

#[test]
fn ros2_launches_that_cannot_run_are_refused_before_anything_starts() {
    let s = Scratch::new("ros2-refused");
    for (extra, expected) in [
        (vec!["--ros2"], "--period-ms above 0"),
        (
            vec!["--ros2", "--period-ms", "100", "--replay-sensors", "."],
            "cannot be used with",
        ),
        (
            vec!["--clock-epoch-ms", "5"],
            "a team served by world-sim has none",
        ),
    ] {
        let output = finish(spawn(s.launch("refused").args(&extra)), "refused");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{extra:?}: {stderr}");
        assert!(stderr.contains(expected), "{extra:?}: {stderr}");
    }
}
