//! The launcher as a user runs it: a real team of processes started, supervised and stopped
//! by `launch`, then its report, and nothing left behind (no process, no iceoryx2 file).
//!
//! Covers a clean run, a second launch of a running run name, Ctrl-C, a robot killed with
//! SIGKILL and respawned, and a world-sim that dies.

use crate::common;

use common::{HANG, finish, pid_of, processes_naming, signal, spawn};
use launch::report::latencies::{RELATIVE_PRECISION, nearest_rank};
use serde_json::Value;
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Output};
use std::time::{Duration, Instant};
use wire::{RunName, leftover_files};

/// A run name, and a scratch folder, that no other test uses.
struct Scratch {
    run: String,
    dir: PathBuf,
}

impl Scratch {
    fn new(test: &str) -> Scratch {
        let run = format!("lt-{test}-{}", std::process::id());
        let dir = std::env::temp_dir().join(&run);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch { run, dir }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    fn launch(&self) -> Command {
        let mut command = Command::new(env!("CARGO_BIN_EXE_launch"));
        command.args(["--run", &self.run]).env("RUST_LOG", "info");
        command
    }

    /// `launch` with a decent team of `robots` for `steps`, reporting to `report.json`.
    fn team(&self, robots: u32, steps: u64) -> Command {
        let mut command = self.launch();
        command
            .args([
                "--robots",
                &robots.to_string(),
                "--steps",
                &steps.to_string(),
            ])
            .args(["--policy", "decent", "--hop-deadline-us", "200000"])
            .args(["--deadline-ms", "5000", "--stop-timeout-ms", "5000"])
            .arg("--report")
            .arg(self.path("report.json"))
            .arg("--record")
            .arg(self.path("record.jsonl"));
        command
    }

    fn report(&self) -> Value {
        let text = std::fs::read_to_string(self.path("report.json")).expect("a report");
        serde_json::from_str(&text).expect("the report is JSON")
    }

    fn recorded_steps(&self) -> usize {
        std::fs::read_to_string(self.path("record.jsonl"))
            .map(|t| t.lines().count())
            .unwrap_or(0)
    }

    /// Waits until world-sim has recorded `steps` steps.
    fn wait_for_steps(&self, steps: usize, launcher: &mut Child) {
        let start = Instant::now();
        while self.recorded_steps() < steps {
            if let Some(status) = launcher.try_wait().unwrap() {
                panic!("launch ended early: {status}");
            }
            assert!(start.elapsed() < HANG, "no progress: the team hangs");
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Launches a decent team of `robots` for `steps` with the launch file `file`, kills
    /// robot 2 once 3 steps are recorded, and returns the report of a launch that must
    /// succeed and complete.
    fn kill_robot_2_at_step_3(&self, robots: u32, steps: u64, file: &str) -> Value {
        let path = self.path("team.toml");
        std::fs::write(&path, file).unwrap();
        let mut command = self.team(robots, steps);
        command.arg("--file").arg(&path);
        let mut launcher = spawn(&mut command);
        self.wait_for_steps(3, &mut launcher);
        signal(pid_of(&self.run, &["--id 2"]), "KILL");
        let output = finish(launcher, "team");
        assert!(output.status.success(), "{}", show(&output));
        let report = self.report();
        assert_eq!(report["end"], "completed");
        report
    }

    /// Nothing of the run is left: no process naming it, no iceoryx2 file.
    fn assert_nothing_left(&self) {
        let left = processes_naming(&self.run);
        assert!(left.is_empty(), "processes left: {left:?}");
        let files = leftover_files(&RunName::new(&self.run).unwrap()).unwrap();
        assert!(files.is_empty(), "iceoryx2 files left: {files:?}");
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        for (pid, _) in processes_naming(&self.run) {
            let _ = Command::new("kill")
                .args(["-KILL", &pid.to_string()])
                .status();
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn show(output: &Output) -> String {
    format!(
        "status {}\n--- stdout\n{}\n--- stderr\n{}",
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

fn code(status: ExitStatus) -> Option<i32> {
    status.code()
}

#[test]
fn a_team_of_four_runs_and_reports() {
    let s = Scratch::new("clean");
    let output = finish(spawn(&mut s.team(4, 6)), "team");
    assert!(output.status.success(), "{}", show(&output));
    let report = s.report();
    assert_eq!(report["robots"], 4);
    assert_eq!(report["steps"], 6);
    assert_eq!(report["steps_requested"], 6);
    assert_eq!(report["policy"], "decent");
    assert_eq!(report["end"], "completed");
    assert_eq!(report["missed_actions"], 0, "{}", show(&output));
    // The figures are the record's, the one this run wrote: the coverage summed over its
    // steps, and each latency the value at its nearest rank among the record's (to the
    // histograms' stated precision; the largest exactly).
    let lines = record_lines(&s);
    assert_eq!(lines.len(), 6, "a line per step");
    let total = |key: &str| lines.iter().map(|l| l[key].as_u64().unwrap()).sum::<u64>();
    let (covered, greedy) = (total("covered"), total("greedy_covered"));
    assert_eq!(report["covered"], covered);
    assert_eq!(report["greedy_covered"], greedy);
    assert!(greedy > 0, "the greedy covers some target");
    let ratio = report["coverage_ratio"].as_f64().expect("a coverage ratio");
    let expected = covered as f64 / greedy as f64;
    assert!(
        (ratio - expected).abs() <= 1e-12 * expected,
        "ratio {ratio}, the record's {covered} / {greedy}"
    );
    let robots = || lines.iter().flat_map(|l| l["robots"].as_array().unwrap());
    let measured: [(&str, Vec<f64>); 3] = [
        (
            "decision_latency_us",
            robots().filter_map(|r| r["decision_us"].as_f64()).collect(),
        ),
        (
            "compute_us",
            robots().filter_map(|r| r["compute_us"].as_f64()).collect(),
        ),
        (
            "team_step_latency_us",
            lines
                .iter()
                .filter_map(|l| l["team_latency_us"].as_f64())
                .collect(),
        ),
    ];
    // The floor: the run's compute and one hop per exchange of decent (one a decision).
    let floor = &report["floor"];
    assert_eq!(floor["exchanges"], 1, "{floor}");
    assert_eq!(floor["compute_us"], report["compute_us"]["p50"], "{floor}");
    let (hop, at) = (
        floor["hop_us"].as_f64().unwrap(),
        floor["floor_us"].as_f64().unwrap(),
    );
    assert!(hop > 0.0, "{floor}");
    let compute = report["compute_us"]["p50"].as_f64().unwrap();
    assert!((at - (compute + hop)).abs() < 1e-9, "{floor}");
    assert!(
        String::from_utf8_lossy(&output.stdout).contains("floor "),
        "the table states the floor"
    );
    for (key, mut values) in measured {
        values.sort_by(f64::total_cmp);
        let q = &report[key];
        assert_eq!(q["count"], values.len() as u64, "{key}: {q}");
        for (p, percentile) in [("p50", 50.0), ("p90", 90.0), ("p99", 99.0)] {
            let at_rank = nearest_rank(&values, percentile).expect("values");
            let reported = q[p].as_f64().expect("a percentile");
            // The histogram keeps nanoseconds: half of one is the rounding of a value.
            assert!(
                (reported - at_rank).abs() <= RELATIVE_PRECISION * at_rank + 5e-4,
                "{key}.{p} is {reported}, the record's value at its rank {at_rank}: {q}"
            );
        }
        let max = *values.last().expect("values");
        let reported = q["max"].as_f64().expect("a max");
        assert!(
            (reported - max).abs() <= 1e-9 * max.max(1.0),
            "{key}.max is {reported}, the record's {max}: {q}"
        );
    }
    let per_robot = report["per_robot"].as_array().unwrap();
    assert_eq!(per_robot.len(), 4);
    for robot in per_robot {
        let answered = robots().filter(|r| r["id"] == robot["id"]).count();
        assert_eq!(robot["steps"], answered as u64, "{robot}");
    }
    assert!(report["weights_versions"].is_array());
    assert_eq!(report["deaths"], serde_json::json!([]));
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("of greedy"), "{stdout}");
    assert!(stdout.contains("team step"), "{stdout}");
    s.assert_nothing_left();
}

#[test]
fn a_second_launch_of_a_running_run_is_refused_and_ctrl_c_stops_the_first() {
    let s = Scratch::new("twice");
    let mut first = spawn(&mut s.team(4, 1_000_000));
    s.wait_for_steps(2, &mut first);

    let second = s.team(4, 5).output().unwrap();
    assert!(!second.status.success(), "{}", show(&second));
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert!(
        stderr.contains(&format!("run `{}` is already running", s.run)),
        "{stderr}"
    );
    assert!(s.recorded_steps() >= 2, "the first run's record is intact");

    signal(first.id(), "INT");
    let output = finish(first, "team");
    assert_eq!(code(output.status), Some(130), "{}", show(&output));
    let report = s.report();
    assert_eq!(report["end"], "interrupted");
    assert!(report["steps"].as_u64().unwrap() >= 2);
    s.assert_nothing_left();
}

#[test]
fn a_killed_robot_is_reported_and_respawned() {
    let s = Scratch::new("respawn");
    let report = s.kill_robot_2_at_step_3(4, 60, "respawn = true\n");
    assert_eq!(report["steps"], 60);
    let deaths = report["deaths"].as_array().unwrap();
    assert_eq!(deaths.len(), 1, "{report}");
    assert_eq!(deaths[0]["id"], 2);
    assert_eq!(deaths[0]["status"], "signal 9 (SIGKILL)");
    assert_eq!(deaths[0]["respawned"], true);
    assert!(deaths[0]["step"].as_u64().unwrap() >= 3);
    assert_eq!(report["respawns"], 1);
    s.assert_nothing_left();
}

#[test]
fn a_team_woken_one_robot_at_a_time_is_not_stalled_by_a_dead_robot() {
    let s = Scratch::new("gate");
    let report = s.kill_robot_2_at_step_3(6, 40, "respawn = true\nwake_limit = 1\n");
    assert_eq!(report["steps"], 40);
    assert_eq!(report["wake_limit"], 1);
    // Only the dead robot misses actions: the gate woke everyone else without it. (That the
    // gate holds the next group back at all is `processes.rs`'s
    // `the_wake_gate_keeps_robots_of_different_groups_from_deciding_at_once`.)
    for line in record_lines(&s) {
        let missing = line["missing"].as_array().unwrap();
        assert!(missing.iter().all(|m| m == 2), "{line}");
    }
    s.assert_nothing_left();
}

#[test]
fn a_robot_respawned_after_a_push_decides_with_the_teams_weights() {
    let s = Scratch::new("respawnpush");
    let file = s.path("team.toml");
    std::fs::write(&file, "respawn = true\n").unwrap();
    let mut command = s.launch();
    command
        .args(["--robots", "6", "--steps", "150", "--policy", "gnn"])
        .args(["--period-ms", "20", "--hop-deadline-us", "200000"])
        .args(["--deadline-ms", "5000", "--stop-timeout-ms", "5000"])
        .arg("--file")
        .arg(&file)
        .arg("--report")
        .arg(s.path("report.json"))
        .arg("--record")
        .arg(s.path("record.jsonl"));
    let mut launcher = spawn(&mut command);
    s.wait_for_steps(5, &mut launcher);
    let outcome = coordinator::push::push(&coordinator::push::Push {
        run: &RunName::new(&s.run).unwrap(),
        bundle: &common::other_bundle(),
        version: Some(2),
        key: None,
        switch_at: None,
        timeout: Duration::from_secs(30),
        network: None,
    })
    .unwrap();
    let coordinator::push::PushOutcome::Switched { version: 2, step } = outcome else {
        panic!("the push was not taken: {outcome:?}");
    };
    // The pusher is gone; the robot killed now restarts on its --weights bundle (version 1).
    s.wait_for_steps(step as usize + 3, &mut launcher);
    signal(pid_of(&s.run, &["--id 3"]), "KILL");
    let output = finish(launcher, "team");
    assert!(output.status.success(), "{}", show(&output));
    let report = s.report();
    let deaths = report["deaths"].as_array().unwrap();
    assert_eq!(deaths.len(), 1, "{report}");
    assert_eq!(deaths[0]["respawned"], true);
    let died = deaths[0]["step"].as_u64().unwrap();
    let back: Vec<Value> = record_lines(&s)
        .into_iter()
        .filter(|l| l["step"].as_u64().unwrap() > died)
        .filter_map(|l| {
            l["robots"]
                .as_array()?
                .iter()
                .find(|r| r["id"] == 3)
                .cloned()
        })
        .collect();
    assert!(!back.is_empty(), "robot 3 came back");
    for r in &back {
        assert_eq!(r["weights_version"], 2, "the respawned robot: {r}");
    }
    s.assert_nothing_left();
}

#[test]
fn a_dead_simulator_stops_the_team_and_fails_the_launch() {
    let s = Scratch::new("simdies");
    let mut launcher = spawn(&mut s.team(4, 1_000_000));
    s.wait_for_steps(2, &mut launcher);
    // Only the simulator is told the scenario.
    signal(pid_of(&s.run, &["--scenario paper"]), "KILL");
    let output = finish(launcher, "team");
    assert_eq!(code(output.status), Some(1), "{}", show(&output));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("world-sim died"), "{stderr}");
    let report = s.report();
    assert_eq!(report["end"], "simulator failed");
    assert!(report["steps"].as_u64().unwrap() >= 2);
    // Flushed per step: every step played is a whole line.
    let lines = record_lines(&s);
    assert!(lines.len() >= 2, "{} lines", lines.len());
    for (i, line) in lines.iter().enumerate() {
        assert_eq!(line["step"], i as u64, "{line}");
    }
    s.assert_nothing_left();
}

#[test]
fn a_bad_launch_file_names_file_line_and_key() {
    let s = Scratch::new("badfile");
    let file = s.path("team.toml");
    std::fs::write(&file, "robots = 4\nrespwn = true\n").unwrap();
    let output = s.launch().arg("--file").arg(&file).output().unwrap();
    assert_eq!(code(output.status), Some(2), "bad input");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains(&format!("launch file {}:2:1: key `respwn`", file.display())),
        "{stderr}"
    );
    s.assert_nothing_left();
}

#[test]
fn hosts_outside_one_to_the_team_size_are_refused_before_any_process_starts() {
    let s = Scratch::new("badhosts");
    for hosts in ["0", "5"] {
        let output = s
            .launch()
            .args(["--robots", "4", "--hosts", hosts])
            .output()
            .unwrap();
        assert_eq!(
            code(output.status),
            Some(2),
            "--hosts {hosts}: {}",
            show(&output)
        );
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains("--hosts"), "{stderr}");
    }
    s.assert_nothing_left();
}

#[test]
fn a_team_over_two_hosts_reports_its_transports() {
    let s = Scratch::new("twohosts");
    let output = s.team(6, 12).args(["--hosts", "2"]).output().unwrap();
    assert!(output.status.success(), "{}", show(&output));
    let report = s.report();
    assert_eq!(report["hosts"], 2);
    assert_eq!(report["transport"], "iceoryx2+zenoh");
    assert_eq!(report["missed_actions"], 0);
    let messages = &report["messages"];
    for key in ["iceoryx2_sent", "zenoh_sent"] {
        assert!(messages[key].as_u64().unwrap() > 0, "{key}: {messages}");
    }
    assert_eq!(messages["zenoh_dropped"], 0);
    s.assert_nothing_left();
    // The router the launcher ran said where it listened; nothing listens there any more.
    let stderr = String::from_utf8_lossy(&output.stderr);
    let (_, rest) = stderr
        .split_once("zenoh router listening on tcp/")
        .expect("the launcher says where its router listens");
    let address: String = rest
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.' || *c == ':')
        .collect();
    let address: std::net::SocketAddr = address.parse().expect("an address and port");
    assert_ne!(address.port(), 0, "the router says the port it got");
    assert!(
        std::net::TcpStream::connect_timeout(&address, std::time::Duration::from_secs(1)).is_err(),
        "the router's port {address} is closed"
    );
}

/// One line of world-sim's record, as the test needs it.
fn record_lines(s: &Scratch) -> Vec<Value> {
    std::fs::read_to_string(s.path("record.jsonl"))
        .expect("a record")
        .lines()
        .map(|l| serde_json::from_str(l).expect("every record line is JSON"))
        .collect()
}

#[test]
fn a_slow_robot_is_timed_out_per_hop_and_the_team_goes_on() {
    const SLOW_US: u64 = 300_000;
    const HOP_US: u64 = 20_000;
    let s = Scratch::new("slow");
    let file = s.path("team.toml");
    std::fs::write(
        &file,
        format!("[[robot]]\nid = 2\nargs = [\"--slow-us\", \"{SLOW_US}\"]\n"),
    )
    .unwrap();
    let mut command = s.launch();
    command
        .args(["--robots", "4", "--steps", "8", "--policy", "decent"])
        .args(["--hop-deadline-us", &HOP_US.to_string()])
        .args(["--deadline-ms", "5000"])
        .arg("--file")
        .arg(&file)
        .arg("--report")
        .arg(s.path("report.json"))
        .arg("--record")
        .arg(s.path("record.jsonl"));
    let output = finish(spawn(&mut command), "team");
    assert!(output.status.success(), "{}", show(&output));
    let report = s.report();
    assert_eq!(report["end"], "completed");
    assert_eq!(report["steps"], 8);
    assert_eq!(
        report["missed_actions"], 0,
        "the slow robot still acts in time"
    );

    let lines = record_lines(&s);
    assert_eq!(lines.len(), 8);
    let mut neighbours_timed_out = 0;
    for line in &lines {
        let robots = line["robots"].as_array().unwrap();
        assert_eq!(robots.len(), 4, "every robot answered: {line}");
        for r in robots {
            let decision = r["decision_us"].as_f64().unwrap();
            if r["id"] == 2 {
                assert!(decision >= SLOW_US as f64, "robot 2 is slow: {r}");
            } else {
                // Others wait for robot 2 one hop deadline per step, not its whole delay.
                assert!(
                    decision < SLOW_US as f64,
                    "robot {} waited out robot 2: {r}",
                    r["id"]
                );
                neighbours_timed_out += r["missed"].as_u64().unwrap();
            }
        }
        let team = line["team_latency_us"].as_f64().unwrap();
        assert!(
            team >= SLOW_US as f64,
            "the step waits for the slow robot's action"
        );
    }
    assert!(
        neighbours_timed_out > 0,
        "robot 2's neighbours gave up on it at the hop deadline"
    );
    s.assert_nothing_left();
}

/// The neighbour messages the robots sent over zenoh at `step` of a record, and how many of
/// them were dropped.
fn network_messages(line: &Value) -> (u64, u64) {
    line["robots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let sent = &r["sent"];
            (
                sent["network"].as_u64().unwrap(),
                sent["network_dropped"].as_u64().unwrap(),
            )
        })
        .fold((0, 0), |(a, b), (c, d)| (a + c, b + d))
}

#[test]
fn a_partitioned_host_is_cut_off_then_rejoins_and_nothing_crashes() {
    let s = Scratch::new("partition");
    let output = s
        .team(8, 24)
        .args(["--hosts", "2", "--partition", "1:6..14"])
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", show(&output));
    let lines = record_lines(&s);
    assert_eq!(lines.len(), 24);
    let (mut cut, mut healed) = (0, 0);
    for line in &lines {
        assert_eq!(line["missing"], serde_json::json!([]), "every robot acts");
        let step = line["step"].as_u64().unwrap();
        let (sent, dropped) = network_messages(line);
        if (6..14).contains(&step) {
            assert_eq!(dropped, sent, "step {step}: nothing crosses the partition");
            cut += sent;
        } else {
            assert_eq!(dropped, 0, "step {step}: the hosts talk");
            healed += sent;
        }
    }
    assert!(
        cut > 0 && healed > 0,
        "cross-host neighbours: {cut} cut, {healed} healed"
    );
    let report = s.report();
    assert!(report["messages"]["zenoh_dropped"].as_u64().unwrap() >= cut);
    assert!(report["missed_neighbour_messages"].as_u64().unwrap() > 0);
    s.assert_nothing_left();
}

#[test]
fn lost_links_drop_about_the_asked_share_and_the_episode_completes() {
    let s = Scratch::new("loss");
    let output = s
        .team(8, 60)
        .args(["--hosts", "2", "--link-loss", "0.5", "--seed", "4"])
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", show(&output));
    let lines = record_lines(&s);
    assert_eq!(lines.len(), 60);
    assert!(lines.iter().all(|l| l["missing"] == serde_json::json!([])));
    let (sent, dropped) = lines
        .iter()
        .map(network_messages)
        .fold((0, 0), |(a, b), (c, d)| (a + c, b + d));
    let share = dropped as f64 / sent as f64;
    assert!(
        sent >= 40 && (0.3..0.7).contains(&share),
        "{dropped} of {sent} dropped"
    );
    s.assert_nothing_left();
}

#[test]
fn the_shipped_default_beats_myopic_on_the_same_episode() {
    let s = Scratch::new("default");
    let ratio = |policy: Option<&str>| {
        let mut command = s.launch();
        command.args(["--robots", "20", "--steps", "60", "--seed", "4"]);
        command.args(["--deadline-ms", "5000"]);
        if let Some(policy) = policy {
            command.args(["--policy", policy]);
        }
        let output = command
            .arg("--report")
            .arg(s.path("report.json"))
            .output()
            .unwrap();
        assert!(output.status.success(), "{}", show(&output));
        let report = s.report();
        assert_eq!(report["missed_actions"], 0, "{report}");
        report["coverage_ratio"].as_f64().expect("a coverage ratio")
    };
    // No --policy and no --weights: the README's command, gnn with the shipped bundle.
    let (gnn, myopic) = (ratio(None), ratio(Some("myopic")));
    assert!(gnn > myopic, "gnn {gnn:.3} against myopic {myopic:.3}");
    s.assert_nothing_left();
}

#[test]
fn a_team_too_large_for_the_wire_and_garbage_weights_are_refused_before_any_process_starts() {
    let s = Scratch::new("upfront");
    let garbage = s.path("garbage.bundle");
    std::fs::write(&garbage, "not a bundle").unwrap();
    let too_many = ["--robots", "600"];
    let bad_weights = ["--robots", "6", "--weights", garbage.to_str().unwrap()];
    for (args, names) in [
        (&too_many[..], "--robots 600"),
        (&bad_weights[..], "garbage.bundle"),
    ] {
        let output = s
            .launch()
            .args(args)
            .arg("--record")
            .arg(s.path("record.jsonl"))
            .output()
            .unwrap();
        assert_eq!(code(output.status), Some(2), "{}", show(&output));
        let stderr = String::from_utf8_lossy(&output.stderr);
        let errors: Vec<&str> = stderr
            .lines()
            .filter(|l| l.starts_with("launch:"))
            .collect();
        assert_eq!(errors.len(), 1, "one error line: {stderr}");
        assert!(errors[0].contains(names), "{stderr}");
        assert!(
            output.stdout.is_empty(),
            "no report of a run that never started"
        );
        assert!(!s.path("record.jsonl").exists(), "nothing started");
    }
    s.assert_nothing_left();
}

#[test]
fn link_faults_on_one_host_are_refused() {
    let s = Scratch::new("faults1host");
    let output = s
        .launch()
        .args(["--robots", "4", "--link-loss", "0.1"])
        .output()
        .unwrap();
    assert_eq!(code(output.status), Some(2), "{}", show(&output));
    assert!(String::from_utf8_lossy(&output.stderr).contains("--hosts above 1"));
    s.assert_nothing_left();
}
