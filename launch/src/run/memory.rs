//! What supervision saw of memory, the memory part of the run's report (its line in the
//! table is the report layer's): for each process of the team and the launcher, the
//! few samples that say whether it grew (first, last, largest), kept as the samples come so
//! that sampling a long run does not grow the launcher, and the team's totals.
//!
//! A leak is growth of private memory (`anon_kb`): RSS also grows when a process first touches
//! a shared segment (a robot first hearing a neighbour) or a code page, and the same shared
//! page shows in the RSS of every robot that maps it, so RSS growth alone does not mean a leak.
//!
//! Samples are recorded from the team's clean part on ([`CLEAN_FROM_STEP`]): before the first
//! step is done the processes are still starting, which is not growth. They are read by the
//! supervisor ([`super::memory_usage`]).

use super::memory_usage::{MemoryError, MemoryUsage, SUPPORTED};
use crate::plan::CLEAN_FROM_STEP;
use serde::{Deserialize, Serialize};

/// A usage tied to the step the simulator was on when it was read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct MemorySample {
    /// The step in progress: the one after the last recorded step.
    pub step: u64,
    #[serde(flatten)]
    pub usage: MemoryUsage,
}

/// The samples of one place in the team (world-sim, one robot, the launcher), kept as the
/// few that say whether it grew, so that sampling a long run does not grow the launcher.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct MemoryTrack {
    pub samples: u64,
    /// The processes sampled, in order: a respawned robot's new pid follows the old one.
    pub pids: Vec<u32>,
    pub first: MemorySample,
    pub last: MemorySample,
    /// The sample with the largest RSS.
    pub max: MemorySample,
}

impl MemoryTrack {
    fn new(pid: u32, sample: MemorySample) -> MemoryTrack {
        MemoryTrack {
            samples: 1,
            pids: vec![pid],
            first: sample,
            last: sample,
            max: sample,
        }
    }

    fn record(&mut self, pid: u32, sample: MemorySample) {
        self.samples += 1;
        if self.pids.last() != Some(&pid) {
            self.pids.push(pid);
        }
        self.last = sample;
        if sample.usage.rss_kb > self.max.usage.rss_kb {
            self.max = sample;
        }
    }

    /// Private memory gained from the first sample to the last (negative: shrank); the
    /// measure of a leak (see the module).
    pub fn private_growth_kb(&self) -> i64 {
        self.last.usage.anon_kb as i64 - self.first.usage.anon_kb as i64
    }

    /// RSS gained from the first sample to the last (negative: shrank).
    pub fn rss_growth_kb(&self) -> i64 {
        self.last.usage.rss_kb as i64 - self.first.usage.rss_kb as i64
    }
}

/// One robot's samples.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RobotMemory {
    pub id: u32,
    #[serde(flatten)]
    pub track: MemoryTrack,
}

/// Where a sample was taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sampled {
    Launcher,
    WorldSim,
    Robot(u32),
}

impl std::fmt::Display for Sampled {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Sampled::Launcher => f.write_str("launcher"),
            Sampled::WorldSim => f.write_str("world-sim"),
            Sampled::Robot(id) => write!(f, "robot {id}"),
        }
    }
}

/// The memory part of the run's report: every process's samples and the team's totals.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MemoryReport {
    /// How often every process was sampled, in milliseconds (0: not sampled).
    pub interval_ms: u64,
    /// Every how many samples a child's `pss_kb` was read again (a sample in between keeps
    /// the last one read): 1 up to 16 children, more in a larger team, whose page tables
    /// cost the kernel a walk at each read. 0: nothing sampled, or a report from before
    /// this field (which read it at every sample).
    #[serde(default)]
    pub pss_every: u64,
    /// Why there are no samples, when there are none.
    pub not_sampled: Option<String>,
    /// The launcher itself, which supervises and samples the team.
    pub launcher: Option<MemoryTrack>,
    /// The launcher's peak RSS over the whole launch, the summary of the record included.
    #[serde(default)]
    pub launcher_peak_kb: Option<u64>,
    pub world_sim: Option<MemoryTrack>,
    /// Ascending id.
    pub robots: Vec<RobotMemory>,
    /// world-sim's and the robots' first samples added up (sum `pss_kb` for the team's real
    /// footprint: summed RSS counts each shared page once per robot mapping it).
    pub team_first: Option<MemoryUsage>,
    /// Their last samples added up.
    pub team_last: Option<MemoryUsage>,
}

impl MemoryReport {
    /// An empty report of sampling every `interval_ms` (0: sampling off).
    pub fn new(interval_ms: u64) -> MemoryReport {
        MemoryReport {
            interval_ms,
            ..MemoryReport::default()
        }
    }

    /// Adds process `pid`'s `sample`, taken at `at`.
    pub fn record(&mut self, at: Sampled, pid: u32, sample: MemorySample) {
        let track = match at {
            Sampled::Launcher => &mut self.launcher,
            Sampled::WorldSim => &mut self.world_sim,
            Sampled::Robot(id) => {
                match self.robots.binary_search_by_key(&id, |r| r.id) {
                    Ok(i) => self.robots[i].track.record(pid, sample),
                    Err(i) => {
                        let track = MemoryTrack::new(pid, sample);
                        self.robots.insert(i, RobotMemory { id, track });
                    }
                }
                return;
            }
        };
        match track {
            Some(track) => track.record(pid, sample),
            None => *track = Some(MemoryTrack::new(pid, sample)),
        }
    }

    /// Adds the team's totals, and says why nothing was sampled if nothing was.
    pub fn finish(mut self) -> MemoryReport {
        let team: Vec<&MemoryTrack> = self.team().map(|(_, t)| t).collect();
        if !team.is_empty() {
            let mut first = MemoryUsage::default();
            let mut last = MemoryUsage::default();
            for track in team {
                first.add(&track.first.usage);
                last.add(&track.last.usage);
            }
            self.team_first = Some(first);
            self.team_last = Some(last);
        }
        let sampled = self.launcher.is_some() || self.team().next().is_some();
        if !sampled && self.not_sampled.is_none() {
            self.not_sampled = Some(if !SUPPORTED {
                MemoryError::Unsupported.to_string()
            } else if self.interval_ms == 0 {
                "sampling is off (memory_sample_ms = 0)".to_owned()
            } else {
                format!(
                    "the run ended before a sample was taken after step {} was done",
                    CLEAN_FROM_STEP - 1
                )
            });
        }
        self
    }

    /// world-sim and the robots, each with its track.
    pub fn team(&self) -> impl Iterator<Item = (Sampled, &MemoryTrack)> {
        let sim = self.world_sim.as_ref().map(|t| (Sampled::WorldSim, t));
        let robots = self.robots.iter().map(|r| (Sampled::Robot(r.id), &r.track));
        sim.into_iter().chain(robots)
    }

    /// The process of the team or the launcher that gained the most private memory.
    pub fn largest_private_growth(&self) -> Option<(Sampled, i64)> {
        let launcher = self.launcher.as_ref().map(|t| (Sampled::Launcher, t));
        self.team()
            .chain(launcher)
            .map(|(at, t)| (at, t.private_growth_kb()))
            .max_by_key(|&(_, growth)| growth)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn usage(rss_kb: u64, anon_kb: u64) -> MemoryUsage {
        MemoryUsage {
            rss_kb,
            anon_kb,
            shmem_kb: 10,
            pss_kb: rss_kb / 2,
        }
    }

    fn sample(step: u64, rss_kb: u64, anon_kb: u64) -> MemorySample {
        MemorySample {
            step,
            usage: usage(rss_kb, anon_kb),
        }
    }

    #[test]
    fn a_track_keeps_first_last_max_and_the_growth() {
        let mut report = MemoryReport::new(1000);
        let at = Sampled::Robot(3);
        report.record(at, 70, sample(1, 8000, 3000));
        report.record(at, 70, sample(500, 9000, 3500));
        report.record(at, 70, sample(900, 8500, 3400));
        let t = &report.robots[0].track;
        assert_eq!(t.samples, 3);
        assert_eq!((t.first.step, t.last.step, t.max.step), (1, 900, 500));
        assert_eq!(t.max.usage.rss_kb, 9000);
        assert_eq!(t.private_growth_kb(), 400);
        assert_eq!(t.rss_growth_kb(), 500);
        assert_eq!(t.pids, [70]);
    }

    #[test]
    fn a_shrinking_process_has_negative_growth() {
        let mut report = MemoryReport::new(1000);
        report.record(Sampled::WorldSim, 5, sample(1, 8000, 3000));
        report.record(Sampled::WorldSim, 5, sample(2, 7000, 2000));
        assert_eq!(report.world_sim.unwrap().private_growth_kb(), -1000);
    }

    #[test]
    fn a_respawned_robot_is_followed_under_its_id() {
        let mut report = MemoryReport::new(1000);
        report.record(Sampled::Robot(2), 40, sample(1, 8000, 3000));
        report.record(Sampled::Robot(0), 41, sample(1, 8000, 3000));
        report.record(Sampled::Robot(2), 55, sample(9, 6000, 2000));
        report.record(Sampled::Robot(2), 55, sample(12, 6100, 2100));
        let ids: Vec<u32> = report.robots.iter().map(|r| r.id).collect();
        assert_eq!(ids, [0, 2]);
        let t = &report.robots[1].track;
        assert_eq!(t.pids, [40, 55]);
        assert_eq!(t.samples, 3);
        assert_eq!(t.last.step, 12);
    }

    #[test]
    fn team_totals_and_the_largest_growth() {
        let mut report = MemoryReport::new(1000);
        report.record(Sampled::WorldSim, 1, sample(1, 10_000, 4000));
        report.record(Sampled::WorldSim, 1, sample(50, 10_000, 4100));
        for id in 0..3 {
            report.record(Sampled::Robot(id), 10 + id, sample(1, 8000, 3000));
            report.record(
                Sampled::Robot(id),
                10 + id,
                sample(50, 8000 + id as u64, 3000),
            );
        }
        report.record(Sampled::Robot(1), 11, sample(60, 8200, 3300));
        report.record(Sampled::Launcher, 99, sample(1, 6000, 2000));
        report.record(Sampled::Launcher, 99, sample(60, 6000, 2050));
        let mut report = report.finish();
        report.launcher_peak_kb = Some(20_480);
        assert_eq!(report.not_sampled, None);
        let first = report.team_first.unwrap();
        assert_eq!((first.rss_kb, first.anon_kb), (34_000, 13_000));
        assert_eq!(first.pss_kb, 17_000);
        let last = report.team_last.unwrap();
        assert_eq!((last.rss_kb, last.anon_kb), (34_202, 13_400));
        assert_eq!(
            report.largest_private_growth(),
            Some((Sampled::Robot(1), 300))
        );
        assert_eq!(
            report.line(),
            "world-sim 9.8→9.8, robots (median) 7.8→7.8, launcher 5.9→5.9 (peak 20.0) MB RSS; \
             largest private growth +300 kB (robot 1)"
        );
    }

    #[test]
    fn no_sample_says_why() {
        let off = MemoryReport::new(0).finish();
        assert_eq!(off.team_first, None);
        let reason = off.not_sampled.unwrap();
        if SUPPORTED {
            assert_eq!(reason, "sampling is off (memory_sample_ms = 0)");
            let short = MemoryReport::new(1000).finish();
            assert!(
                short
                    .line()
                    .starts_with("not sampled (the run ended before")
            );
        } else {
            assert_eq!(reason, "memory is read from /proc, which only Linux has");
        }
    }

    #[test]
    fn the_report_part_reads_back() {
        let mut report = MemoryReport::new(250);
        report.record(Sampled::Robot(1), 3, sample(4, 100, 50));
        let report = report.finish();
        let json = serde_json::to_value(&report).unwrap();
        assert_eq!(json["robots"][0]["id"], 1);
        assert_eq!(json["robots"][0]["first"]["step"], 4);
        assert_eq!(json["robots"][0]["first"]["anon_kb"], 50);
        let back: MemoryReport = serde_json::from_value(json).unwrap();
        assert_eq!(back, report);
    }
}
