//! What the tests across processes share: a team of `world-sim serve` and N `robot-node`
//! processes hosted by the launcher's binary, optionally spread over simulated hosts joined by
//! a zenoh router; the checks of its record against the planners and the batched forward.

#![allow(dead_code)]

use episode::StepRecord;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};
use tracking::Primitive;
use tracking::planner::decent;
use wire::{RunName, cleanup_run, leftover_files};
use world_sim::Scenario;
use world_sim::serve::Episode;

/// The lines of `text` that end with a newline: a writer appending a line may be caught
/// half-way by a reader of the file.
pub fn complete_lines(text: &str) -> impl Iterator<Item = &str> {
    let end = text.rfind('\n').map_or(0, |i| i + 1);
    text[..end].lines()
}

/// Generous bound against a hung test; never an assertion on speed.
pub const HANG: Duration = Duration::from_secs(180);

/// Starts `command` (a launch) with its output piped, for [`finish`].
pub fn spawn(command: &mut Command) -> Child {
    command
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("launch starts")
}

/// Waits for the `what` launch to end within [`HANG`] and returns its output; one that
/// hangs is killed and fails the test. The output is read while the launch runs: a launch
/// that says more than a pipe holds would otherwise block writing it, and never end.
pub fn finish(mut launcher: Child, what: &str) -> Output {
    let drain = |pipe: Option<Box<dyn std::io::Read + Send>>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            if let Some(mut pipe) = pipe {
                let _ = pipe.read_to_end(&mut bytes);
            }
            bytes
        })
    };
    let stdout = drain(launcher.stdout.take().map(|p| Box::new(p) as _));
    let stderr = drain(launcher.stderr.take().map(|p| Box::new(p) as _));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = launcher.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > HANG {
            let _ = launcher.kill();
            let _ = launcher.wait();
            panic!("the {what} launch did not end within {HANG:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output {
        status,
        stdout: stdout.join().unwrap(),
        stderr: stderr.join().unwrap(),
    }
}

/// The launcher's binary, which hosts `world-sim serve` (`launch __world-sim`) and
/// `robot-node` (`launch __robot`) with exactly their arguments and exit codes.
pub const HOST: &str = env!("CARGO_BIN_EXE_launch");

/// A run name no other test (or test process) uses.
pub fn run_name(test: &str) -> RunName {
    RunName::new(&format!("it-{test}-{}", std::process::id())).unwrap()
}

/// How a test team runs.
pub struct Setup<'a> {
    pub robots: u32,
    pub steps: u64,
    pub seed: u64,
    pub deadline_ms: u64,
    pub period_ms: u64,
    /// `robot-node` arguments after `--run` and `--id`.
    pub policy: &'a [&'a str],
    /// Each robot logs its decisions to a file.
    pub decisions: bool,
    /// Simulated hosts: robot j on host j % hosts, joined by a zenoh router the test runs.
    pub hosts: u32,
    /// world-sim's wake gate (`--wake-limit`); 0 wakes every robot at once.
    pub wake_limit: u32,
    /// The scenario's preset or file, for world-sim and the robots' configuration.
    pub scenario: &'a str,
}

impl Setup<'_> {
    pub fn decent(robots: u32, steps: u64, seed: u64, deadline_ms: u64) -> Setup<'static> {
        Setup {
            robots,
            steps,
            seed,
            deadline_ms,
            period_ms: 0,
            policy: &["--policy", "decent"],
            decisions: false,
            hosts: 1,
            wake_limit: 0,
            scenario: "paper",
        }
    }
}

pub struct Team {
    pub sim: Child,
    pub robots: Vec<Child>,
    record: PathBuf,
    decisions: Vec<PathBuf>,
    /// The zenoh router joining the hosts, when there are several.
    router: Option<zenoh::Session>,
    robot_args: Vec<Vec<String>>,
}

/// For a team over `hosts` hosts, a zenoh router on a loopback port the OS picks, and the
/// arguments that join a process to it (listening on a port of its own, as the launcher
/// does).
fn network(hosts: u32) -> (Option<zenoh::Session>, Vec<String>) {
    if hosts <= 1 {
        return (None, Vec::new());
    }
    let router = wire::zenoh::open_router(&wire::zenoh::ZenohEndpoints {
        listen: vec!["tcp/127.0.0.1:0".to_owned()],
        ..Default::default()
    })
    .expect("a zenoh router opens");
    let endpoint = wire::zenoh::listening_on(&router).remove(0);
    let args = ["--hosts", &hosts.to_string(), "--zenoh-connect", &endpoint]
        .into_iter()
        .chain(["--zenoh-listen", "tcp/127.0.0.1:0"])
        .map(str::to_owned)
        .collect();
    (Some(router), args)
}

impl Team {
    pub fn start(run: &RunName, setup: &Setup<'_>) -> Team {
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
        let (router, network) = network(setup.hosts);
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
            .args(["--wake-limit", &setup.wake_limit.to_string()])
            .args(["--scenario", setup.scenario])
            .arg("--record")
            .arg(&record)
            .args(&network)
            .stdout(Stdio::null())
            .spawn()
            .expect("world-sim starts");
        let robot_config = robot_node::cli::RobotConfigArgs::args_of(
            &Scenario::resolve(setup.scenario)
                .unwrap()
                .robot_config(robots as usize),
        );
        let robot_args: Vec<Vec<String>> = (0..robots)
            .map(|i| {
                let mut args: Vec<String> = ["__robot", "--run", run.as_str(), "--id"]
                    .into_iter()
                    .map(str::to_owned)
                    .collect();
                args.push(i.to_string());
                args.extend(setup.policy.iter().map(|a| a.to_string()));
                args.extend(robot_config.iter().cloned());
                args.extend(["--hop-deadline-us".to_owned(), "200000".to_owned()]);
                args.extend(network.iter().cloned());
                args
            })
            .collect();
        let robots = robot_args
            .iter()
            .enumerate()
            .map(|(i, args)| {
                let mut robot = Command::new(HOST);
                robot.args(args);
                if let Some(log) = decisions.get(i) {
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
            router,
            robot_args,
        }
    }

    /// Closes the team's zenoh router, as if its machine had gone.
    pub fn stop_router(&mut self) {
        if let Some(router) = self.router.take() {
            use zenoh::Wait;
            router.close().wait().expect("the router closes");
        }
    }

    /// A zenoh session joined to the team's router, when the team spans hosts.
    pub fn network_session(&self) -> Option<zenoh::Session> {
        let router = self.router.as_ref()?;
        let endpoint = wire::zenoh::listening_on(router).remove(0);
        Some(
            wire::zenoh::open_session(&wire::zenoh::ZenohEndpoints {
                connect: vec![endpoint],
                ..Default::default()
            })
            .expect("a zenoh session joins the router"),
        )
    }

    /// Robot `i`'s arguments to the launcher's binary, as the team started it.
    pub fn robot_args(&self, i: usize) -> &[String] {
        &self.robot_args[i]
    }

    /// Kills robot `i` and starts it again with the same arguments, as a respawn does.
    pub fn restart(&mut self, i: usize) {
        let robot = &mut self.robots[i];
        robot.kill().expect("the robot is killed");
        robot.wait().expect("the killed robot is reaped");
        *robot = Command::new(HOST)
            .args(&self.robot_args[i])
            .spawn()
            .expect("robot-node starts again");
    }

    /// Robot `i`'s logged decisions.
    pub fn decisions(&self, i: usize) -> Vec<serde_json::Value> {
        let text = std::fs::read_to_string(&self.decisions[i]).unwrap_or_default();
        complete_lines(&text)
            .map(|l| serde_json::from_str(l).expect("a complete decision line"))
            .collect()
    }

    /// Waits until the record has at least `n` steps.
    pub fn wait_for_steps(&self, n: usize) {
        let start = Instant::now();
        while self.lines().len() < n {
            assert!(
                start.elapsed() < Duration::from_secs(120),
                "the episode did not reach step {n}"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// The record's complete lines: a line still being written (no newline yet) is not one.
    pub fn lines(&self) -> Vec<StepRecord> {
        let text = std::fs::read_to_string(&self.record).unwrap_or_default();
        complete_lines(&text)
            .map(|l| serde_json::from_str(l).expect("a complete record line"))
            .collect()
    }

    /// Waits for every process to exit by itself within `limit`; kills and fails otherwise.
    pub fn wait(&mut self, limit: Duration) {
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
        drop(self.router.take());
    }
}

/// Fails, saying why, if any message of the run missed its deadline: an action its step's
/// (the robot stayed in place) or a neighbour message its hop deadline (the robot decided
/// without it). Either changes what the team does, so a check of exact equality against a
/// reference asks this first: on a machine too slow for the deadlines it then fails with
/// that reason instead of a wrong number.
pub fn assert_no_deadline_missed(lines: &[StepRecord]) {
    for line in lines {
        assert!(
            line.missing.is_empty(),
            "an action missed the step deadline at step {} (robots {:?}): the machine was too \
             slow for exact equality; rerun on a less loaded machine",
            line.step,
            line.missing
        );
        for robot in &line.robots {
            assert!(
                robot.missed == 0 && robot.first_contacts_missed == 0,
                "a neighbour message missed its hop deadline at step {} (robot {}): the machine \
                 was too slow for exact equality; rerun on a less loaded machine ({} missed, {} \
                 of them first contacts)",
                line.step,
                robot.id,
                robot.missed + robot.first_contacts_missed,
                robot.first_contacts_missed
            );
        }
    }
}

/// Replays the record on the seeded episode: every step's executed actions are `expected`'s.
pub fn check_against_planner(lines: &[StepRecord], robots: usize, seed: u64) -> usize {
    assert_no_deadline_missed(lines);
    let scenario = Scenario::resolve("paper").unwrap();
    let mut episode = Episode::new(&scenario, robots, seed).unwrap();
    let mut linked = 0;
    for line in lines {
        assert_eq!(line.step, episode.step());
        let world = episode.world();
        let table = world.coverage_table();
        let graph = world.graph();
        linked += usize::from(graph.edge_count() > 0);
        let actions: Vec<Primitive> = line
            .actions
            .iter()
            .map(|&a| Primitive::from_index(a as usize).unwrap())
            .collect();
        let chosen = decent(&table, &graph);
        assert_eq!(
            actions,
            steered(world, line.step, &chosen, None),
            "step {}",
            line.step
        );
        // Where no rule acted, the flown primitive is the policy's own choice.
        for robot in line.robots.iter().filter(|r| r.safety.is_empty()) {
            let i = robot.id as usize;
            assert_eq!(actions[i], chosen[i], "step {} robot {i}", line.step);
        }
        assert_eq!(line.covered, table.objective(&actions));
        episode.advance(&actions);
    }
    linked
}

/// Runs `launcher` (whose `--report` is `report`) to its end, fails with its stderr unless
/// it succeeded, and returns the report.
pub fn run_for_report(launcher: &mut Command, report: &Path) -> serde_json::Value {
    let out = launcher
        .env_remove("RUST_LOG")
        .output()
        .expect("the launcher runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap()
}

pub fn assert_no_files(run: &RunName) {
    let left = leftover_files(run).unwrap();
    assert!(left.is_empty(), "leftover iceoryx2 files: {left:?}");
}

/// What the robots fly for the team's choices `chosen` (with the network's `logits`, if it
/// has them) on `world` at `step`: each through the safety layer's geometric rules with the
/// scenario's parameters, having heard its neighbours' intents, as every robot-node runs
/// them by default (docs/safety.md).
pub fn steered(
    world: &world_sim::World,
    step: u64,
    chosen: &[Primitive],
    logits: Option<&[[f32; 5]]>,
) -> Vec<Primitive> {
    let steering = tracking::safety::Steering {
        rules: tracking::Rules::ALL,
        config: &world.safety,
        robot: &world.robot,
    };
    tracking::safety::steer_team(steering, &world.observations(step), chosen, logits)
        .into_iter()
        .map(|(primitive, _)| primitive)
        .collect()
}

/// The batched forward of `bundle` on every robot's observation of `world`: `[N][5]` logits.
pub fn batched_logits(
    bundle: &models::Bundle,
    world: &world_sim::World,
    step: u64,
) -> Vec<[f32; 5]> {
    let device = burn::prelude::Device::flex();
    let features = bundle.manifest().features;
    let observations = world.observations(step);
    let rows: Vec<f32> = observations
        .iter()
        .flat_map(|o| features.extract(o))
        .collect();
    let gnn = gnn::Gnn::from_bundle(bundle, &device);
    let graph = world.graph();
    let claims = gnn.has_claims().then(|| {
        let team = models::claims::TeamClaims::of(&observations, &graph);
        gnn::ClaimsTensors::of(&[&team], observations.len(), &device)
    });
    let logits: Vec<f32> = gnn
        .forward(
            gnn::feature_tensor(&rows, features.width(), &device),
            gnn::gso_tensor(bundle.manifest().architecture.gso, &graph, &device),
            claims.as_ref(),
        )
        .into_data()
        .try_into_vec_as::<f32>()
        .unwrap();
    logits
        .chunks_exact(5)
        .map(|c| c.try_into().unwrap())
        .collect()
}

/// Runs a gnn team of `robots` over `hosts` hosts for `steps` steps of episode `seed` and
/// checks the design's invariant: on every step every robot answered, the team chose what
/// one batched forward of the same bundle chooses, and each robot's logits are within 1e-4
/// of the batched ones (a NaN anywhere fails).
pub fn assert_gnn_matches_batched(test: &str, robots: u32, hosts: u32, steps: u64, seed: u64) {
    assert_bundle_matches_batched(test, None, robots, hosts, steps, seed);
}

/// [`assert_gnn_matches_batched`] with the bundle `weights` (the shipped one if `None`).
pub fn assert_bundle_matches_batched(
    test: &str,
    weights: Option<&Path>,
    robots: u32,
    hosts: u32,
    steps: u64,
    seed: u64,
) {
    let run = run_name(test);
    let path = weights.map(|w| w.to_str().unwrap().to_string());
    let mut policy = vec!["--policy", "gnn"];
    if let Some(path) = &path {
        policy.extend(["--weights", path]);
    }
    let setup = Setup {
        robots,
        steps,
        seed,
        deadline_ms: 5_000,
        period_ms: 0,
        policy: &policy,
        decisions: true,
        hosts,
        wake_limit: 0,
        scenario: "paper",
    };
    let mut team = Team::start(&run, &setup);
    team.wait(Duration::from_secs(120));
    assert!(team.sim.wait().unwrap().success());
    let lines = team.lines();
    assert_eq!(lines.len(), setup.steps as usize);
    assert_no_deadline_missed(&lines);
    let logged: Vec<Vec<serde_json::Value>> = (0..setup.robots as usize)
        .map(|i| team.decisions(i))
        .collect();
    let bundle = weights.map_or_else(models::default_bundle, |w| {
        models::Bundle::from_bytes(&std::fs::read(w).unwrap()).unwrap()
    });
    let scenario = Scenario::resolve("paper").unwrap();
    let mut episode = Episode::new(&scenario, setup.robots as usize, setup.seed).unwrap();
    let (mut linked, mut worst) = (0, 0.0f32);
    for line in &lines {
        let world = episode.world();
        linked += usize::from(world.graph().edge_count() > 0);
        let expected = batched_logits(&bundle, world, line.step);
        let actions: Vec<Primitive> = line
            .actions
            .iter()
            .map(|&a| Primitive::from_index(a as usize).unwrap())
            .collect();
        let batched: Vec<Primitive> = expected.iter().map(|l| models::argmax(l)).collect();
        // The safety layer ranks the fallbacks by each robot's own logits (equal to the
        // batched ones within 1e-4, checked below; a near tie could order them otherwise).
        let own: Vec<[f32; 5]> = logged
            .iter()
            .map(|robot| {
                let logits = &robot[line.step as usize]["logits"];
                std::array::from_fn(|k| logits[k].as_f64().expect("a finite logit") as f32)
            })
            .collect();
        let flown = steered(world, line.step, &batched, Some(&own));
        assert_eq!(actions, flown, "step {}", line.step);
        for (i, robot) in logged.iter().enumerate() {
            let d = &robot[line.step as usize];
            assert_eq!(d["step"], line.step);
            // The policy's own choice is the batched forward's; the safety layer's is above.
            assert_eq!(
                d["primitive"],
                batched[i].index(),
                "step {} robot {i}",
                line.step
            );
            for (k, want) in expected[i].iter().enumerate() {
                let got = d["logits"][k].as_f64().expect("a finite logit") as f32;
                let gap = (got - want).abs();
                assert!(
                    gap <= 1e-4,
                    "step {} robot {i} logit {k}: {got} against batched {want}",
                    line.step
                );
                worst = worst.max(gap);
            }
        }
        episode.advance(&actions);
    }
    assert!(
        worst.is_finite() && worst <= 1e-4,
        "logits differ by {worst}"
    );
    assert!(linked > 0, "some steps must exercise communication");
    // Every process of the team has exited (`team.wait`): it leaves nothing by itself.
    assert_no_files(&run);
    let _ = cleanup_run(&run);
}

/// A valid bundle with other weights than the shipped one (a freshly initialized network).
pub fn other_bundle() -> Vec<u8> {
    let shipped = models::default_bundle();
    let device = burn::prelude::Device::flex();
    device.seed(99);
    let gnn = gnn::Gnn::new(&shipped.manifest().architecture, &device).unwrap();
    gnn.to_bundle(shipped.manifest().clone())
        .unwrap()
        .to_bytes()
}

/// Live processes whose command line holds `run` as one argument: `(pid, command line)`.
pub fn processes_naming(run: &str) -> Vec<(u32, String)> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Some(pid) = entry
            .file_name()
            .to_str()
            .and_then(|s| s.parse::<u32>().ok())
        else {
            continue;
        };
        // A process that exited meanwhile has no command line any more; any other failure
        // to read one must fail the test rather than hide a live process.
        let raw = match std::fs::read(entry.path().join("cmdline")) {
            Ok(raw) => raw,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) if e.raw_os_error() == Some(ESRCH) => continue,
            Err(e) => panic!("cannot read {}: {e}", entry.path().display()),
        };
        let args: Vec<String> = raw
            .split(|&b| b == 0)
            .map(|a| String::from_utf8_lossy(a).into_owned())
            .collect();
        if args.iter().any(|a| a == run) && !is_zombie(&entry.path()) {
            found.push((pid, args.join(" ")));
        }
    }
    found
}

/// ESRCH, what reading a vanished process's files returns on Linux.
const ESRCH: i32 = 3;

fn is_zombie(proc_dir: &Path) -> bool {
    std::fs::read_to_string(proc_dir.join("stat"))
        .ok()
        .and_then(|s| {
            s.rsplit_once(')')
                .map(|(_, rest)| rest.trim_start().starts_with('Z'))
        })
        .unwrap_or(false)
}

/// The pid of the one process of `run` whose command line also holds all of `marks`.
pub fn pid_of(run: &str, marks: &[&str]) -> u32 {
    let start = Instant::now();
    loop {
        let hits: Vec<u32> = processes_naming(run)
            .into_iter()
            .filter(|(_, line)| {
                let line = format!(" {line} ");
                marks.iter().all(|m| line.contains(&format!(" {m} ")))
            })
            .map(|(pid, _)| pid)
            .collect();
        if hits.len() == 1 {
            return hits[0];
        }
        assert!(
            start.elapsed() < Duration::from_secs(180),
            "no single process with {marks:?}: {hits:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

pub fn signal(pid: u32, name: &str) {
    let status = Command::new("kill")
        .args([&format!("-{name}"), &pid.to_string()])
        .status()
        .unwrap();
    assert!(status.success(), "kill -{name} {pid}");
}
