//! Independent readers in Python, for tests that check an output with a tool that is not the
//! writer's own: `python/foxglove_check.py` reads MCAP files with the `mcap` package and the
//! live view as a Foxglove WebSocket client.
//!
//! They run in a virtual environment the first test that needs it makes under the target
//! directory's `tmp/` (pip from PyPI, the pinned `python/requirements.txt`), reused by later
//! runs and by `scripts/live_view_cost.py`.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;

/// The packages the readers import, pinned.
const REQUIREMENTS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/python/requirements.txt");

/// The ROS 2 robot driver users adapt (`examples/ros2_driver.py`): eclipse-zenoh and
/// rosbags publishing as rmw_zenoh does, the tests' ROS 2 robot.
pub const ROS2_DRIVER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/ros2_driver.py");

/// The reader script.
pub const FOXGLOVE_CHECK: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/python/foxglove_check.py");

/// Serializes the making of the environment between the tests of one binary (a file lock
/// serializes it between processes).
static MAKING: Mutex<()> = Mutex::new(());

/// The Python interpreter of the readers' virtual environment under `target_tmp` (the test's
/// `CARGO_TARGET_TMPDIR`), made on first use.
///
/// # Panics
/// If `python3 -m venv` or pip fails: the test cannot run without its reader.
pub fn interpreter(target_tmp: &Path) -> PathBuf {
    let _making = MAKING.lock().unwrap_or_else(|e| e.into_inner());
    std::fs::create_dir_all(target_tmp).expect("the target's tmp directory");
    let lock = std::fs::File::create(target_tmp.join("python-readers.lock"))
        .expect("the environment's lock file");
    lock.lock().expect("lock the environment");
    let dir = target_tmp.join("python-readers");
    let python = dir.join("bin").join("python");
    let wanted = std::fs::read_to_string(REQUIREMENTS).expect("the requirements are readable");
    // Holds the requirements it was made with: a change of pins makes it again.
    let ready = dir.join("installed.txt");
    if python.exists() && std::fs::read_to_string(&ready).is_ok_and(|installed| installed == wanted)
    {
        return python;
    }
    run(Command::new("python3")
        .args(["-m", "venv", "--clear"])
        .arg(&dir));
    run(Command::new(&python)
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "-r",
        ])
        .arg(REQUIREMENTS));
    std::fs::write(&ready, wanted).expect("mark the environment ready");
    python
}

/// `foxglove_check.py mcap FILE`: what the `mcap` package reads in `file`.
pub fn read_mcap(target_tmp: &Path, file: &Path) -> serde_json::Value {
    let out = Command::new(interpreter(target_tmp))
        .arg(FOXGLOVE_CHECK)
        .arg("mcap")
        .arg(file)
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "the MCAP reader failed on {}: {}",
        file.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("the reader prints JSON")
}

/// `foxglove_check.py live ADDR`, started: a Foxglove WebSocket client of `address` that
/// subscribes to every channel and, once the server closes, prints what it got
/// (see [`finish`]).
pub fn watch_live(target_tmp: &Path, address: &str) -> Child {
    watch_live_offering(target_tmp, address, "foxglove.sdk.v1")
}

/// [`watch_live`], the client offering `subprotocol` (the older `foxglove.websocket.v1`
/// is what Lichtblick and the npm `@foxglove/ws-protocol` client offer).
pub fn watch_live_offering(target_tmp: &Path, address: &str, subprotocol: &str) -> Child {
    Command::new(interpreter(target_tmp))
        .arg(FOXGLOVE_CHECK)
        .arg("live")
        .arg(address)
        .args(["120", subprotocol])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python runs")
}

/// What a client of [`watch_live`] printed.
pub fn finish(client: Child) -> serde_json::Value {
    let out = client.wait_with_output().expect("the client ends");
    assert!(
        out.status.success(),
        "the Foxglove client failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("the client prints JSON")
}

fn run(command: &mut Command) {
    let out = command.output().expect("the command runs");
    assert!(
        out.status.success(),
        "{command:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}
