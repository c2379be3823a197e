//! A team without world-sim: the sensor logs a served episode wrote
//! (`launch --record-sensors`), replayed on the team clock by `launch --replay-sensors`
//! with no simulator process, give the recorded episode's actions, step by step, for gnn
//! and decent, and a weights switch pushed while recording is replayed with them.

use crate::common;

use common::{HANG, finish, spawn};

use serde_json::Value;
use std::cell::RefCell;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};
use wire::{RunName, leftover_files};

pub(crate) const ROBOTS: u32 = 8;
const STEPS: u64 = 20;

/// A scratch folder and run names no other test uses.
pub(crate) struct Scratch {
    name: String,
    dir: PathBuf,
    /// The runs launched, whose processes a failed or hung test must not leave running.
    runs: RefCell<Vec<String>>,
}

impl Scratch {
    pub(crate) fn new(test: &str) -> Scratch {
        let name = format!("sl-{test}-{}", std::process::id());
        let dir = std::env::temp_dir().join(&name);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch {
            name,
            dir,
            runs: RefCell::new(Vec::new()),
        }
    }

    pub(crate) fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    pub(crate) fn run(&self, what: &str) -> String {
        format!("{}-{what}", self.name)
    }

    pub(crate) fn launch(&self, what: &str) -> Command {
        let run = self.run(what);
        let mut command = Command::new(env!("CARGO_BIN_EXE_launch"));
        command.args(["--run", &run]).env("RUST_LOG", "warn");
        let mut runs = self.runs.borrow_mut();
        if !runs.contains(&run) {
            runs.push(run);
        }
        command
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        // After a failure (a hang included) nothing of the test goes on running: every
        // process naming one of its runs, launcher, world-sim and robots, is killed.
        for run in self.runs.borrow().iter() {
            for (pid, _) in common::processes_naming(run) {
                let _ = Command::new("kill")
                    .args(["-KILL", &pid.to_string()])
                    .status();
            }
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Waits within [`HANG`] until `ready` while the `what` launch runs; fails if it ends
/// first, or kills it and fails if `ready` never comes.
fn wait_until(launcher: &mut Child, what: &str, mut ready: impl FnMut() -> bool) {
    let start = Instant::now();
    while !ready() {
        if let Some(status) = launcher.try_wait().unwrap() {
            let mut stderr = String::new();
            if let Some(mut pipe) = launcher.stderr.take() {
                let _ = pipe.read_to_string(&mut stderr);
            }
            panic!("the {what} launch ended ({status}) before the test could go on: {stderr}");
        }
        if start.elapsed() > HANG {
            let _ = launcher.kill();
            let _ = launcher.wait();
            panic!("the {what} launch did not get there within {HANG:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

pub(crate) fn succeeded(output: &Output) -> &Output {
    assert!(
        output.status.success(),
        "launch failed: {}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

pub(crate) fn lines(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect()
}

/// Records a served episode of `policy` with every robot's sensor log (pushing `push`, a
/// bundle, once a few steps are recorded), then replays the logs with no world-sim; returns
/// the served record and the replayed one.
fn record_and_replay(s: &Scratch, policy: &str, push: Option<&[u8]>) -> (Vec<Value>, Vec<Value>) {
    let logs = record(s, policy, push);
    let launcher = spawn(
        s.launch("replayed")
            .args(["--policy", policy, "--period-ms", "500"])
            .args(["--hop-deadline-us", "200000"])
            .arg("--replay-sensors")
            .arg(&logs)
            .arg("--record")
            .arg(s.path("replayed.jsonl"))
            .arg("--report")
            .arg(s.path("replayed.json")),
    );
    let replayed = succeeded(&finish(launcher, "replayed")).stdout.clone();
    let table = String::from_utf8_lossy(&replayed);
    assert!(table.contains("replaying"), "{table}");
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(s.path("replayed.json")).unwrap()).unwrap();
    assert_eq!(report["mode"], "replay");
    assert_eq!(report["robots"], ROBOTS);
    for what in ["served", "replayed"] {
        let left = leftover_files(&RunName::new(&s.run(what)).unwrap()).unwrap();
        assert!(left.is_empty(), "{what}: iceoryx2 files left: {left:?}");
    }
    (
        lines(&s.path("served.jsonl")),
        lines(&s.path("replayed.jsonl")),
    )
}

/// Records a served episode of `policy` with every robot's sensor log, pushing `push` once
/// a few steps are recorded; returns the logs' folder.
fn record(s: &Scratch, policy: &str, push: Option<&[u8]>) -> PathBuf {
    record_steps(s, policy, push, STEPS)
}

/// [`record`], `steps` long.
pub(crate) fn record_steps(s: &Scratch, policy: &str, push: Option<&[u8]>, steps: u64) -> PathBuf {
    let logs = s.path("logs");
    let served = s.path("served.jsonl");
    let mut launcher = spawn(
        s.launch("served")
            .args([
                "--robots",
                &ROBOTS.to_string(),
                "--steps",
                &steps.to_string(),
            ])
            .args(["--policy", policy, "--seed", "5", "--period-ms", "60"])
            .args(["--hop-deadline-us", "200000", "--deadline-ms", "5000"])
            .arg("--record")
            .arg(&served)
            .arg("--record-sensors")
            .arg(&logs),
    );
    if let Some(bundle) = push {
        wait_until(&mut launcher, "served", || {
            std::fs::read_to_string(&served).map_or(0, |t| t.lines().count()) >= 3
        });
        push_version_2(&s.run("served"), bundle, None);
    }
    succeeded(&finish(launcher, "served"));
    for id in 0..ROBOTS {
        let log = lines(&logs.join(format!("robot-{id}.jsonl")));
        assert_eq!(
            log.len() as u64,
            steps,
            "robot {id} logs every step it received"
        );
        assert!(log.iter().all(|l| l["robot"] == id && l["pose"].is_array()));
    }
    logs
}

/// Pushes `bundle` as version 2 into run `run`, switching at `switch_at` if given, and
/// waits until the whole team uses it.
fn push_version_2(run: &str, bundle: &[u8], switch_at: Option<u64>) {
    let outcome = coordinator::push::push(&coordinator::push::Push {
        run: &RunName::new(run).unwrap(),
        bundle,
        version: Some(2),
        key: None,
        switch_at,
        timeout: Duration::from_secs(30),
        network: None,
    })
    .unwrap();
    assert!(
        matches!(
            outcome,
            coordinator::push::PushOutcome::Switched { version: 2, .. }
        ),
        "{outcome:?}"
    );
}

/// Step by step, the replayed team sent the actions the served team executed.
pub(crate) fn assert_same_actions(served: &[Value], replayed: &[Value]) {
    assert_eq!(replayed.len(), served.len(), "a line per recorded step");
    for (s, r) in served.iter().zip(replayed) {
        assert_eq!(s["step"], r["step"]);
        assert_eq!(s["missing"], Value::Array(vec![]), "the served step {s}");
        assert_eq!(r["missing"], 0, "replayed step {}: {r}", r["step"]);
        // A neighbour message past its deadline changes a decision: on a loaded machine the
        // hop deadlines (200 ms) are what this comparison leans on.
        let missed = |l: &Value, key: &str| {
            let all = l[key].as_array().cloned().unwrap_or_default();
            all.iter().map(|m| m.as_u64().unwrap_or(0)).sum::<u64>()
        };
        let served_missed: u64 = s["robots"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["missed"].as_u64().unwrap())
            .sum();
        assert_eq!(
            (served_missed, missed(r, "missed")),
            (0, 0),
            "step {}",
            r["step"]
        );
        assert_eq!(s["actions"], r["actions"], "served {s}\nreplayed {r}");
        assert!(r.get("covered").is_none() && r.get("world").is_none());
    }
}

#[test]
fn a_replayed_decent_team_repeats_the_recorded_episode() {
    let s = Scratch::new("decent");
    let (served, replayed) = record_and_replay(&s, "decent", None);
    assert_same_actions(&served, &replayed);
}

#[test]
fn a_replayed_gnn_team_repeats_the_recorded_episode_and_its_weights_switch() {
    let s = Scratch::new("gnn");
    let (served, replayed) = record_and_replay(&s, "gnn", Some(&common::other_bundle()));
    assert_same_actions(&served, &replayed);
    // Every robot switches to the pushed version at the step the served team did.
    for (s, r) in served.iter().zip(&replayed) {
        let told = &s["weights_version"];
        let versions = r["weights_versions"].as_array().unwrap();
        assert!(
            versions.iter().all(|v| v == told),
            "step {}: {r}",
            r["step"]
        );
    }
    assert_eq!(
        served.last().unwrap()["weights_version"],
        2,
        "the push switched the team"
    );
    let pushed = s.path("logs").join("robot-0.weights-2.bundle");
    assert_eq!(std::fs::read(pushed).unwrap(), common::other_bundle());
}

#[test]
fn bad_replays_are_refused_before_anything_starts() {
    let s = Scratch::new("bad");
    let logs = s.path("logs");
    std::fs::create_dir_all(&logs).unwrap();
    let line = |robot: u32| {
        format!(r#"{{"step":0,"robot":{robot},"pose":[5.0,5.0],"robots":[],"targets":[]}}"#) + "\n"
    };
    std::fs::write(logs.join("robot-0.jsonl"), line(0)).unwrap();
    std::fs::write(logs.join("robot-1.jsonl"), line(1)).unwrap();
    let replay = |extra: &[&str]| {
        let launcher = spawn(
            s.launch("bad")
                .arg("--replay-sensors")
                .arg(&logs)
                .args(extra),
        );
        let output = finish(launcher, "refused");
        (
            output.status.code(),
            String::from_utf8_lossy(&output.stderr).into_owned(),
        )
    };
    let (code, err) = replay(&["--period-ms", "50", "--robots", "3"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--robots 3 disagrees with the 2 sensor logs"),
        "{err}"
    );
    let (code, err) = replay(&["--period-ms", "50", "--clock-skew", "0.7"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("skew bound 0.7"), "{err}");
    let (code, err) = replay(&["--period-ms", "0"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--period-ms above 0"), "{err}");
    std::fs::write(logs.join("robot-1.jsonl"), "not json\n").unwrap();
    let (code, err) = replay(&["--period-ms", "50"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("robot-1.jsonl holds no valid line of robot 1"),
        "{err}"
    );
    std::fs::remove_file(logs.join("robot-1.jsonl")).unwrap();
    std::fs::write(logs.join("robot-2.jsonl"), line(2)).unwrap();
    let (code, err) = replay(&["--period-ms", "50"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("robot 1's log is missing"), "{err}");
    // Nothing was started: no iceoryx2 file of the run, and no record.
    let left = leftover_files(&RunName::new(&s.run("bad")).unwrap()).unwrap();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn a_robot_respawned_in_a_replay_after_a_live_push_decides_with_the_teams_weights() {
    let s = Scratch::new("handover");
    let logs = record(&s, "gnn", None);
    let file = s.path("team.toml");
    std::fs::write(&file, "respawn = true\n").unwrap();
    let replayed = s.path("replayed.jsonl");
    let mut launcher = spawn(
        s.launch("replayed")
            .args(["--policy", "gnn", "--period-ms", "500"])
            .args(["--hop-deadline-us", "200000"])
            .arg("--file")
            .arg(&file)
            .arg("--replay-sensors")
            .arg(&logs)
            .arg("--record")
            .arg(&replayed)
            .arg("--report")
            .arg(s.path("report.json")),
    );
    let written =
        || std::fs::read_to_string(&replayed).map_or(0, |t| common::complete_lines(&t).count());
    wait_until(&mut launcher, "replayed", || written() >= 3);
    let switch_at = written() as u64 + 3;
    push_version_2(&s.run("replayed"), &common::other_bundle(), Some(switch_at));
    // The pusher is gone, and robot 3's log holds no push: only the launcher holds version 2.
    common::signal(common::pid_of(&s.run("replayed"), &["--id 3"]), "KILL");
    succeeded(&finish(launcher, "replayed"));
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(s.path("report.json")).unwrap()).unwrap();
    let deaths = report["deaths"].as_array().unwrap();
    assert_eq!(deaths.len(), 1, "{report}");
    assert_eq!(deaths[0]["respawned"], true, "{report}");
    let died = deaths[0]["step"].as_u64().unwrap();
    // From the step after its death on, robot 3 is the respawned process.
    // Back before the switch, it decides with version 1 as the team does; from the switch
    // on, with the version it never saw pushed.
    let back: Vec<(u64, Value)> = lines(&replayed)
        .into_iter()
        .map(|l| {
            (
                l["step"].as_u64().unwrap(),
                l["weights_versions"][3].clone(),
            )
        })
        .filter(|(step, v)| *step > died && !v.is_null())
        .collect();
    assert!(
        back.iter().any(|(step, _)| *step >= switch_at),
        "robot 3 came back after step {died} and decided after the switch at {switch_at}: \
         {back:?}"
    );
    assert!(
        back.iter()
            .all(|(step, v)| *v == if *step >= switch_at { 2 } else { 1 }),
        "robot 3 after its respawn at step {died}, the switch at {switch_at}: {back:?}"
    );
}
