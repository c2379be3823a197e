//! What a process holds in memory, read from `/proc/<pid>`: the supervisor samples every
//! child (and the launcher) with it while the team runs, so that a long run (the soak of
//! docs/reliability.md) shows whether any process grows. Reading `/proc` is Linux-only;
//! elsewhere the report says memory was not sampled.
//!
//! Each sample reads two files of `/proc/<pid>`:
//!
//! - `status`: `VmRSS` (what `top` shows), split by the kernel into `RssAnon` (private heap
//!   and stacks), `RssFile` (the binary and libraries) and `RssShmem` (shared memory: the
//!   iceoryx2 segments in `/dev/shm` this process has touched).
//! - `smaps_rollup`: `Pss`, the process's fair share of its pages, a shared page counting
//!   `1/k` in each of its `k` mappers, so that summing it over the team counts every page
//!   once. The kernel walks every page table of the process to answer: 550 us of CPU for a
//!   robot here against 58 us for `status`, so a large team's children take turns to have
//!   it read ([`pss_due`]), and a sample in between keeps the child's last `Pss`.

use serde::{Deserialize, Serialize};

/// Whether this build can sample memory (it reads `/proc`).
pub const SUPPORTED: bool = cfg!(target_os = "linux");

/// What one process holds in memory at one moment, in kB as the kernel reports it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MemoryUsage {
    /// Resident set (`VmRSS`): private, file and shared pages alike.
    pub rss_kb: u64,
    /// Private anonymous pages (`RssAnon`): heap and stacks, where a leak shows.
    pub anon_kb: u64,
    /// Shared-memory pages (`RssShmem`), each counted in every process that maps it.
    pub shmem_kb: u64,
    /// Proportional share (`Pss`): sums over processes without counting shared pages twice.
    pub pss_kb: u64,
}

impl MemoryUsage {
    /// Reads the usage from the texts of `/proc/<pid>/status` and `/proc/<pid>/smaps_rollup`.
    pub fn parse(status: &str, smaps_rollup: &str) -> Result<MemoryUsage, MemoryError> {
        let usage = MemoryUsage::parse_status(status, 0)?;
        let pss_kb = kb_field(smaps_rollup, "Pss").ok_or(MemoryError::MissingField {
            file: "smaps_rollup",
            key: "Pss",
        })?;
        Ok(MemoryUsage { pss_kb, ..usage })
    }

    /// Reads the usage from the text of `/proc/<pid>/status`, with a `Pss` read earlier.
    pub fn parse_status(status: &str, pss_kb: u64) -> Result<MemoryUsage, MemoryError> {
        let field = |key: &'static str| {
            kb_field(status, key).ok_or(MemoryError::MissingField {
                file: "status",
                key,
            })
        };
        Ok(MemoryUsage {
            rss_kb: field("VmRSS")?,
            anon_kb: field("RssAnon")?,
            shmem_kb: field("RssShmem")?,
            pss_kb,
        })
    }

    /// The usage of process `pid` now, its `Pss` included.
    #[cfg(target_os = "linux")]
    pub fn read(pid: u32) -> Result<MemoryUsage, MemoryError> {
        MemoryUsage::parse(&proc_file(pid, "status")?, &proc_file(pid, "smaps_rollup")?)
    }

    /// The usage of process `pid` now, with the `Pss` it had when last read (`pss_kb`): one
    /// cheap file instead of a walk of the process's page tables.
    #[cfg(target_os = "linux")]
    pub fn read_keeping_pss(pid: u32, pss_kb: u64) -> Result<MemoryUsage, MemoryError> {
        MemoryUsage::parse_status(&proc_file(pid, "status")?, pss_kb)
    }

    /// Memory is read from `/proc`, which this system does not have.
    #[cfg(not(target_os = "linux"))]
    pub fn read(_pid: u32) -> Result<MemoryUsage, MemoryError> {
        Err(MemoryError::Unsupported)
    }

    /// Memory is read from `/proc`, which this system does not have.
    #[cfg(not(target_os = "linux"))]
    pub fn read_keeping_pss(_pid: u32, _pss_kb: u64) -> Result<MemoryUsage, MemoryError> {
        Err(MemoryError::Unsupported)
    }

    /// Adds `other`'s pages (the team's totals).
    pub fn add(&mut self, other: &MemoryUsage) {
        self.rss_kb += other.rss_kb;
        self.anon_kb += other.anon_kb;
        self.shmem_kb += other.shmem_kb;
        self.pss_kb += other.pss_kb;
    }
}

/// The launcher's own peak RSS so far (`VmHWM`). Read once the run is summarized: reading a
/// long run's record is the launcher's largest moment, after the team has stopped.
#[cfg(target_os = "linux")]
pub fn own_peak_rss_kb() -> Option<u64> {
    kb_field(&std::fs::read_to_string("/proc/self/status").ok()?, "VmHWM")
}

/// Memory is read from `/proc`, which this system does not have.
#[cfg(not(target_os = "linux"))]
pub fn own_peak_rss_kb() -> Option<u64> {
    None
}

#[cfg(target_os = "linux")]
fn proc_file(pid: u32, file: &'static str) -> Result<String, MemoryError> {
    std::fs::read_to_string(format!("/proc/{pid}/{file}")).map_err(|source| MemoryError::Read {
        pid,
        file,
        source,
    })
}

/// Children whose `Pss` one sampling round reads again, at most, but for a child's first
/// sample (which always reads it) and a round that may be the last: in a larger team each
/// child has it read every `ceil(children / PSS_PER_ROUND)` rounds, in turns. At 256
/// robots (257 children with world-sim) and the default second, every 17 s, and sampling
/// takes about 1 % of two cores instead of 7 %.
pub const PSS_PER_ROUND: u64 = 16;

/// How often, in rounds, each of `children` has its `Pss` read.
pub fn pss_every(children: u64) -> u64 {
    children.div_ceil(PSS_PER_ROUND).max(1)
}

/// Whether round `round` (from 0) reads the `Pss` of child `index` of `children`: the
/// children take turns, so that each round reads at most [`PSS_PER_ROUND`] of them.
pub fn pss_due(round: u64, index: u64, children: u64) -> bool {
    (round + index).is_multiple_of(pss_every(children))
}

/// The value of a `Key:   1234 kB` line of a `/proc` file.
fn kb_field(text: &str, key: &str) -> Option<u64> {
    text.lines().find_map(|line| {
        let value = line.strip_prefix(key)?.strip_prefix(':')?;
        value.trim().strip_suffix("kB")?.trim().parse().ok()
    })
}

/// A process whose memory could not be read (gone, or a zombie, whose memory is freed).
#[derive(Debug, thiserror::Error)]
pub enum MemoryError {
    #[error("cannot read /proc/{pid}/{file}: {source}")]
    Read {
        pid: u32,
        file: &'static str,
        source: std::io::Error,
    },
    #[error("/proc/<pid>/{file} has no `{key}` line (an exited process, or an old kernel)")]
    MissingField {
        file: &'static str,
        key: &'static str,
    },
    #[error("memory is read from /proc, which only Linux has")]
    Unsupported,
}

#[cfg(test)]
mod tests {
    use super::*;

    const STATUS: &str = "Name:\tlaunch\nUmask:\t0022\nState:\tS (sleeping)\nVmPeak:\t  120000 kB\nVmRSS:\t    9216 kB\nRssAnon:\t    3072 kB\nRssFile:\t    4096 kB\nRssShmem:\t    2048 kB\nVmSwap:\t       0 kB\nThreads:\t2\n";
    const SMAPS_ROLLUP: &str = "56207b905000-7ffebdbe4000 ---p 00000000 00:00 0                          [rollup]\nRss:                9216 kB\nPss:                5000 kB\nPss_Dirty:           112 kB\nPss_Anon:           3072 kB\n";
    /// A zombie's status: its memory is gone, and so are the memory lines.
    const ZOMBIE_STATUS: &str = "Name:\trobot\nState:\tZ (zombie)\nThreads:\t1\n";

    #[test]
    fn proc_files_parse() {
        let full = MemoryUsage {
            rss_kb: 9216,
            anon_kb: 3072,
            shmem_kb: 2048,
            pss_kb: 5000,
        };
        assert_eq!(MemoryUsage::parse(STATUS, SMAPS_ROLLUP).unwrap(), full);
        assert_eq!(MemoryUsage::parse_status(STATUS, 5000).unwrap(), full);
        assert!(MemoryUsage::parse_status(ZOMBIE_STATUS, 5000).is_err());
    }

    #[test]
    fn a_large_team_has_its_pss_read_in_turns() {
        assert_eq!(pss_every(0), 1);
        assert_eq!(pss_every(16), 1);
        assert_eq!(pss_every(17), 2);
        assert_eq!(pss_every(257), 17);
        assert!((0..10).all(|round| (0..10).all(|i| pss_due(round, i, 10))));
        for round in 0..40 {
            let read = (0..257).filter(|&i| pss_due(round, i, 257)).count() as u64;
            assert!(read <= PSS_PER_ROUND, "round {round} reads {read}");
        }
        let turns: Vec<u64> = (0..40).filter(|&round| pss_due(round, 5, 257)).collect();
        assert_eq!(turns, [12, 29]);
    }

    #[test]
    fn a_key_is_matched_whole() {
        // `Pss_Anon:` must not be read as `Pss:`, nor `VmRSS` found inside another key.
        assert_eq!(kb_field("Pss_Anon:  7 kB\nPss:  9 kB\n", "Pss"), Some(9));
        assert_eq!(kb_field("XVmRSS:  7 kB\n", "VmRSS"), None);
        assert_eq!(kb_field("VmRSS:  many kB\n", "VmRSS"), None);
        assert_eq!(kb_field("VmRSS:  7 pages\n", "VmRSS"), None);
    }

    #[test]
    fn a_zombie_or_an_old_kernel_is_an_error_naming_the_line() {
        let e = MemoryUsage::parse(ZOMBIE_STATUS, SMAPS_ROLLUP).unwrap_err();
        assert_eq!(
            e.to_string(),
            "/proc/<pid>/status has no `VmRSS` line (an exited process, or an old kernel)"
        );
        let e = MemoryUsage::parse(STATUS, "Rss: 1 kB\n").unwrap_err();
        assert!(matches!(e, MemoryError::MissingField { key: "Pss", .. }));
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn this_process_reads() {
        let own = MemoryUsage::read(std::process::id()).unwrap();
        assert!(own.rss_kb > 0 && own.anon_kb > 0, "{own:?}");
        let kept = MemoryUsage::read_keeping_pss(std::process::id(), 7).unwrap();
        assert_eq!(kept.pss_kb, 7);
        assert!(kept.rss_kb > 0 && kept.anon_kb > 0, "{kept:?}");
        assert!(own.anon_kb + own.shmem_kb <= own.rss_kb, "{own:?}");
        assert!(own.pss_kb <= own.rss_kb, "{own:?}");
        let peak = own_peak_rss_kb().unwrap();
        assert!(peak >= own.rss_kb, "the peak {peak} kB is below {own:?}");
        assert!(matches!(
            MemoryUsage::read(u32::MAX),
            Err(MemoryError::Read { .. })
        ));
    }
}
