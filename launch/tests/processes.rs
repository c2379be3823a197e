//! The runtime as real processes: `world-sim serve` and N `robot-node`s over iceoryx2, each
//! its own process (hosted by the launcher's binary, which runs the same library entry points
//! as the `world-sim` and `robot-node` binaries).
//!
//! Checks the design's invariant (the gnn processes choose exactly what one batched forward
//! of the same bundle chooses on every recorded state, logits within 1e-4), that decent in
//! processes chooses exactly the planner's decent, that pushed weights switch the whole team
//! at one step and a bad bundle is rejected by every robot, and that no process and no
//! iceoryx2 file outlives a run, a clean one or one where a robot was killed with SIGKILL.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use tracking::Primitive;
use tracking::planner::decent;
use wire::{RunName, cleanup_run, leftover_files};
use world_sim::Scenario;
use world_sim::serve::{Episode, StepRecord};

/// The launcher's binary, which hosts `world-sim serve` (`launch __world-sim`) and
/// `robot-node` (`launch __robot`) with exactly their arguments and exit codes.
const HOST: &str = env!("CARGO_BIN_EXE_launch");

/// A run name no other test (or test process) uses.
fn run_name(test: &str) -> RunName {
    RunName::new(&format!("it-{test}-{}", std::process::id())).unwrap()
}

/// How a test team runs.
struct Setup<'a> {
    robots: u32,
    steps: u64,
    seed: u64,
    deadline_ms: u64,
    period_ms: u64,
    /// `robot-node` arguments after `--run` and `--id`.
    policy: &'a [&'a str],
    /// Each robot logs its decisions to a file.
    decisions: bool,
}

impl Setup<'_> {
    fn decent(robots: u32, steps: u64, seed: u64, deadline_ms: u64) -> Setup<'static> {
        Setup {
            robots,
            steps,
            seed,
            deadline_ms,
            period_ms: 0,
            policy: &["--policy", "decent"],
            decisions: false,
        }
    }
}

struct Team {
    sim: Child,
    robots: Vec<Child>,
    record: PathBuf,
    decisions: Vec<PathBuf>,
}

impl Team {
    fn start(run: &RunName, setup: &Setup<'_>) -> Team {
        let Setup {
            robots,
            steps,
            seed,
            deadline_ms,
            period_ms,
            ..
        } = *setup;
        let record = std::env::temp_dir().join(format!("{run}.jsonl"));
        let _ = std::fs::remove_file(&record);
        let decisions: Vec<PathBuf> = (0..robots)
            .filter(|_| setup.decisions)
            .map(|i| std::env::temp_dir().join(format!("{run}-robot-{i}.jsonl")))
            .collect();
        for d in &decisions {
            let _ = std::fs::remove_file(d);
        }
        let sim = Command::new(HOST)
            .args(["__world-sim", "--run", run.as_str()])
            .args([
                "--robots",
                &robots.to_string(),
                "--steps",
                &steps.to_string(),
            ])
            .args(["--seed", &seed.to_string()])
            .args(["--deadline-ms", &deadline_ms.to_string()])
            .args(["--period-ms", &period_ms.to_string()])
            .arg("--record")
            .arg(&record)
            .stdout(Stdio::null())
            .spawn()
            .expect("world-sim starts");
        let robot_config = robot_node::cli::RobotConfigArgs::args_of(
            &Scenario::resolve("paper")
                .unwrap()
                .robot_config(robots as usize),
        );
        let robots = (0..robots)
            .map(|i| {
                let mut robot = Command::new(HOST);
                robot
                    .args(["__robot", "--run", run.as_str(), "--id", &i.to_string()])
                    .args(setup.policy)
                    .args(&robot_config)
                    .args(["--hop-deadline-us", "200000"]);
                if let Some(log) = decisions.get(i as usize) {
                    robot.arg("--decisions").arg(log);
                }
                robot.spawn().expect("robot-node starts")
            })
            .collect();
        Team {
            sim,
            robots,
            record,
            decisions,
        }
    }

    /// Robot `i`'s logged decisions.
    fn decisions(&self, i: usize) -> Vec<serde_json::Value> {
        std::fs::read_to_string(&self.decisions[i])
            .unwrap_or_default()
            .lines()
            .map(|l| serde_json::from_str(l).expect("a complete decision line"))
            .collect()
    }

    /// Waits until the record has at least `n` steps.
    fn wait_for_steps(&self, n: usize) {
        let start = Instant::now();
        while self.lines().len() < n {
            assert!(
                start.elapsed() < Duration::from_secs(120),
                "the episode did not reach step {n}"
            );
            std::thread::sleep(Duration::from_millis(10));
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
        for d in &self.decisions {
            let _ = std::fs::remove_file(d);
        }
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
    let mut team = Team::start(&run, &Setup::decent(robots, steps, seed, 5_000));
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
    let mut team = Team::start(&run, &Setup::decent(robots, steps, seed, 300));
    team.wait_for_steps(5);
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

/// The batched forward of `bundle` on every robot's observation of `world`: `[N][5]` logits.
fn batched_logits(bundle: &models::Bundle, world: &world_sim::World, step: u64) -> Vec<[f32; 5]> {
    let device = burn::prelude::Device::flex();
    let features = bundle.manifest().features;
    let rows: Vec<f32> = world
        .observations(step)
        .iter()
        .flat_map(|o| features.extract(o))
        .collect();
    let gnn = bundle.gnn(&device);
    let logits: Vec<f32> = gnn
        .forward(
            models::feature_tensor(&rows, features.width(), &device),
            models::gso_tensor(bundle.manifest().architecture.gso, &world.graph(), &device),
        )
        .into_data()
        .try_into_vec_as::<f32>()
        .unwrap();
    logits
        .chunks_exact(5)
        .map(|c| c.try_into().unwrap())
        .collect()
}

#[test]
fn gnn_in_processes_equals_the_batched_forward() {
    let run = run_name("gnn");
    let setup = Setup {
        robots: 8,
        steps: 30,
        seed: 12,
        deadline_ms: 5_000,
        period_ms: 0,
        policy: &["--policy", "gnn"],
        decisions: true,
    };
    let mut team = Team::start(&run, &setup);
    team.wait(Duration::from_secs(120));
    assert!(team.sim.wait().unwrap().success());
    let lines = team.lines();
    assert_eq!(lines.len(), setup.steps as usize);
    let logged: Vec<Vec<serde_json::Value>> = (0..setup.robots as usize)
        .map(|i| team.decisions(i))
        .collect();
    let bundle = models::default_bundle();
    let scenario = Scenario::resolve("paper").unwrap();
    let mut episode = Episode::new(&scenario, setup.robots as usize, setup.seed).unwrap();
    let (mut linked, mut worst) = (0, 0.0f32);
    for line in &lines {
        assert!(
            line.missing.is_empty(),
            "step {}: {:?}",
            line.step,
            line.missing
        );
        let world = episode.world();
        linked += usize::from(world.graph().edge_count() > 0);
        let expected = batched_logits(&bundle, world, line.step);
        let actions: Vec<Primitive> = line
            .actions
            .iter()
            .map(|&a| Primitive::from_index(a as usize).unwrap())
            .collect();
        let batched: Vec<Primitive> = expected.iter().map(|l| models::argmax(l)).collect();
        assert_eq!(actions, batched, "step {}", line.step);
        for (i, robot) in logged.iter().enumerate() {
            let d = &robot[line.step as usize];
            assert_eq!(d["step"], line.step);
            for (k, want) in expected[i].iter().enumerate() {
                let got = d["logits"][k].as_f64().unwrap() as f32;
                worst = worst.max((got - want).abs());
            }
        }
        episode.advance(&actions);
    }
    assert!(worst <= 1e-4, "logits differ by {worst}");
    assert!(linked > 0, "some steps must exercise communication");
    cleanup_run(&run).unwrap();
    assert_no_files(&run);
}

/// A valid bundle with other weights than the shipped one (a freshly initialized network).
fn other_bundle() -> Vec<u8> {
    let shipped = models::default_bundle();
    let device = burn::prelude::Device::flex();
    device.seed(99);
    let gnn = models::Gnn::new(&shipped.manifest().architecture, &device).unwrap();
    models::Bundle::from_gnn(shipped.manifest().clone(), &gnn)
        .unwrap()
        .to_bytes()
}

#[test]
fn pushed_weights_switch_the_whole_team_at_one_step_and_bad_ones_are_rejected() {
    let run = run_name("push");
    let setup = Setup {
        robots: 8,
        steps: 250,
        seed: 3,
        deadline_ms: 5_000,
        period_ms: 20,
        policy: &["--policy", "gnn"],
        decisions: false,
    };
    let mut team = Team::start(&run, &setup);
    team.wait_for_steps(10);
    let timeout = Duration::from_secs(30);

    // A tampered bundle: every robot rejects it and the team keeps version 1.
    let mut tampered = models::DEFAULT_BUNDLE.to_vec();
    let middle = tampered.len() / 2;
    tampered[middle] ^= 0x55;
    let outcome = coordinator::push::push(&run, &tampered, None, timeout).unwrap();
    let coordinator::push::PushOutcome::Rejected {
        version: bad,
        robots,
    } = outcome
    else {
        panic!("a tampered bundle was accepted: {outcome:?}");
    };
    assert_eq!(bad, 2);
    assert!(!robots.is_empty());

    // A valid one: the team switches, all at one step.
    let outcome = coordinator::push::push(&run, &other_bundle(), Some(3), timeout).unwrap();
    let coordinator::push::PushOutcome::Switched { version, step } = outcome else {
        panic!("a valid bundle was not taken: {outcome:?}");
    };
    assert_eq!(version, 3);
    team.wait(Duration::from_secs(120));
    let lines = team.lines();
    assert_eq!(lines.len(), setup.steps as usize);
    let switch = lines
        .iter()
        .find(|l| l.weights_version == 3)
        .expect("the record shows the switch")
        .step;
    assert!(
        switch <= step,
        "record switch {switch}, coordinator saw {step}"
    );
    for line in &lines {
        assert!(
            line.missing.is_empty(),
            "step {}: {:?}",
            line.step,
            line.missing
        );
        let want = if line.step < switch { 1 } else { 3 };
        assert_eq!(line.weights_version == 3, line.step >= switch);
        for r in &line.robots {
            assert_eq!(r.weights_version, want, "step {} robot {}", line.step, r.id);
        }
    }
    assert!(
        lines
            .iter()
            .any(|l| l.robots.iter().any(|r| r.rejected_version == 2)),
        "the record shows the rejection"
    );
    cleanup_run(&run).unwrap();
    assert_no_files(&run);
}
