//! The chaos run: a team with respawn on and, every 50 to 150 steps (seeded; a short run
//! narrows the range, see [`gap_max`]), one of: a random robot killed with SIGKILL, a random
//! robot stopped for 0.5 s (SIGSTOP, then SIGCONT), a valid bundle pushed, a corrupt bundle
//! pushed. The first four events are the four kinds in a seeded order, so that every kind
//! happens, and is checked, on every run, CI's short one included. Afterwards: every step
//! played and recorded, each killed robot back within 2 steps of its death, every valid push
//! adopted by the whole team (respawned robots included), every corrupt push rejected, no
//! robot out of the area and no two too close (the safety layer), no process or iceoryx2
//! file left, and memory flat (no process that lived through the run
//! gained more private memory than a bound a per-step leak would cross).
//!
//! CI runs the short version. The documented one (`docs/reliability.md`):
//! `CHAOS_ROBOTS=20 CHAOS_STEPS=2000 cargo test --release --workspace --test it -- chaos:: --nocapture`.

use crate::common;

use common::{pid_of, processes_naming, signal};
use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use serde_json::Value;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use wire::{RunName, leftover_files};

/// Private memory a process that lives through the run may gain: the bound of the short
/// soak (`memory_soak.rs`) doubled, for the bundles staged and switched to on each push.
const GROWTH_BOUND_KB: i64 = 2048;

fn setting(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The longest gap between two events on a run of `steps` steps: 150, or less on a short
/// run so that at least four events (one of each kind) fit before the last 20 steps with a
/// gap to spare for the steps an event itself takes (a stop lasts 5 of them); never under
/// the shortest gap, 50.
fn gap_max(steps: u64) -> u64 {
    (steps.saturating_sub(20) / 5).clamp(50, 150)
}

// The kinds of event, as drawn.
const KILL: u32 = 0;
const STOP: u32 = 1;
const PUSH: u32 = 2;
const CORRUPT: u32 = 3;

#[derive(Debug)]
enum Event {
    Killed {
        robot: u32,
    },
    /// Stopped when `at` steps were recorded.
    Stopped {
        robot: u32,
        at: u64,
    },
    Pushed {
        version: u32,
        step: u64,
    },
    Corrupt {
        version: u32,
    },
}

#[test]
fn a_team_under_chaos_plays_every_step_and_recovers() {
    let robots = setting("CHAOS_ROBOTS", 8) as u32;
    let steps = setting("CHAOS_STEPS", 400);
    let run = format!("chaos-{}", std::process::id());
    let dir = std::env::temp_dir().join(&run);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (record, report) = (dir.join("record.jsonl"), dir.join("report.json"));
    let file = dir.join("team.toml");
    std::fs::write(&file, "respawn = true\nmax_respawns = 1000\n").unwrap();
    let launcher = Command::new(env!("CARGO_BIN_EXE_launch"))
        .args(["--run", &run, "--robots", &robots.to_string()])
        .args([
            "--steps",
            &steps.to_string(),
            "--policy",
            "gnn",
            "--seed",
            "7",
        ])
        .args(["--period-ms", "100", "--deadline-ms", "5000"])
        .args(["--hop-deadline-us", "100000", "--memory-sample-ms", "500"])
        .arg("--file")
        .arg(&file)
        .arg("--record")
        .arg(&record)
        .arg("--report")
        .arg(&report)
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let recorded = || {
        let text = std::fs::read_to_string(&record).unwrap_or_default();
        common::complete_lines(&text).count() as u64
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut events = Vec::new();
    let corrupt = {
        let mut bytes = models::DEFAULT_BUNDLE.to_vec();
        let middle = bytes.len() / 2;
        bytes[middle] ^= 0x55;
        bytes
    };
    let valid = common::other_bundle();
    let run_name = RunName::new(&run).unwrap();
    let push = |bundle: &[u8]| {
        coordinator::push::push(&coordinator::push::Push {
            run: &run_name,
            bundle,
            version: None,
            key: None,
            switch_at: None,
            timeout: Duration::from_secs(60),
            network: None,
        })
        .expect("a push gets an answer")
    };
    let max_gap = gap_max(steps);
    // Every kind once first, in a seeded order; random kinds after that.
    let mut kinds = [KILL, STOP, PUSH, CORRUPT];
    kinds.shuffle(&mut rng);
    let mut next = rng.random_range(50..=max_gap);
    let start = Instant::now();
    while next < steps.saturating_sub(20) {
        assert!(
            start.elapsed() < Duration::from_secs(1800),
            "the team hangs"
        );
        if recorded() < next {
            std::thread::sleep(Duration::from_millis(20));
            continue;
        }
        let robot = rng.random_range(0..robots);
        let kind = kinds
            .get(events.len())
            .copied()
            .unwrap_or_else(|| rng.random_range(0..4u32));
        let event = match kind {
            KILL => {
                signal(pid_of(&run, &[&format!("--id {robot}")]), "KILL");
                Event::Killed { robot }
            }
            STOP => {
                let pid = pid_of(&run, &[&format!("--id {robot}")]);
                signal(pid, "STOP");
                std::thread::sleep(Duration::from_millis(500));
                signal(pid, "CONT");
                Event::Stopped { robot, at: next }
            }
            PUSH => match push(&valid) {
                coordinator::push::PushOutcome::Switched { version, step } => {
                    Event::Pushed { version, step }
                }
                other => panic!("a valid push was not adopted: {other:?}"),
            },
            _ => match push(&corrupt) {
                coordinator::push::PushOutcome::Rejected { version, .. } => {
                    Event::Corrupt { version }
                }
                other => panic!("a corrupt push was not rejected: {other:?}"),
            },
        };
        eprintln!("step {}: {event:?}", recorded());
        events.push(event);
        next = recorded() + rng.random_range(50..=max_gap);
    }
    let output = launcher.wait_with_output().unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    // A kind that never happened would have its checks below pass vacuously (no kill, no
    // death to compare).
    let happened = |kind: &str, is: fn(&Event) -> bool| {
        assert!(
            events.iter().any(is),
            "no {kind} happened in {steps} steps (events {events:?}): every kind must happen \
             at least once for its checks to mean anything"
        );
    };
    happened("kill", |e| matches!(e, Event::Killed { .. }));
    happened("stop and continue", |e| matches!(e, Event::Stopped { .. }));
    happened("valid push", |e| matches!(e, Event::Pushed { .. }));
    happened("corrupt push", |e| matches!(e, Event::Corrupt { .. }));
    let text = std::fs::read_to_string(&record).unwrap();
    let lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).expect("the record is whole"))
        .collect();
    assert_eq!(lines.len() as u64, steps, "every step recorded");
    assert!(lines.iter().enumerate().all(|(i, l)| l["step"] == i as u64));
    let report: Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(report["end"], "completed");
    // Through kills, stops and pushes, the safety layer (on by default) held: world-sim's
    // truth has no robot out of the area and no two closer than the minimum separation.
    let safety = &report["safety"];
    assert_eq!(safety["outside"], 0, "{safety}");
    assert_eq!(safety["too_close_pairs"], 0, "{safety}");
    let answered = |step: usize, robot: u32| {
        lines[step]["robots"]
            .as_array()
            .unwrap()
            .iter()
            .any(|r| r["id"] == robot)
    };
    let deaths = report["deaths"].as_array().unwrap();
    let kills = events
        .iter()
        .filter(|e| matches!(e, Event::Killed { .. }))
        .count();
    assert_eq!(deaths.len(), kills, "{deaths:?}");
    let killed: Vec<u32> = events
        .iter()
        .filter_map(|e| match e {
            Event::Killed { robot } => Some(*robot),
            _ => None,
        })
        .collect();
    let died: Vec<u32> = deaths
        .iter()
        .map(|d| d["id"].as_u64().unwrap() as u32)
        .collect();
    assert_eq!(died, killed, "the deaths are the kills");
    for death in deaths {
        let (robot, died) = (
            death["id"].as_u64().unwrap() as u32,
            death["step"].as_u64().unwrap() as usize,
        );
        assert_eq!(death["respawned"], true);
        let back = (died..lines.len()).find(|&s| answered(s, robot));
        assert!(
            back.is_some_and(|b| b <= died + 2),
            "robot {robot} died at step {died}, back at {back:?}"
        );
    }
    for event in &events {
        match *event {
            Event::Pushed { version, step } => {
                // From the switch on, every robot that answers uses it, until the next push.
                let until = lines
                    .iter()
                    .position(|l| l["weights_version"].as_u64().unwrap() > u64::from(version))
                    .unwrap_or(lines.len());
                for line in &lines[step as usize..until] {
                    for r in line["robots"].as_array().unwrap() {
                        assert_eq!(r["weights_version"], version, "step {}: {r}", line["step"]);
                    }
                }
            }
            Event::Corrupt { version } => {
                assert!(lines.iter().all(|l| l["weights_version"] != version));
            }
            Event::Stopped { robot, at } => {
                // Half a second is 5 steps: it is back well within 20.
                let back = (at as usize + 1..lines.len()).find(|&s| answered(s, robot));
                assert!(
                    back.is_some_and(|b| b <= at as usize + 20),
                    "robot {robot} stopped at step {at}, back at {back:?}"
                );
            }
            Event::Killed { .. } => {}
        }
    }
    let memory = &report["memory"];
    eprintln!(
        "{} events, {} deaths; team memory first {} last {}",
        events.len(),
        deaths.len(),
        memory["team_first"],
        memory["team_last"]
    );
    // Memory flat: no process that lived through the whole run (world-sim, the launcher,
    // every robot never killed) gained private memory a per-step leak would show. A
    // respawned robot's samples span two processes and are not a growth.
    let mut lived: Vec<(String, &Value)> = vec![
        ("launcher".into(), &memory["launcher"]),
        ("world-sim".into(), &memory["world_sim"]),
    ];
    let sampled_robots = memory["robots"].as_array().unwrap();
    assert_eq!(sampled_robots.len(), robots as usize, "{memory}");
    lived.extend(
        sampled_robots
            .iter()
            .filter(|r| r["pids"].as_array().is_some_and(|p| p.len() == 1))
            .map(|r| (format!("robot {}", r["id"]), r)),
    );
    for (name, track) in &lived {
        let anon = |sample: &str| track[sample]["anon_kb"].as_i64().unwrap();
        let growth = anon("last") - anon("first");
        eprintln!(
            "{name}: private memory {} -> {} kB",
            anon("first"),
            anon("last")
        );
        assert!(
            growth < GROWTH_BOUND_KB,
            "{name} gained {growth} kB of private memory: {track}"
        );
    }
    assert!(processes_naming(&run).is_empty(), "no process left");
    assert!(
        leftover_files(&run_name).unwrap().is_empty(),
        "no iceoryx2 file left"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
