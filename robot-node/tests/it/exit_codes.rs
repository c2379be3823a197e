//! `robot-node`'s exit codes follow the project's rule (README): 0 when the episode ended,
//! 2 for bad arguments or files, 1 for a failure while running, and 128 + n when signal n
//! stopped it (it ends its episode cleanly first). The replay's 0 and 2 are in
//! `bad_sensor_data.rs`.

use nalgebra::Vector2;
use std::process::{Command, Output, Stdio};
use std::time::Duration;
use tracking::Detections;

fn robot_node(run: &str) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_robot-node"));
    command
        .args(["--run", run, "--id", "0", "--policy", "myopic"])
        .env("RUST_LOG", "warn");
    command
}

fn run_name(test: &str) -> String {
    format!("exit-{}-{test}", std::process::id())
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

#[test]
fn bad_arguments_exit_2_naming_the_flag() {
    let output = robot_node(&run_name("args"))
        .args(["--hop-deadline-us", "soon"])
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(stderr(&output).contains("--hop-deadline-us"));
}

#[test]
fn a_decision_log_that_fills_up_while_running_exits_1() {
    let run = run_name("full");
    let log = std::env::temp_dir().join(format!("{run}.jsonl"));
    let line = |step| {
        serde_json::to_string(&Detections {
            step,
            robot: 0,
            pose: Vector2::new(50.0, 50.0),
            robots: Vec::new(),
            targets: Vec::new(),
        })
        .unwrap()
    };
    std::fs::write(&log, format!("{}\n{}\n", line(0), line(1))).unwrap();
    // /dev/full opens like any file and refuses every write: the first decision fails.
    let output = robot_node(&run)
        .arg("--replay")
        .arg(&log)
        .args(["--decisions", "/dev/full"])
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&log);
    let _ = wire::cleanup_run(&wire::RunName::new(&run).unwrap());
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    assert!(stderr(&output).contains("/dev/full"), "{}", stderr(&output));
}

#[test]
fn a_robot_stopped_by_sigterm_exits_143() {
    let run = run_name("term");
    // No world-sim: the robot waits for one.
    let mut robot = robot_node(&run).stderr(Stdio::null()).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let status = Command::new("kill")
        .args(["-TERM", &robot.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let status = robot.wait().unwrap();
    let _ = wire::cleanup_run(&wire::RunName::new(&run).unwrap());
    assert_eq!(status.code(), Some(128 + 15), "{status:?}");
}
