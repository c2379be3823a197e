//! `docs/deployment.md`'s teams on machines of their own: each machine a Linux network
//! namespace with a private mount namespace (its own `/dev/shm` and `/tmp`), the machines
//! joined by veth pairs into a bridge, every process started with the doc's commands and the
//! addresses a real network gives. A process that only works because every address is
//! 127.0.0.1, or because two hosts share one `/dev/shm`, fails here.
//!
//! Making namespaces needs root (CI runs as root). Elsewhere the tests say why they cannot
//! run and pass; with `CI=true` they fail instead.

use crate::common::{self, HOST, Setup, Team};
use episode::StepRecord;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The team of the doc: 4 robots, the paper's scenario, 200 steps.
const ROBOTS: u32 = 4;
const STEPS: u64 = 200;
const SEED: u64 = 7;
/// The router's port on machine 0, as in the doc.
const ROUTER_PORT: u16 = 7447;

/// A machine: a process holding a network and a mount namespace for the others to enter.
struct Machine {
    holder: Child,
    address: String,
}

/// Machines on one network, `10.77.0.<k + 1>/24`, joined by a bridge in a namespace of its
/// own; everything vanishes with the holders.
struct Machines {
    machines: Vec<Machine>,
    switch: Child,
}

impl Machines {
    /// `count` machines, or why they cannot be made here.
    fn new(count: usize) -> Result<Machines, String> {
        let switch = hold(&["--net"])?;
        let mut machines = Machines {
            machines: Vec::new(),
            switch,
        };
        let switch = machines.switch.id().to_string();
        run("ip", &["-V"]).map_err(|e| format!("no `ip` command: {e}"))?;
        enter(
            &switch,
            &["--net"],
            "ip link add br0 type bridge && ip link set br0 up",
        )?;
        for k in 0..count {
            let holder = hold(&["--net", "--mount", "--propagation", "private"])?;
            let pid = holder.id().to_string();
            let address = format!("10.77.0.{}", k + 1);
            machines.machines.push(Machine {
                holder,
                address: address.clone(),
            });
            let port = format!("p{k}");
            run(
                "ip",
                &[
                    "link", "add", "eth0", "netns", &pid, "type", "veth", "peer", "name", &port,
                    "netns", &switch,
                ],
            )?;
            enter(
                &switch,
                &["--net"],
                &format!("ip link set {port} master br0 && ip link set {port} up"),
            )?;
            enter(
                &pid,
                &["--net"],
                &format!(
                    "ip addr add {address}/24 dev eth0 && ip link set eth0 up && ip link set lo up"
                ),
            )?;
            enter(&pid, &["--mount"], &private_dirs_script())?;
        }
        Ok(machines)
    }

    fn address(&self, machine: usize) -> &str {
        &self.machines[machine].address
    }

    /// `HOST` with `args`, to be started on `machine`.
    fn command(&self, machine: usize, args: &[String]) -> Command {
        let mut command = Command::new("nsenter");
        command
            .args(["-t", &self.machines[machine].holder.id().to_string()])
            .args(["--net", "--mount", "--"])
            .arg(HOST)
            .args(args);
        command
    }

    /// Takes `machine`'s network interface down or up, as a pulled cable would.
    fn set_link(&self, machine: usize, up: bool) {
        let state = if up { "up" } else { "down" };
        let pid = self.machines[machine].holder.id().to_string();
        enter(&pid, &["--net"], &format!("ip link set eth0 {state}")).unwrap();
    }

    /// What is in `machine`'s `/dev/shm` and `/tmp`, but for the folders that bring this
    /// host's build in (see [`private_dirs_script`]).
    fn files(&self, machine: usize) -> String {
        let pid = self.machines[machine].holder.id().to_string();
        let out = Command::new("nsenter")
            .args([
                "-t",
                &pid,
                "--mount",
                "--",
                "find",
                "/dev/shm",
                "/tmp",
                "-mindepth",
                "1",
                "-xdev",
            ])
            .output()
            .expect("find runs in the machine");
        assert!(out.status.success(), "{out:?}");
        let build = build_dir();
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter(|line| !build.starts_with(line))
            .map(|line| format!("{line}\n"))
            .collect()
    }
}

impl Drop for Machines {
    fn drop(&mut self) {
        for holder in self
            .machines
            .iter_mut()
            .map(|m| &mut m.holder)
            .chain([&mut self.switch])
        {
            let _ = holder.kill();
            let _ = holder.wait();
        }
    }
}

/// A process in new namespaces of the kinds `unshare` is given, once it holds them.
fn hold(kinds: &[&str]) -> Result<Child, String> {
    let mut holder = Command::new("unshare")
        .args(kinds)
        .args(["--", "sleep", "infinity"])
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("no `unshare` command: {e}"))?;
    let ours = std::fs::read_link("/proc/self/ns/net").unwrap();
    let start = Instant::now();
    loop {
        if let Some(status) = holder.try_wait().unwrap() {
            let mut why = String::new();
            use std::io::Read;
            let _ = holder.stderr.take().unwrap().read_to_string(&mut why);
            return Err(format!(
                "`unshare {}` failed ({status}): {why}",
                kinds.join(" ")
            ));
        }
        let theirs = std::fs::read_link(format!("/proc/{}/ns/net", holder.id()));
        if theirs.is_ok_and(|t| t != ours) {
            return Ok(holder);
        }
        assert!(start.elapsed() < common::HANG, "unshare did not start");
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Runs `script` in the namespaces `kinds` of process `pid`.
/// The folder that holds both the binary the machines run and the tests' scratch folders
/// (the build's target folder).
fn build_dir() -> &'static Path {
    Path::new(env!("CARGO_TARGET_TMPDIR"))
        .ancestors()
        .find(|dir| Path::new(HOST).starts_with(dir))
        .expect("the binary and the scratch folders share the root at least")
}

/// The shell script that gives a machine its own `/dev/shm` and `/tmp`. A build under
/// `/tmp` (a checkout there, as CI's may be) stays reachable at its path: its target folder
/// (the binary, the records' scratch folders) is held in the new `/dev/shm` while `/tmp` is
/// replaced, then mounted back at its place; the folders that leads to are the only ones
/// [`Machines::files`] leaves out.
fn private_dirs_script() -> String {
    let bin = build_dir().display().to_string();
    if !build_dir().starts_with("/tmp") {
        return "mount -t tmpfs tmpfs /dev/shm && mount -t tmpfs tmpfs /tmp".to_owned();
    }
    format!(
        "set -e; mount -t tmpfs tmpfs /dev/shm; mkdir /dev/shm/.build; \
         mount --bind '{bin}' /dev/shm/.build; mount -t tmpfs tmpfs /tmp; \
         mkdir -p '{bin}'; mount --bind /dev/shm/.build '{bin}'; \
         umount /dev/shm/.build; rmdir /dev/shm/.build"
    )
}

fn enter(pid: &str, kinds: &[&str], script: &str) -> Result<(), String> {
    let args: Vec<&str> = ["-t", pid]
        .into_iter()
        .chain(kinds.iter().copied())
        .chain(["--", "sh", "-c", script])
        .collect();
    run("nsenter", &args)
}

fn run(program: &str, args: &[&str]) -> Result<(), String> {
    let out = Command::new(program)
        .args(args)
        .output()
        .map_err(|e| format!("{program}: {e}"))?;
    if out.status.success() {
        return Ok(());
    }
    Err(format!(
        "`{program} {}` failed: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr).trim()
    ))
}

/// The machines, or `None` when this machine cannot make them and the test may skip (not
/// in CI).
fn machines_or_skip(count: usize, test: &str) -> Option<Machines> {
    match Machines::new(count) {
        Ok(machines) => Some(machines),
        Err(why) if std::env::var("CI").is_ok_and(|v| v == "true") => {
            panic!("{test} needs network namespaces, and CI must run it: {why}")
        }
        Err(why) => {
            eprintln!("{test} skipped: cannot make network namespaces here ({why})");
            None
        }
    }
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|a| a.to_string()).collect()
}

/// How world-sim paces the doc's team in a test.
#[derive(Clone, Copy)]
struct Pace {
    period_ms: u64,
    deadline_ms: u64,
    hop_deadline_us: u64,
}

/// Paced like a team in the field: a robot that does not answer costs a step its deadline.
const FIELD: Pace = Pace {
    period_ms: 50,
    deadline_ms: 1_000,
    hop_deadline_us: 50_000,
};

/// Fast, with deadlines no loaded machine misses: for exact equality. (A hop deadline of
/// 200 ms was missed twice by the TLS team while the whole suite ran on 2 cores, with other
/// builds beside it; a message that is only late costs nothing more with a longer one.)
const EXACT: Pace = Pace {
    period_ms: 20,
    deadline_ms: 5_000,
    hop_deadline_us: 1_000_000,
};

/// How the machines talk: plain TCP, or mutual TLS with the certificates `launch certs` made
/// in a folder (machine `k` named `m<k>`), as docs/deployment.md's "Encryption" does it.
enum Transport {
    Tcp,
    Tls(PathBuf),
}

impl Transport {
    /// Machine `k`'s flags for a process listening on `port` and joining the router.
    fn flags(&self, machines: &Machines, machine: usize, listen: u16) -> Vec<String> {
        let scheme = match self {
            Transport::Tcp => "tcp",
            Transport::Tls(_) => "tls",
        };
        let router_at = format!("{scheme}/{}:{ROUTER_PORT}", machines.address(0));
        let listen = format!("{scheme}/0.0.0.0:{listen}");
        let mut flags = strings(&["--zenoh-listen", &listen]);
        if listen != format!("{scheme}/0.0.0.0:{ROUTER_PORT}") {
            flags.extend(strings(&["--zenoh-connect", &router_at]));
        }
        if let Transport::Tls(dir) = self {
            let config = dir.join(format!("m{machine}")).join("zenoh.json5");
            flags.extend(["--zenoh-config".to_owned(), config.display().to_string()]);
        }
        flags
    }

    /// Makes the team's certificates for `machines` with `launch certs`, into `dir`.
    fn tls(machines: &Machines, dir: &Path) -> Transport {
        let mut certs = Command::new(HOST);
        certs.arg("certs").arg("--out").arg(dir);
        for (k, machine) in machines.machines.iter().enumerate() {
            certs
                .arg("--machine")
                .arg(format!("m{k}={}", machine.address));
        }
        let out = certs.output().expect("launch certs runs");
        assert!(out.status.success(), "launch certs: {out:?}");
        Transport::Tls(dir.to_path_buf())
    }
}

/// The doc's team over `hosts` machines, robot `j` on machine `j % hosts`, the router and
/// world-sim on machine 0, started with the doc's commands.
struct Deployment<'a> {
    machines: &'a Machines,
    hosts: usize,
    record: PathBuf,
    router: Child,
    sim: Child,
    /// Robot `j`'s arguments and process.
    robots: Vec<(Vec<String>, Child)>,
}

impl<'a> Deployment<'a> {
    fn start(
        machines: &'a Machines,
        hosts: usize,
        record: &Path,
        pace: Pace,
        transport: &Transport,
    ) -> Deployment<'a> {
        let network = |machine: usize, listen: u16| {
            let mut flags = strings(&["--hosts", &hosts.to_string()]);
            flags.extend(transport.flags(machines, machine, listen));
            flags
        };
        let mut router_args = strings(&["router"]);
        router_args.extend(transport.flags(machines, 0, ROUTER_PORT));
        let router = machines
            .command(0, &router_args)
            .stdout(Stdio::null())
            .spawn()
            .expect("the router starts");
        let flags = machines
            .command(
                0,
                &strings(&["robot-flags", "--robots", &ROBOTS.to_string()]),
            )
            .output()
            .expect("robot-flags runs");
        assert!(flags.status.success(), "{flags:?}");
        let flags = String::from_utf8(flags.stdout).unwrap();
        let mut sim_args = strings(&["__world-sim", "--run", "field", "--robots", "4"]);
        sim_args.extend(strings(&["--steps", &STEPS.to_string()]));
        sim_args.extend(strings(&["--seed", &SEED.to_string()]));
        sim_args.extend(strings(&["--period-ms", &pace.period_ms.to_string()]));
        sim_args.extend(strings(&["--deadline-ms", &pace.deadline_ms.to_string()]));
        sim_args.extend(["--record".to_owned(), record.display().to_string()]);
        sim_args.extend(network(0, 7448));
        let sim = machines
            .command(0, &sim_args)
            .stdout(Stdio::null())
            .spawn()
            .expect("world-sim starts");
        let mut deployment = Deployment {
            machines,
            hosts,
            record: record.to_path_buf(),
            router,
            sim,
            robots: Vec::new(),
        };
        for id in 0..ROBOTS {
            let mut args = strings(&["__robot", "--run", "field", "--id", &id.to_string()]);
            args.extend(strings(&["--team", "4", "--policy", "gnn"]));
            let hop = pace.hop_deadline_us.to_string();
            args.extend(strings(&["--hop-deadline-us", &hop]));
            args.extend(flags.split_whitespace().map(str::to_owned));
            args.extend(network(id as usize % hosts, 7449 + id as u16));
            let robot = deployment.start_robot(id as usize, &args);
            deployment.robots.push((args, robot));
        }
        deployment
    }

    fn start_robot(&self, id: usize, args: &[String]) -> Child {
        self.machines
            .command(id % self.hosts, args)
            .stdout(Stdio::null())
            .spawn()
            .expect("a robot starts")
    }

    /// Kills every robot of `machine`, as if the machine had gone.
    fn kill_robots_of(&mut self, machine: usize) {
        for (_, robot) in self.robots.iter_mut().skip(machine).step_by(self.hosts) {
            robot.kill().expect("the robot is killed");
            robot.wait().expect("the killed robot is reaped");
        }
    }

    /// Starts `machine`'s robots again with the doc's commands.
    fn restart_robots_of(&mut self, machine: usize) {
        for id in (machine..self.robots.len()).step_by(self.hosts) {
            self.robots[id].1 = self.start_robot(id, &self.robots[id].0);
        }
    }

    /// The record's complete steps so far.
    fn lines(&self) -> Vec<StepRecord> {
        let text = std::fs::read_to_string(&self.record).unwrap_or_default();
        common::complete_lines(&text)
            .map(|l| serde_json::from_str(l).expect("a record line"))
            .collect()
    }

    /// Waits until the record has `steps` steps.
    fn wait_for_steps(&self, steps: usize) {
        let start = Instant::now();
        while self.lines().len() < steps {
            assert!(
                start.elapsed() < common::HANG,
                "the episode did not reach step {steps}"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// The record once world-sim and every robot have ended by themselves and the router
    /// has been stopped as the doc stops it.
    fn finish(mut self) -> Vec<StepRecord> {
        let start = Instant::now();
        let processes =
            std::iter::once(&mut self.sim).chain(self.robots.iter_mut().map(|r| &mut r.1));
        for (i, process) in processes.enumerate() {
            let status = loop {
                if let Some(status) = process.try_wait().unwrap() {
                    break status;
                }
                assert!(
                    start.elapsed() < common::HANG,
                    "process {i} of the team (0: world-sim) still runs after {:?}",
                    common::HANG
                );
                std::thread::sleep(Duration::from_millis(20));
            };
            assert!(
                status.success(),
                "process {i} of the team (0: world-sim) ended {status}"
            );
        }
        common::signal(self.router.id(), "INT");
        let ended = self.router.wait().unwrap();
        assert_eq!(
            ended.code(),
            Some(130),
            "the router ends on Ctrl-C: {ended}"
        );
        self.lines()
    }
}

impl Drop for Deployment<'_> {
    fn drop(&mut self) {
        let all = [&mut self.router, &mut self.sim]
            .into_iter()
            .chain(self.robots.iter_mut().map(|r| &mut r.1));
        for process in all {
            let _ = process.kill();
            let _ = process.wait();
        }
    }
}

/// The same team, seed and weights on one host: robots and world-sim in this namespace.
fn one_host_reference() -> &'static [StepRecord] {
    static REFERENCE: OnceLock<Vec<StepRecord>> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        let run = common::run_name("ns-reference");
        let setup = Setup {
            robots: ROBOTS,
            steps: STEPS,
            seed: SEED,
            deadline_ms: 5_000,
            period_ms: 0,
            policy: &["--policy", "gnn", "--team", "4"],
            decisions: false,
            hosts: 1,
            wake_limit: 0,
            scenario: "paper",
        };
        let mut team = Team::start(&run, &setup);
        team.wait(common::HANG);
        let lines = team.lines();
        common::assert_no_deadline_missed(&lines);
        common::assert_no_files(&run);
        lines
    })
}

fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Plays the doc's team over `hosts` machines and checks it against one host.
fn check_deployment(hosts: usize, tls: bool, test: &str) {
    let Some(machines) = machines_or_skip(hosts, test) else {
        return;
    };
    let dir = scratch(test);
    let record = dir.join("field.jsonl");
    let transport = if tls {
        Transport::tls(&machines, &dir.join("certs"))
    } else {
        Transport::Tcp
    };
    let lines = Deployment::start(&machines, hosts, &record, EXACT, &transport).finish();
    for machine in 0..hosts {
        let left = machines.files(machine);
        assert!(
            left.is_empty(),
            "machine {machine} keeps files after the run:\n{left}"
        );
    }
    assert_eq!(lines.len(), STEPS as usize, "steps recorded");
    common::assert_no_deadline_missed(&lines);
    let network: u64 = lines.iter().map(|l| u64::from(l.messages.network)).sum();
    assert!(
        network > 0,
        "no message crossed the network: {:?}",
        lines[0].messages
    );
    let reference = one_host_reference();
    for (here, there) in lines.iter().zip(reference) {
        assert_eq!(
            (here.actions.as_slice(), here.covered),
            (there.actions.as_slice(), there.covered),
            "step {}: over {hosts} machines against one host",
            here.step
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_two_machine_team_of_the_deployment_doc_plays_as_on_one_host() {
    check_deployment(2, false, "ns-two-machines");
}

#[test]
fn one_robot_per_machine_plays_as_on_one_host() {
    check_deployment(4, false, "ns-four-machines");
}

#[test]
fn the_two_machine_team_over_mutual_tls_plays_as_on_one_host() {
    check_deployment(2, true, "ns-two-machines-tls");
}

/// Robots of machine 1 (odd ids) a step's record misses; machine 0's must never be missing.
fn missing_of_machine_1(line: &StepRecord) -> bool {
    assert!(
        line.missing.iter().all(|m| m % 2 == 1),
        "step {}: a robot of the surviving machine missed its action ({:?})",
        line.step,
        line.missing
    );
    !line.missing.is_empty()
}

#[test]
fn a_machine_lost_mid_episode_and_started_again_rejoins_the_team() {
    let test = "ns-machine-lost";
    let Some(machines) = machines_or_skip(2, test) else {
        return;
    };
    let dir = scratch(test);
    let mut team = Deployment::start(
        &machines,
        2,
        &dir.join("field.jsonl"),
        FIELD,
        &Transport::Tcp,
    );
    team.wait_for_steps(60);
    team.kill_robots_of(1);
    let killed_at = team.lines().len();
    team.wait_for_steps(killed_at + 5);
    let restarted_at = team.lines().len();
    team.restart_robots_of(1);
    let lines = team.finish();
    assert_eq!(lines.len(), STEPS as usize, "steps recorded");
    let lost: Vec<bool> = lines.iter().map(missing_of_machine_1).collect();
    assert!(
        lines[killed_at + 1..restarted_at]
            .iter()
            .all(|l| l.missing == [1, 3]),
        "world-sim records both lost robots missing from the step after the kill"
    );
    let back = (restarted_at..lines.len())
        .find(|&s| lines[s].missing != [1, 3])
        .expect("a restarted robot answers again");
    let rejoined = (back..lines.len()).find(|&s| !lost[s]).unwrap();
    assert!(
        rejoined <= back + 2 && lost[rejoined..].iter().all(|l| !l),
        "the restarted robots answer from step {back}, all of them from {rejoined} on: {:?}",
        lines[back..rejoined + 1]
            .iter()
            .map(|l| &l.missing)
            .collect::<Vec<_>>()
    );
    eprintln!(
        "{test}: machine 1 killed after step {killed_at}, restarted after step {restarted_at}; \
         its robots answer from step {back}, all from {rejoined}"
    );
    for line in &lines[back..] {
        for robot in &line.robots {
            assert_eq!(
                robot.weights_version, line.weights_version,
                "step {}: robot {} decides with other weights than the team's",
                line.step, robot.id
            );
        }
    }
    for machine in 0..2 {
        let left = machines.files(machine);
        assert!(left.is_empty(), "machine {machine} keeps files:\n{left}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_link_between_machines_cut_for_three_seconds_heals() {
    let test = "ns-link-cut";
    let Some(machines) = machines_or_skip(2, test) else {
        return;
    };
    let dir = scratch(test);
    let team = Deployment::start(
        &machines,
        2,
        &dir.join("field.jsonl"),
        FIELD,
        &Transport::Tcp,
    );
    team.wait_for_steps(60);
    machines.set_link(1, false);
    std::thread::sleep(Duration::from_secs(3));
    machines.set_link(1, true);
    let healed_from = team.lines().len();
    let lines = team.finish();
    assert_eq!(lines.len(), STEPS as usize, "steps recorded");
    let cut: Vec<bool> = lines.iter().map(missing_of_machine_1).collect();
    assert!(
        cut[60..healed_from].iter().any(|&c| c),
        "the cut shows as machine 1's robots missing"
    );
    let last_cut = cut.iter().rposition(|&c| c).unwrap();
    eprintln!(
        "{test}: link down after step 60 for 3 s ({} steps missed by machine 1), back after \
         step {healed_from}, last step missed {last_cut}",
        cut.iter().filter(|&&c| c).count()
    );
    assert!(
        last_cut < healed_from + 50,
        "machine 1's robots still miss steps {} steps after the link is back",
        last_cut - healed_from
    );
    let _ = std::fs::remove_dir_all(dir);
}
