//! One child process of the run and the task that owns it. The task both reaps the child and
//! delivers what the supervisor asks of it (a signal, a memory sample), so neither can ever
//! reach a pid that was already reaped and reused: `Child::id()` is `None` once reaped.

use super::memory::{MemorySample, Sampled};
use super::memory_usage::{MemoryError, MemoryUsage};
use nix::sys::signal::Signal;
use nix::unistd::Pid;
use std::process::{ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use tokio::io::{AsyncBufReadExt, BufReader};
use tokio::process::{Child, ChildStdout, Command};
use tokio::sync::mpsc;

/// Which process of the run a child is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(super) enum Who {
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

/// A child that was reaped, and how it ended.
pub(super) struct Exited {
    pub who: Who,
    pub status: std::io::Result<ExitStatus>,
}

/// One child's memory sample, sent back by the task that owns it.
pub(super) struct ChildSample {
    pub who: Who,
    pub pid: u32,
    pub sample: MemorySample,
}

/// A running child, reached through the task that owns it.
pub(super) struct Running {
    control: mpsc::UnboundedSender<Control>,
}

/// What the task owning a child is asked to do with it.
enum Control {
    Signal(Signal),
    /// Read its memory, tied to the simulator's `step`; its `Pss` too when `pss` (or when
    /// it was never read), else the last one read.
    SampleMemory {
        step: u64,
        pss: bool,
    },
}

impl Running {
    /// Sends `signal` to the child, unless it was already reaped.
    pub fn signal(&self, signal: Signal) {
        let _ = self.control.send(Control::Signal(signal));
    }

    /// Asks for the child's memory, tied to `step`, its `Pss` read again if `pss`; it comes
    /// back as a [`ChildSample`].
    pub fn sample_memory(&self, step: u64, pss: bool) {
        let _ = self.control.send(Control::SampleMemory { step, pss });
    }
}

/// Starts `command` as `who`: no stdin, stderr shared, in its own process group (so a
/// terminal's Ctrl-C reaches only the launcher), killed if dropped, and sent SIGTERM if the
/// launcher itself dies.
pub(super) fn spawn(who: Who, mut command: Command) -> Result<Child, String> {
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

/// Hands `child` to a task that reaps it (sending its [`Exited`] to `exits`), delivers the
/// signals sent to it and sends its memory samples to `samples`.
pub(super) fn adopt(
    who: Who,
    mut child: Child,
    exits: mpsc::UnboundedSender<Exited>,
    samples: mpsc::UnboundedSender<ChildSample>,
) -> Running {
    let (control, mut incoming) = mpsc::unbounded_channel::<Control>();
    tokio::spawn(async move {
        let mut last_pss_kb = None;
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
                        Control::SampleMemory { step, pss } => match read_memory(pid, pss, last_pss_kb) {
                            Ok(usage) => {
                                last_pss_kb = Some(usage.pss_kb);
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
    Running { control }
}

/// Child `pid`'s memory now: its `Pss` read again if `pss` or never read, else `last_pss_kb`.
fn read_memory(pid: u32, pss: bool, last_pss_kb: Option<u64>) -> Result<MemoryUsage, MemoryError> {
    match last_pss_kb {
        Some(pss_kb) if !pss => MemoryUsage::read_keeping_pss(pid, pss_kb),
        _ => MemoryUsage::read(pid),
    }
}

/// Forwards world-sim's stdout to the log; reads to the end so the pipe never fills and
/// blocks the simulator.
/// Forwards world-sim's stdout to the log, keeping the address its live view bound
/// (`{"foxglove_address": ...}`) in `foxglove_address`.
pub(super) async fn forward_simulator_stdout(
    stdout: ChildStdout,
    foxglove_address: Arc<Mutex<Option<String>>>,
) {
    let mut lines = BufReader::new(stdout).lines();
    while let Ok(Some(line)) = lines.next_line().await {
        let said = serde_json::from_str::<serde_json::Value>(&line).ok();
        match said.as_ref().and_then(|v| v["foxglove_address"].as_str()) {
            Some(address) => {
                tracing::info!("world-sim serves the team live to Foxglove on ws://{address}");
                if let Ok(mut held) = foxglove_address.lock() {
                    *held = Some(address.to_owned());
                }
            }
            None => tracing::info!(target: "world-sim", "{line}"),
        }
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

    #[cfg(target_os = "linux")]
    #[test]
    fn a_child_s_pss_is_read_when_asked_or_never_read_and_kept_otherwise() {
        let pid = std::process::id();
        let first = read_memory(pid, false, None).unwrap();
        assert!(first.pss_kb > 0, "a first sample reads the Pss: {first:?}");
        assert_eq!(read_memory(pid, false, Some(7)).unwrap().pss_kb, 7);
        assert_ne!(read_memory(pid, true, Some(7)).unwrap().pss_kb, 7);
    }
}
