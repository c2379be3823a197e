//! Supervision of one run: world-sim first, then the robots once it is ready; every child
//! reaped; signals forwarded; a dead robot reported (and restarted if asked); a dead
//! simulator stops the team.
//!
//! Each child is owned by one task that both reaps it and delivers signals to it, so a
//! signal can never reach a pid that was already reaped and reused. Children run in their
//! own process groups, so a terminal's Ctrl-C reaches only the launcher, which then stops
//! the team in order; and they get SIGTERM if the launcher itself dies.
//!
//! While the team runs, every child's memory is sampled by the same task (so that a sample,
//! too, never reads a reaped pid) on the supervisor's tick, and the launcher's own with it.

use crate::config::TeamConfig;
use crate::memory::{MemoryReport, MemorySample, MemoryUsage, Sampled};
use crate::program::Program;
use crate::summary::{CLEAN_FROM_STEP, last_recorded_step};
use nix::sys::signal::Signal;
use nix::unistd::Pid;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::{ExitStatus, Stdio};
use std::time::Duration;
use tokio::io::{AsyncBufReadExt, BufReader};
use tokio::process::{Child, ChildStdout, Command};
use tokio::signal::unix::{SignalKind, signal};
use tokio::sync::mpsc;
use tokio::time::{Instant, Interval, MissedTickBehavior, interval_at, sleep, sleep_until};
use wire::{RunName, SIM_NODE, live_nodes};

/// The exit code of world-sim and robot-node for bad input.
const BAD_INPUT: i32 = 2;

/// How often readiness of world-sim is polled.
const READY_POLL: Duration = Duration::from_millis(20);

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum End {
    /// world-sim finished its episode and exited 0.
    Completed,
    /// world-sim failed (or never became ready); the team was stopped.
    SimulatorFailed { reason: String },
    /// The launcher got this signal; the team was stopped.
    Interrupted { signal: Signal },
    /// A process could not be started; whatever had started was stopped.
    StartFailed { reason: String },
}

/// A robot process that failed (non-zero exit or a signal) while the simulator still ran.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Death {
    pub id: u32,
    /// Its exit status, e.g. `signal 9 (SIGKILL)` or `exit code 1`.
    pub status: String,
    /// The step the simulator was on: the one after the last recorded step.
    pub step: u64,
    pub respawned: bool,
}

/// What supervision saw.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    pub end: End,
    pub deaths: Vec<Death>,
    /// Children still alive after SIGKILL and the final wait (should always be empty).
    pub unreaped: Vec<String>,
    /// The processes' memory while the team ran.
    pub memory: MemoryReport,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Who {
    Simulator,
    Robot(u32),
}

impl From<Who> for Sampled {
    fn from(who: Who) -> Sampled {
        match who {
            Who::Simulator => Sampled::WorldSim,
            Who::Robot(id) => Sampled::Robot(id),
        }
    }
}

impl std::fmt::Display for Who {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Who::Simulator => f.write_str("world-sim"),
            Who::Robot(id) => write!(f, "robot {id}"),
        }
    }
}

struct Exited {
    who: Who,
    status: std::io::Result<ExitStatus>,
}

/// A running child, reached through the task that owns it.
struct Running {
    control: mpsc::UnboundedSender<Control>,
}

/// What the task owning a child is asked to do with it.
enum Control {
    Signal(Signal),
    /// Read its memory, tied to the simulator's `step`.
    SampleMemory {
        step: u64,
    },
}

/// One child's memory sample, sent back by the task that owns it.
struct ChildSample {
    who: Who,
    pid: u32,
    sample: MemorySample,
}

/// Supervises one run of `config`, the simulator writing its record to `record`.
pub struct Supervisor {
    config: TeamConfig,
    run: RunName,
    program: Program,
    record: PathBuf,
    running: BTreeMap<Who, Running>,
    exits_tx: mpsc::UnboundedSender<Exited>,
    exits: mpsc::UnboundedReceiver<Exited>,
    respawns: BTreeMap<u32, u32>,
    deaths: Vec<Death>,
    samples_tx: mpsc::UnboundedSender<ChildSample>,
    samples: mpsc::UnboundedReceiver<ChildSample>,
    memory: MemoryReport,
}

/// Signals the launcher reacts to.
struct Signals {
    interrupt: tokio::signal::unix::Signal,
    terminate: tokio::signal::unix::Signal,
}

impl Signals {
    fn install() -> std::io::Result<Signals> {
        Ok(Signals {
            interrupt: signal(SignalKind::interrupt())?,
            terminate: signal(SignalKind::terminate())?,
        })
    }

    async fn next(&mut self) -> Signal {
        tokio::select! {
            _ = self.interrupt.recv() => Signal::SIGINT,
            _ = self.terminate.recv() => Signal::SIGTERM,
        }
    }
}

enum Ready {
    Yes,
    Exited(std::io::Result<ExitStatus>),
    TimedOut,
    Signal(Signal),
}

impl Supervisor {
    pub fn new(config: TeamConfig, run: RunName, program: Program, record: PathBuf) -> Supervisor {
        let (exits_tx, exits) = mpsc::unbounded_channel();
        let (samples_tx, samples) = mpsc::unbounded_channel();
        let interval_ms = match config.memory_sample {
            Some(every) if crate::memory::SUPPORTED => every.as_millis() as u64,
            _ => 0,
        };
        Supervisor {
            config,
            run,
            program,
            record,
            running: BTreeMap::new(),
            exits_tx,
            exits,
            respawns: BTreeMap::new(),
            deaths: Vec::new(),
            samples_tx,
            samples,
            memory: MemoryReport::new(interval_ms),
        }
    }

    /// Runs the team to its end; every child has been reaped when this returns.
    pub async fn run(mut self) -> Outcome {
        let mut signals = match Signals::install() {
            Ok(s) => s,
            Err(e) => {
                return self.outcome(End::StartFailed {
                    reason: format!("cannot install signal handlers: {e}"),
                });
            }
        };
        let end = self.start_and_watch(&mut signals).await;
        let unreaped = self.stop_all(&mut signals).await;
        while let Ok(sample) = self.samples.try_recv() {
            self.record_sample(sample);
        }
        Outcome {
            unreaped,
            ..self.outcome(end)
        }
    }

    fn outcome(&mut self, end: End) -> Outcome {
        Outcome {
            end,
            deaths: std::mem::take(&mut self.deaths),
            unreaped: Vec::new(),
            memory: std::mem::take(&mut self.memory).finish(),
        }
    }

    async fn start_and_watch(&mut self, signals: &mut Signals) -> End {
        let ready = match self.start_simulator() {
            Ok(()) => self.wait_ready(signals).await,
            Err(reason) => return End::StartFailed { reason },
        };
        match ready {
            Ready::Yes => {}
            Ready::Signal(signal) => return End::Interrupted { signal },
            Ready::Exited(status) => {
                return End::SimulatorFailed {
                    reason: format!(
                        "world-sim exited before it was ready: {}",
                        describe(&status)
                    ),
                };
            }
            Ready::TimedOut => {
                return End::SimulatorFailed {
                    reason: format!(
                        "world-sim was not ready within {:?}",
                        self.config.ready_timeout
                    ),
                };
            }
        }
        tracing::info!(run = %self.config.run, "world-sim is ready; starting {} robots", self.config.robots);
        for id in 0..self.config.robots {
            if let Err(reason) = self.start_robot(id) {
                return End::StartFailed { reason };
            }
        }
        self.watch(signals).await
    }

    fn start_simulator(&mut self) -> Result<(), String> {
        let mut command = self.program.simulator(&self.config, &self.record);
        command.stdout(Stdio::piped());
        let mut child = self.spawn(Who::Simulator, command)?;
        if let Some(stdout) = child.stdout.take() {
            tokio::spawn(forward_simulator_stdout(stdout));
        }
        self.adopt(Who::Simulator, child);
        Ok(())
    }

    fn start_robot(&mut self, id: u32) -> Result<(), String> {
        let mut command = self.program.robot(&self.config, id);
        command.stdout(Stdio::inherit());
        let child = self.spawn(Who::Robot(id), command)?;
        self.adopt(Who::Robot(id), child);
        Ok(())
    }

    fn spawn(&self, who: Who, mut command: Command) -> Result<Child, String> {
        command
            .stdin(Stdio::null())
            .stderr(Stdio::inherit())
            .process_group(0)
            .kill_on_drop(true);
        // SAFETY: prctl is async-signal-safe and touches no memory of the parent.
        unsafe {
            command.pre_exec(|| {
                nix::sys::prctl::set_pdeathsig(Signal::SIGTERM).map_err(std::io::Error::from)
            });
        }
        let child = command
            .spawn()
            .map_err(|e| format!("cannot start {who} ({:?}): {e}", command.as_std()))?;
        tracing::debug!(%who, pid = child.id(), "started");
        Ok(child)
    }

    /// Hands `child` to a task that reaps it, delivers the signals sent to it and samples
    /// its memory: `child.id()` is `None` once reaped, so neither can reach a reused pid.
    fn adopt(&mut self, who: Who, mut child: Child) {
        let (control, mut incoming) = mpsc::unbounded_channel::<Control>();
        let exits = self.exits_tx.clone();
        let samples = self.samples_tx.clone();
        tokio::spawn(async move {
            let status = loop {
                tokio::select! {
                    status = child.wait() => break status,
                    Some(control) = incoming.recv() => {
                        let Some(pid) = child.id() else { continue };
                        match control {
                            Control::Signal(signal) => {
                                // A failure means it is already gone; its exit is on its way.
                                let _ = nix::sys::signal::kill(Pid::from_raw(pid as i32), signal);
                            }
                            Control::SampleMemory { step } => match MemoryUsage::read(pid) {
                                Ok(usage) => {
                                    let sample = MemorySample { step, usage };
                                    let _ = samples.send(ChildSample { who, pid, sample });
                                }
                                // Exiting (a zombie has no memory lines): nothing to sample.
                                Err(e) => tracing::debug!(%who, "memory not sampled: {e}"),
                            },
                        }
                    }
                }
            };
            let _ = exits.send(Exited { who, status });
        });
        self.running.insert(who, Running { control });
    }

    /// The memory tick: `None` when memory is not sampled. It first fires one period after
    /// the robots start.
    fn memory_ticker(&self) -> Option<Interval> {
        let every = self
            .config
            .memory_sample
            .filter(|_| self.memory.interval_ms > 0)?;
        let mut ticker = interval_at(Instant::now() + every, every);
        ticker.set_missed_tick_behavior(MissedTickBehavior::Delay);
        Some(ticker)
    }

    /// Samples the launcher and asks every child's task for its sample, all tied to the
    /// step in progress. Only while the episode runs: before the clean part the processes
    /// are still starting, and once the last step is recorded they are releasing their
    /// memory on the way out, which is neither the running team's memory.
    fn sample_memory(&mut self) {
        let step = self.current_step();
        if !(CLEAN_FROM_STEP..self.config.steps).contains(&step) {
            return;
        }
        let launcher = std::process::id();
        match MemoryUsage::read(launcher) {
            Ok(usage) => {
                self.memory
                    .record(Sampled::Launcher, launcher, MemorySample { step, usage })
            }
            Err(e) => tracing::debug!("the launcher's memory not sampled: {e}"),
        }
        for running in self.running.values() {
            let _ = running.control.send(Control::SampleMemory { step });
        }
    }

    fn record_sample(&mut self, s: ChildSample) {
        self.memory.record(s.who.into(), s.pid, s.sample);
    }

    /// Waits until world-sim's iceoryx2 node is alive: robots started before it would only
    /// wait for it, but a simulator that fails on start is then reported as such.
    async fn wait_ready(&mut self, signals: &mut Signals) -> Ready {
        let deadline = Instant::now() + self.config.ready_timeout;
        loop {
            if simulator_alive(&self.run) {
                return Ready::Yes;
            }
            tokio::select! {
                Some(exit) = self.exits.recv() => {
                    self.running.remove(&exit.who);
                    return Ready::Exited(exit.status);
                }
                signal = signals.next() => return Ready::Signal(signal),
                _ = sleep(READY_POLL) => {
                    if Instant::now() >= deadline {
                        return Ready::TimedOut;
                    }
                }
            }
        }
    }

    /// Until the simulator ends or a signal arrives.
    async fn watch(&mut self, signals: &mut Signals) -> End {
        let mut memory_ticker = self.memory_ticker();
        loop {
            tokio::select! {
                Some(sample) = self.samples.recv() => self.record_sample(sample),
                _ = tick(&mut memory_ticker) => self.sample_memory(),
                Some(exit) = self.exits.recv() => {
                    self.running.remove(&exit.who);
                    match exit.who {
                        Who::Simulator => return match exit.status {
                            Ok(status) if status.success() => {
                                self.drain(signals).await;
                                End::Completed
                            }
                            status => End::SimulatorFailed {
                                reason: format!(
                                    "world-sim died during step {}: {}",
                                    self.current_step(),
                                    describe(&status)
                                ),
                            },
                        },
                        // A robot exits 0 only once world-sim told it to stop (or vanished):
                        // its exit may be seen before world-sim's own.
                        Who::Robot(id) if matches!(&exit.status, Ok(s) if s.success()) => {
                            tracing::debug!("robot {id} ended its episode");
                        }
                        // Exit code 2 is robot-node's "bad arguments": the launch itself is
                        // wrong (a policy this build lacks, say), and a restart cannot help.
                        Who::Robot(id) if matches!(&exit.status, Ok(s) if s.code() == Some(BAD_INPUT)) => {
                            return End::StartFailed {
                                reason: format!("robot {id} rejected its configuration (exit code {BAD_INPUT}; its message is above)"),
                            };
                        }
                        Who::Robot(id) => self.robot_died(id, &exit.status),
                    }
                }
                signal = signals.next() => return End::Interrupted { signal },
            }
        }
    }

    fn current_step(&self) -> u64 {
        last_recorded_step(&self.record).map_or(0, |s| s + 1)
    }

    fn robot_died(&mut self, id: u32, status: &std::io::Result<ExitStatus>) {
        let step = self.current_step();
        let used = self.respawns.get(&id).copied().unwrap_or(0);
        let respawn = self.config.respawn && used < self.config.max_respawns;
        tracing::warn!(
            "robot {id} died during step {step}: {}{}",
            describe(status),
            if respawn { "; restarting it" } else { "" }
        );
        let respawned = respawn
            && match self.start_robot(id) {
                Ok(()) => {
                    self.respawns.insert(id, used + 1);
                    true
                }
                Err(reason) => {
                    tracing::error!("{reason}");
                    false
                }
            };
        self.deaths.push(Death {
            id,
            status: describe(status),
            step,
            respawned,
        });
    }

    /// After a completed episode robots are told to stop by world-sim; give them time.
    async fn drain(&mut self, signals: &mut Signals) {
        let deadline = Instant::now() + self.config.stop_timeout;
        while !self.running.is_empty() {
            tokio::select! {
                Some(exit) = self.exits.recv() => {
                    self.running.remove(&exit.who);
                    if !matches!(&exit.status, Ok(s) if s.success()) {
                        tracing::warn!("{} ended after the episode: {}", exit.who, describe(&exit.status));
                    }
                }
                _ = sleep_until(deadline) => {
                    let late: Vec<String> = self.running.keys().map(Who::to_string).collect();
                    tracing::warn!("still running {:?} after the episode: {}; stopping them", self.config.stop_timeout, late.join(", "));
                    return;
                }
                _ = signals.next() => return,
            }
        }
    }

    /// SIGTERM to every child, SIGKILL to those left after the stop timeout (or at once on
    /// a second signal), and reap them all. Returns those that could not be reaped.
    async fn stop_all(&mut self, signals: &mut Signals) -> Vec<String> {
        if self.running.is_empty() {
            return Vec::new();
        }
        tracing::info!("stopping {} processes", self.running.len());
        self.signal_all(Signal::SIGTERM);
        let deadline = Instant::now() + self.config.stop_timeout;
        let mut killed = false;
        while !self.running.is_empty() {
            tokio::select! {
                Some(exit) = self.exits.recv() => {
                    tracing::debug!("{} stopped: {}", exit.who, describe(&exit.status));
                    self.running.remove(&exit.who);
                }
                _ = sleep_until(deadline), if !killed => {
                    tracing::warn!("{} processes ignored SIGTERM; killing them", self.running.len());
                    self.signal_all(Signal::SIGKILL);
                    killed = true;
                }
                _ = signals.next(), if !killed => {
                    self.signal_all(Signal::SIGKILL);
                    killed = true;
                }
                _ = sleep(Duration::from_secs(10)), if killed => break,
            }
        }
        self.running.keys().map(Who::to_string).collect()
    }

    fn signal_all(&self, signal: Signal) {
        for running in self.running.values() {
            let _ = running.control.send(Control::Signal(signal));
        }
    }
}

/// The next tick of `ticker`; never, without one.
async fn tick(ticker: &mut Option<Interval>) {
    match ticker {
        Some(ticker) => {
            ticker.tick().await;
        }
        None => std::future::pending().await,
    }
}

/// Whether the run has a live world-sim node.
fn simulator_alive(run: &RunName) -> bool {
    match live_nodes(run) {
        Ok(nodes) => nodes.iter().any(|n| n == SIM_NODE),
        Err(e) => {
            tracing::debug!("cannot list the run's nodes yet: {e}");
            false
        }
    }
}

/// Forwards world-sim's stdout to the log; reads to the end so the pipe never fills and
/// blocks the simulator.
async fn forward_simulator_stdout(stdout: ChildStdout) {
    let mut lines = BufReader::new(stdout).lines();
    while let Ok(Some(line)) = lines.next_line().await {
        tracing::info!(target: "world-sim", "{line}");
    }
}

/// An exit status in words: `exit code 1`, `signal 9 (SIGKILL)`.
pub fn describe(status: &std::io::Result<ExitStatus>) -> String {
    use std::os::unix::process::ExitStatusExt;
    match status {
        Err(e) => format!("unknown ({e})"),
        Ok(s) => match (s.code(), s.signal()) {
            (Some(code), _) => format!("exit code {code}"),
            (None, Some(n)) => match Signal::try_from(n) {
                Ok(sig) => format!("signal {n} ({sig})"),
                Err(_) => format!("signal {n}"),
            },
            (None, None) => format!("{s}"),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::process::ExitStatusExt;

    #[test]
    fn statuses_in_words() {
        assert_eq!(describe(&Ok(ExitStatus::from_raw(1 << 8))), "exit code 1");
        assert_eq!(describe(&Ok(ExitStatus::from_raw(9))), "signal 9 (SIGKILL)");
        assert_eq!(
            describe(&Ok(ExitStatus::from_raw(15))),
            "signal 15 (SIGTERM)"
        );
    }
}
