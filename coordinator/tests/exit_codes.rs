//! The coordinator's exit codes follow the project's rule (README): 0 on success, 2 when the
//! arguments or the files they name are at fault, 1 when something fails while running, and
//! a command stopped by signal n ends by it (the shell's 128 + n).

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
    // Checked before the data set is read: it does not exist either.
    for (option, value, says) in [
        ("--mlp", "32,0", "mlp layer 1"),
        ("--soft-labels", "0", "temperature above zero"),
    ] {
        let (code, stderr) = coordinator(&[
            "train",
            "--data",
            "/nonexistent-data",
            "--out",
            "/tmp/never.bundle",
            option,
            value,
        ]);
        assert_eq!(code, Some(2), "{option} {value}: {stderr}");
        assert!(stderr.contains(says), "{stderr}");
    }
    let (code, stderr) = coordinator(&["keygen", "--out", "/proc/no-such-dir/team"]);
    assert_eq!(code, Some(1), "a key that cannot be written: {stderr}");
}

#[test]
fn success_exits_0_and_sigterm_ends_a_long_command_by_that_signal() {
    use std::os::unix::process::ExitStatusExt;
    let dir = std::env::temp_dir().join(format!("coordinator-exit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let key = dir.join("team");
    let (code, stderr) = coordinator(&["keygen", "--out", key.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(dir.join("team.key").is_file() && dir.join("team.pub").is_file());
    let _ = std::fs::remove_dir_all(&dir);

    // An evaluation of this size takes minutes: stopped, it ends by the signal.
    let mut eval = Command::new(env!("CARGO_BIN_EXE_coordinator"))
        .args(["eval", "--robots", "100", "--trials", "100000"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(500));
    let kill = Command::new("kill")
        .args(["-TERM", &eval.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    assert_eq!(eval.wait().unwrap().signal(), Some(15));
}
