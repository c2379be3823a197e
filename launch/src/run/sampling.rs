//! Sampling every process's memory while the team runs: on the supervisor's tick the launcher
//! reads its own memory and asks the task owning each child for the child's (see
//! [`super::child`]); the samples are kept in the report's memory part, which holds only the
//! few that say whether a process grew.

use super::child::{ChildSample, Running};
use super::memory::{MemoryReport, MemorySample, Sampled};
use super::memory_usage::{MemoryUsage, SUPPORTED};
use std::time::Duration;
use tokio::sync::mpsc;
use tokio::time::{Instant, Interval, MissedTickBehavior, interval_at};

/// The memory samples of one run, as they come.
pub(super) struct Sampler {
    /// How often to sample; `None`: not at all.
    every: Option<Duration>,
    memory: MemoryReport,
    samples_tx: mpsc::UnboundedSender<ChildSample>,
    samples: mpsc::UnboundedReceiver<ChildSample>,
}

impl Sampler {
    /// Samples every `every` (`None`, or a build without `/proc`: never).
    pub fn new(every: Option<Duration>) -> Sampler {
        let every = every.filter(|every| SUPPORTED && every.as_millis() > 0);
        let (samples_tx, samples) = mpsc::unbounded_channel();
        let interval_ms = every.map_or(0, |every| every.as_millis() as u64);
        Sampler {
            every,
            memory: MemoryReport::new(interval_ms),
            samples_tx,
            samples,
        }
    }

    /// Where a child's task sends its samples.
    pub fn sender(&self) -> mpsc::UnboundedSender<ChildSample> {
        self.samples_tx.clone()
    }

    /// The memory tick: `None` when memory is not sampled. It first fires one period after
    /// it is made (when the robots start).
    pub fn ticker(&self) -> Option<Interval> {
        let every = self.every?;
        let mut ticker = interval_at(Instant::now() + every, every);
        ticker.set_missed_tick_behavior(MissedTickBehavior::Delay);
        Some(ticker)
    }

    /// Samples the launcher and asks every running child for its sample, all tied to `step`.
    pub fn sample<'a>(&mut self, step: u64, running: impl Iterator<Item = &'a Running>) {
        let launcher = std::process::id();
        match MemoryUsage::read(launcher) {
            Ok(usage) => {
                self.memory
                    .record(Sampled::Launcher, launcher, MemorySample { step, usage })
            }
            Err(e) => tracing::debug!("the launcher's memory not sampled: {e}"),
        }
        for child in running {
            child.sample_memory(step);
        }
    }

    /// The next sample a child's task sends.
    pub async fn next(&mut self) -> Option<ChildSample> {
        self.samples.recv().await
    }

    /// Keeps a child's sample.
    pub fn record(&mut self, s: ChildSample) {
        self.memory.record(s.who.into(), s.pid, s.sample);
    }

    /// The memory part of the report, with the samples that already came.
    pub fn finish(&mut self) -> MemoryReport {
        while let Ok(sample) = self.samples.try_recv() {
            self.record(sample);
        }
        std::mem::take(&mut self.memory).finish()
    }
}

/// The next tick of `ticker`; never, without one.
pub(super) async fn tick(ticker: &mut Option<Interval>) {
    match ticker {
        Some(ticker) => {
            ticker.tick().await;
        }
        None => std::future::pending().await,
    }
}
