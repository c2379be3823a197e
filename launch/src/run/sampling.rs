//! Sampling every process's memory while the team runs: on the supervisor's tick the launcher
//! reads its own memory and asks the task owning each child for the child's (see
//! [`super::child`]); the samples are kept in the report's memory part, which holds only the
//! few that say whether a process grew.

use super::child::{ChildSample, Running};
use super::memory::{MemoryReport, MemorySample, Sampled};
use super::memory_usage::{MemoryUsage, SUPPORTED, pss_due, pss_every};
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
    /// Sampling rounds asked for so far.
    rounds: u64,
    /// The step of the last round.
    last_step: Option<u64>,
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
            rounds: 0,
            last_step: None,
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

    /// Samples the launcher and asks every running child for its sample, all tied to `step`
    /// of an episode of `steps`; the children's `Pss` only when due ([`pss_due`]) or when
    /// this round may be the last (the episode would end before the next at the last
    /// round's pace), so that the team's last samples have a `Pss` of their own.
    pub fn sample<'a>(
        &mut self,
        step: u64,
        steps: u64,
        running: impl ExactSizeIterator<Item = &'a Running>,
    ) {
        let children = running.len() as u64;
        let pss = reads_pss(self.rounds, children, self.last_step, step, steps);
        self.rounds += 1;
        self.last_step = Some(step);
        self.memory.pss_every = pss_every(children);
        let launcher = std::process::id();
        match MemoryUsage::read(launcher) {
            Ok(usage) => {
                self.memory
                    .record(Sampled::Launcher, launcher, MemorySample { step, usage })
            }
            Err(e) => tracing::debug!("the launcher's memory not sampled: {e}"),
        }
        for child in running {
            child.sample_memory(step, pss);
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

/// Whether round `round` of a team of `children`, at `step` of `steps` (the round before at
/// `last_step`), reads the children's `Pss`: when due, or when it may be the last round.
fn reads_pss(round: u64, children: u64, last_step: Option<u64>, step: u64, steps: u64) -> bool {
    let may_be_last =
        last_step.is_some_and(|last| step.saturating_add(step.saturating_sub(last)) >= steps);
    may_be_last || pss_due(round, children)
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

#[cfg(test)]
mod tests {
    use super::reads_pss;

    #[test]
    fn a_large_team_reads_pss_when_due_and_in_what_may_be_the_last_round() {
        // 257 processes: due every 17 rounds; an episode of 300 steps, 25 steps a round.
        let rounds: Vec<u64> = (0u64..12)
            .filter(|&round| {
                let step = 1 + 25 * round;
                let last = round.checked_sub(1).map(|r| 1 + 25 * r);
                reads_pss(round, 257, last, step, 300)
            })
            .collect();
        // Round 11 is at step 276: at that pace the next would be past the end.
        assert_eq!(rounds, [0, 11]);
        assert!((0..12).all(|round| reads_pss(round, 16, None, 1, 300)));
    }
}
