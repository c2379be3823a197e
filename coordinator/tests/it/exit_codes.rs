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
        ("--coverage-loss", "-1", "weight of zero or more"),
        ("--coverage-loss", "NaN", "weight of zero or more"),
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

/// coordinator does not catch SIGTERM: the kernel ends it where it is. What it promises is
/// in how it writes: a report file only whole, at the end (`support::write_atomically`:
/// a temporary file renamed over the path), and its table on stdout once the evaluation is
/// done. So an evaluation stopped mid-way leaves an earlier report at its path as it was,
/// no temporary file beside it, and no part of a table. (It opens no iceoryx2 run, so it has
/// nothing in /dev/shm to leave.)
#[test]
fn success_exits_0_and_sigterm_ends_a_long_command_by_that_signal() {
    use std::io::Read;
    use std::os::unix::process::ExitStatusExt;
    use std::time::{Duration, Instant};
    let dir = std::env::temp_dir().join(format!("coordinator-exit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let key = dir.join("team");
    let (code, stderr) = coordinator(&["keygen", "--out", key.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(dir.join("team.key").is_file() && dir.join("team.pub").is_file());
    let _ = std::fs::remove_dir_all(&dir);

    // An evaluation of this size takes minutes: it is stopped mid-way.
    let out = tempfile::tempdir().unwrap();
    let json = out.path().join("report.json");
    let earlier = "{\"an earlier report\": true}\n";
    std::fs::write(&json, earlier).unwrap();
    let mut eval = Command::new(env!("CARGO_BIN_EXE_coordinator"))
        .args(["eval", "--robots", "100", "--trials", "100000", "--json"])
        .arg(&json)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let kill = Command::new("kill")
        .args(["-TERM", &eval.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let (signalled, hang) = (Instant::now(), Duration::from_secs(180));
    let status = loop {
        if let Some(status) = eval.try_wait().unwrap() {
            break status;
        }
        if signalled.elapsed() > hang {
            let _ = eval.kill();
            let _ = eval.wait();
            panic!("coordinator eval still ran {hang:?} after SIGTERM");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(status.signal(), Some(15), "{status:?}");
    let mut stdout = String::new();
    eval.stdout
        .take()
        .unwrap()
        .read_to_string(&mut stdout)
        .unwrap();
    assert!(stdout.is_empty(), "a stopped evaluation printed {stdout:?}");
    assert_eq!(
        std::fs::read_to_string(&json).unwrap(),
        earlier,
        "the earlier report was touched"
    );
    let beside: Vec<String> = std::fs::read_dir(out.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(beside, ["report.json"], "only the earlier report is there");
}
