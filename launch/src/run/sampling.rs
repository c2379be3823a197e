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
    /// of an episode of `steps`; a child's `Pss` only in its turn ([`pss_due`]) or when this
    /// round may be the last (at the last rounds' pace the episode would end within the
    /// next two), so that an episode that runs to its end at a steady pace ends with every
    /// child's `Pss` read in its last round.
    pub fn sample<'a>(
        &mut self,
        step: u64,
        steps: u64,
        running: impl ExactSizeIterator<Item = &'a Running>,
    ) {
        let children = running.len() as u64;
        let last = may_be_last(self.last_step, step, steps);
        let round = self.rounds;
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
        for (index, child) in (0u64..).zip(running) {
            child.sample_memory(step, last || pss_due(round, index, children));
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

/// Whether a round at `step` of `steps`, the round before it at `last_step`, may be the last:
/// at that pace the episode would end within two more rounds.
fn may_be_last(last_step: Option<u64>, step: u64, steps: u64) -> bool {
    last_step.is_some_and(|last| {
        let pace = step.saturating_sub(last);
        step.saturating_add(pace.saturating_mul(2)) >= steps
    })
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
    use super::may_be_last;

    #[test]
    fn a_round_may_be_the_last_when_the_episode_ends_within_two_more_at_its_pace() {
        // An episode of 300 steps sampled every 25 steps: rounds at 1, 26, ..., 276.
        let last: Vec<u64> = (0u64..12)
            .map(|round| 1 + 25 * round)
            .filter(|&step| may_be_last(step.checked_sub(25), step, 300))
            .collect();
        assert_eq!(last, [251, 276]);
        assert!(!may_be_last(None, 299, 300), "the first round has no pace");
        assert!(may_be_last(Some(1), u64::MAX - 1, u64::MAX), "no overflow");
        assert!(
            !may_be_last(Some(0), 1, u64::MAX),
            "an endless episode never ends"
        );
    }
}
