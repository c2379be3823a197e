//! The coordinator's exit codes follow the project's rule: 2 when the arguments or the files
//! they name are at fault, 1 when something fails while running.

use std::process::Command;

fn coordinator(args: &[&str]) -> (Option<i32>, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_coordinator"))
        .args(args)
        .output()
        .unwrap();
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn bad_input_exits_2_and_a_failure_while_running_exits_1() {
    let shipped = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/weights/default.bundle"
    );
    let run = format!("no-such-run-{}", std::process::id());
    let (code, stderr) = coordinator(&["push", "--run", &run, "--weights", shipped]);
    assert_eq!(code, Some(2), "a run that is not running: {stderr}");
    let (code, stderr) = coordinator(&["push", "--run", &run, "--weights", "/nonexistent.bundle"]);
    assert_eq!(code, Some(2), "a bundle that cannot be read: {stderr}");
    assert!(stderr.contains("/nonexistent.bundle"), "{stderr}");
    let (code, stderr) = coordinator(&["keygen", "--out", "/proc/no-such-dir/team"]);
    assert_eq!(code, Some(1), "a key that cannot be written: {stderr}");
}
