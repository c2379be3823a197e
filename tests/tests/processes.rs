//! The runtime as real processes: `world-sim serve` and N `robot-node`s over iceoryx2.
//!
//! Checks that decent in processes chooses exactly the planner's decent on every recorded
//! state, and that no process and no iceoryx2 file outlives a run, a clean one or one where
//! a robot was killed with SIGKILL.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::Once;
use std::time::{Duration, Instant};
use tracking::Primitive;
use tracking::planner::decent;
use tracking::wire::{RunName, cleanup_run, leftover_files};
use world_sim::Scenario;
use world_sim::serve::{Episode, StepRecord};

/// The directory of the workspace's binaries, built once per test process.
fn bin_dir() -> PathBuf {
    static BUILD: Once = Once::new();
    BUILD.call_once(|| {
        let status = Command::new(env!("CARGO"))
            .args(["build", "-p", "robot-node", "-p", "world-sim", "--bins"])
            .args(if cfg!(debug_assertions) {
                &[][..]
            } else {
                &["--release"][..]
            })
            .status()
            .expect("cargo runs");
        assert!(status.success(), "building the binaries failed");
    });
    let mut dir = std::env::current_exe().expect("test executable path");
    dir.pop();
    if dir.ends_with("deps") {
        dir.pop();
    }
    dir
}

/// A run name no other test (or test process) uses.
fn run_name(test: &str) -> RunName {
    RunName::new(&format!("it-{test}-{}", std::process::id())).unwrap()
}

struct Team {
    sim: Child,
    robots: Vec<Child>,
    record: PathBuf,
}

impl Team {
    fn start(run: &RunName, robots: u32, steps: u64, seed: u64, deadline_ms: u64) -> Team {
        let bin = bin_dir();
        let record = std::env::temp_dir().join(format!("{run}.jsonl"));
        let _ = std::fs::remove_file(&record);
        let sim = Command::new(bin.join("world-sim"))
            .args(["serve", "--run", run.as_str()])
            .args([
                "--robots",
                &robots.to_string(),
                "--steps",
                &steps.to_string(),
            ])
            .args(["--seed", &seed.to_string()])
            .args(["--deadline-ms", &deadline_ms.to_string()])
            .arg("--record")
            .arg(&record)
            .stdout(Stdio::null())
            .spawn()
            .expect("world-sim starts");
        let robots = (0..robots)
            .map(|i| {
                Command::new(bin.join("robot-node"))
                    .args(["--run", run.as_str(), "--id", &i.to_string()])
                    .args(["--policy", "decent", "--communication-range", "10"])
                    .args(["--hop-deadline-us", "200000"])
                    .spawn()
                    .expect("robot-node starts")
            })
            .collect();
        Team {
            sim,
            robots,
            record,
        }
    }

    fn lines(&self) -> Vec<StepRecord> {
        std::fs::read_to_string(&self.record)
            .unwrap_or_default()
            .lines()
            .map(|l| serde_json::from_str(l).expect("a complete record line"))
            .collect()
    }

    /// Waits for every process to exit by itself within `limit`; kills and fails otherwise.
    fn wait(&mut self, limit: Duration) {
        let start = Instant::now();
        let mut all: Vec<&mut Child> = std::iter::once(&mut self.sim)
            .chain(self.robots.iter_mut())
            .collect();
        loop {
            let mut running = 0;
            for c in all.iter_mut() {
                running += usize::from(c.try_wait().expect("try_wait").is_none());
            }
            if running == 0 {
                return;
            }
            if start.elapsed() > limit {
                for c in &mut all {
                    let _ = c.kill();
                    let _ = c.wait();
                }
                panic!("{running} processes still running after {limit:?}");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        for c in std::iter::once(&mut self.sim).chain(self.robots.iter_mut()) {
            let _ = c.kill();
            let _ = c.wait();
        }
        let _ = std::fs::remove_file(&self.record);
    }
}

/// Replays the record on the seeded episode: every step's executed actions are `expected`'s.
fn check_against_planner(lines: &[StepRecord], robots: usize, seed: u64) -> usize {
    let scenario = Scenario::resolve("paper").unwrap();
    let mut episode = Episode::new(&scenario, robots, seed).unwrap();
    let mut linked = 0;
    for line in lines {
        assert_eq!(line.step, episode.step());
        assert!(
            line.missing.is_empty(),
            "step {}: missing {:?}",
            line.step,
            line.missing
        );
        let world = episode.world();
        let table = world.coverage_table();
        let graph = world.graph();
        linked += usize::from(graph.edge_count() > 0);
        let actions: Vec<Primitive> = line
            .actions
            .iter()
            .map(|&a| Primitive::from_index(a as usize).unwrap())
            .collect();
        assert_eq!(actions, decent(&table, &graph), "step {}", line.step);
        assert_eq!(line.covered, table.objective(&actions));
        episode.advance(&actions);
    }
    linked
}

fn assert_no_files(run: &RunName) {
    let left = leftover_files(run).unwrap();
    assert!(left.is_empty(), "leftover iceoryx2 files: {left:?}");
}

#[test]
fn decent_in_processes_equals_the_planner_and_leaves_nothing() {
    let run = run_name("decent");
    let (robots, steps, seed) = (8, 40, 11);
    let mut team = Team::start(&run, robots, steps, seed, 5_000);
    team.wait(Duration::from_secs(120));
    assert!(team.sim.wait().unwrap().success());
    for r in &mut team.robots {
        assert!(r.wait().unwrap().success());
    }
    let lines = team.lines();
    assert_eq!(lines.len(), steps as usize);
    let linked = check_against_planner(&lines, robots as usize, seed);
    assert!(linked > 0, "some steps must exercise communication");
    cleanup_run(&run).unwrap();
    assert_no_files(&run);
}

#[test]
fn a_robot_killed_with_sigkill_is_missing_and_its_files_are_cleaned() {
    let run = run_name("sigkill");
    let (robots, steps, seed) = (4, 30, 5);
    let mut team = Team::start(&run, robots, steps, seed, 300);
    let start = Instant::now();
    while team.lines().len() < 5 {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the episode did not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    team.robots[2].kill().unwrap();
    team.robots[2].wait().unwrap();
    team.wait(Duration::from_secs(120));
    let lines = team.lines();
    assert_eq!(lines.len(), steps as usize);
    assert!(lines.last().unwrap().missing.contains(&2));
    assert!(lines.iter().all(|l| l.missing.iter().all(|&m| m == 2)));
    let report = cleanup_run(&run).unwrap();
    assert!(report.dead_nodes + report.files.len() > 0, "{report:?}");
    assert_no_files(&run);
}

#[test]
fn cleanup_refuses_a_live_run_and_ignores_other_runs() {
    let run = run_name("live");
    let other = run_name("other");
    let node = run.node("holder").unwrap();
    assert!(cleanup_run(&run).is_err());
    assert!(cleanup_run(&other).unwrap().files.is_empty());
    drop(node);
    cleanup_run(&run).unwrap();
    assert_no_files(&run);
}
