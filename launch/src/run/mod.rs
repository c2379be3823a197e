//! The run layer: starting, supervising and stopping one run's processes from the plan
//! ([`crate::plan::TeamConfig`]): world-sim first, then the robots once it is ready; every
//! child reaped; signals forwarded; a dead robot reported (and restarted if asked); a dead
//! simulator stops the team. It reads the plan and nothing above it; the report layer reads
//! what supervision saw ([`Outcome`]) and the record the simulator wrote.
//!
//! Each child is owned by one task ([`child`]) that both reaps it and delivers signals to it,
//! so a signal can never reach a pid that was already reaped and reused. Children run in
//! their own process groups, so a terminal's Ctrl-C reaches only the launcher, which then
//! stops the team in order; and they get SIGTERM if the launcher itself dies.
//!
//! While the team runs, every child's memory is sampled by the same task (so that a sample,
//! too, never reads a reaped pid) on the supervisor's tick, and the launcher's own with it
//! ([`memory_usage`]); the samples go to the report's memory part.

mod child;
pub mod cleanup;
pub mod hosted;
pub mod lock;
pub mod memory;
pub mod memory_usage;
pub mod program;
mod record_tail;
pub mod recorder;
mod sampling;
mod signals;

pub use child::describe;
pub use signals::interrupted_code;

use crate::plan::{CLEAN_FROM_STEP, TeamConfig};
use child::{Exited, Running, Who};
use memory::MemoryReport;
use nix::sys::signal::Signal;
use program::Program;
use record_tail::last_recorded_step;
use sampling::Sampler;
use serde::{Deserialize, Serialize};
use signals::Signals;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::{ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::mpsc;
use tokio::time::{Instant, sleep, sleep_until};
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

impl End {
    /// How the report names the end, and why it did not complete, when it did not.
    pub fn describe(&self) -> (&'static str, Option<String>) {
        match self {
            End::Completed => ("completed", None),
            End::Interrupted { signal } => ("interrupted", Some(format!("got {signal}"))),
            End::SimulatorFailed { reason } => ("simulator failed", Some(reason.clone())),
            End::StartFailed { reason } => ("start failed", Some(reason.clone())),
        }
    }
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
    /// When the first process was started, in nanoseconds since the Unix epoch.
    pub started_unix_ns: u64,
    /// Where world-sim served the team live to Foxglove, as it said.
    pub foxglove_address: Option<String>,
}

/// Supervises one run of `config`, the simulator writing its record to `record`.
pub struct Supervisor {
    config: TeamConfig,
    program: Program,
    record: PathBuf,
    running: BTreeMap<Who, Running>,
    exits_tx: mpsc::UnboundedSender<Exited>,
    exits: mpsc::UnboundedReceiver<Exited>,
    respawns: BTreeMap<u32, u32>,
    deaths: Vec<Death>,
    memory: Sampler,
    started_unix_ns: u64,
    foxglove_address: Arc<Mutex<Option<String>>>,
}

enum Ready {
    Yes,
    Exited(std::io::Result<ExitStatus>),
    TimedOut,
    Signal(Signal),
}

impl Supervisor {
    pub fn new(config: TeamConfig, program: Program, record: PathBuf) -> Supervisor {
        let (exits_tx, exits) = mpsc::unbounded_channel();
        let memory = Sampler::new(config.memory_sample);
        Supervisor {
            config,
            program,
            record,
            running: BTreeMap::new(),
            exits_tx,
            exits,
            respawns: BTreeMap::new(),
            deaths: Vec::new(),
            memory,
            started_unix_ns: 0,
            foxglove_address: Arc::default(),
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
        self.started_unix_ns = support::unix_time_ns();
        let end = self.start_and_watch(&mut signals).await;
        let unreaped = self.stop_all(&mut signals).await;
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
            memory: self.memory.finish(),
            started_unix_ns: self.started_unix_ns,
            foxglove_address: self.foxglove_address.lock().ok().and_then(|a| a.clone()),
        }
    }

    async fn start_and_watch(&mut self, signals: &mut Signals) -> End {
        if self.config.replay.is_some() {
            return self.start_robots_and_watch(signals).await;
        }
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
        self.start_robots_and_watch(signals).await
    }

    async fn start_robots_and_watch(&mut self, signals: &mut Signals) -> End {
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
        let mut child = child::spawn(Who::Simulator, command)?;
        if let Some(stdout) = child.stdout.take() {
            let address = Arc::clone(&self.foxglove_address);
            tokio::spawn(child::forward_simulator_stdout(stdout, address));
        }
        self.adopt(Who::Simulator, child);
        Ok(())
    }

    fn start_robot(&mut self, id: u32) -> Result<(), String> {
        let mut command = self.program.robot(&self.config, id)?;
        command.stdout(Stdio::inherit());
        let child = child::spawn(Who::Robot(id), command)?;
        self.adopt(Who::Robot(id), child);
        Ok(())
    }

    /// Hands `child` to the task that owns it from now on.
    fn adopt(&mut self, who: Who, child: tokio::process::Child) {
        let exits = self.exits_tx.clone();
        let samples = self.memory.sender();
        let running = child::adopt(who, child, exits, samples);
        self.running.insert(who, running);
    }

    /// Samples every process's memory, tied to the step in progress. Only while the episode
    /// runs: before the clean part the processes are still starting, and once the last step
    /// is recorded they are releasing their memory on the way out, which is neither the
    /// running team's memory.
    fn sample_memory(&mut self) {
        let step = self.current_step();
        if (CLEAN_FROM_STEP..self.config.steps).contains(&step) {
            self.memory
                .sample(step, self.config.steps, self.running.values());
        }
    }

    /// Waits until world-sim's iceoryx2 node is alive: robots started before it would only
    /// wait for it, but a simulator that fails on start is then reported as such.
    async fn wait_ready(&mut self, signals: &mut Signals) -> Ready {
        let deadline = Instant::now() + self.config.ready_timeout;
        loop {
            if simulator_alive(&self.config.run) {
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
        let mut memory_ticker = self.memory.ticker();
        loop {
            tokio::select! {
                Some(sample) = self.memory.next() => self.memory.record(sample),
                _ = sampling::tick(&mut memory_ticker) => self.sample_memory(),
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
                        // its exit may be seen before world-sim's own. Without world-sim,
                        // the team is done when every robot has played its log.
                        Who::Robot(id) if matches!(&exit.status, Ok(s) if s.success()) => {
                            tracing::debug!("robot {id} ended its episode");
                            if self.config.replay.is_some() && self.running.is_empty() {
                                return End::Completed;
                            }
                        }
                        // Exit code 2 is robot-node's "bad arguments": the launch itself is
                        // wrong (a policy this build lacks, say), and a restart cannot help.
                        Who::Robot(id) if matches!(&exit.status, Ok(s) if s.code() == Some(BAD_INPUT)) => {
                            return End::StartFailed {
                                reason: format!("robot {id} rejected its configuration (exit code {BAD_INPUT}; its message is above)"),
                            };
                        }
                        Who::Robot(id) => {
                            self.robot_died(id, &exit.status);
                            if self.config.replay.is_some() && self.running.is_empty() {
                                return End::Completed;
                            }
                        }
                    }
                }
                signal = signals.next() => return End::Interrupted { signal },
            }
        }
    }

    /// The step in progress: the one after the last recorded, or the team clock's slot.
    fn current_step(&self) -> u64 {
        match self
            .config
            .replay
            .as_ref()
            .and_then(|r| r.clock.clock().ok().flatten())
        {
            Some(clock) => clock.slot_at(std::time::SystemTime::now()).unwrap_or(0),
            None => last_recorded_step(&self.record).map_or(0, |s| s + 1),
        }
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
            running.signal(signal);
        }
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
