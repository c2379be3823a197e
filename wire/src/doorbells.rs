//! The radio's doorbells: a word per robot of a host domain, in one shared file, that says
//! whether the robot may be asleep on its radio wake-ups ([`crate::RadioWakes`]).
//!
//! A robot arms its doorbell before it looks at its inboxes; a sender, once its message is
//! in the inbox, rings the robot only if it is the first to find the doorbell armed. Each
//! side orders its store before its load with a SeqCst fence (a store-load pair, as in
//! Dekker's algorithm), so a message the robot's look missed always rings.
//!
//! The file (`/dev/shm/<domain prefix>radio-doorbells`) is created by the first robot of
//! the domain and removed by the last to let go of it. Every process that maps it holds a
//! shared `flock` on it, and the file is unlinked only under an exclusive one
//! ([`remove_if_unused`], for the last robot and for a run's cleanup alike): a robot that
//! starts while the last one leaves never maps a file that is then unlinked, which would
//! leave it armed where no neighbour looks.

use crate::cleanup::remove_present;
use crate::error::{WireError, os};
use crate::payload::MAX_ROBOTS;
use crate::service::RunName;
use crate::service::SHM_DIR;
use memmap2::{MmapOptions, MmapRaw};
use std::fs::{File, OpenOptions};
use std::io::ErrorKind;
use std::os::fd::AsRawFd;
use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering, fence};
use tracking::RobotId;

/// The doorbell file's name after its domain's file prefix.
pub(crate) const FILE_NAME: &str = "radio-doorbells";

/// A robot's doorbell, on a cache line of its own: neighbours on other cores write it.
#[repr(C, align(64))]
struct Doorbell {
    armed: AtomicU32,
}

const LEN: usize = MAX_ROBOTS * std::mem::size_of::<Doorbell>();

/// Where `run`'s host domain keeps its doorbells.
fn path(run: &RunName) -> PathBuf {
    PathBuf::from(format!("{SHM_DIR}/{}{FILE_NAME}", run.host_file_prefix()))
}

/// A host domain's doorbells, mapped once per process whatever its links.
pub(crate) struct Doorbells {
    map: MmapRaw,
    /// Holds the shared lock while the file is mapped.
    file: File,
    path: PathBuf,
}

impl Doorbells {
    /// Maps the doorbells of `run`'s host domain, creating the file if it does not exist.
    pub(crate) fn open(run: &RunName) -> Result<Arc<Doorbells>, WireError> {
        let path = path(run);
        let failed = |doing: &str| os(format!("{doing} the radio doorbells `{}`", path.display()));
        let file = loop {
            let file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .mode(0o600)
                .open(&path)
                .map_err(failed("open"))?;
            lock(&file, libc::LOCK_SH).map_err(failed("lock"))?;
            // A file unlinked between the open and the lock is no longer the domain's.
            if is_at(&file, &path).map_err(failed("look at"))? {
                break file;
            }
        };
        // Every robot asks for the same length, so none maps a file shorter than it reads;
        // the pages are allocated now, so a full /dev/shm is an error here, not a SIGBUS.
        // SAFETY: a valid descriptor, a range within `off_t`.
        match unsafe { libc::posix_fallocate(file.as_raw_fd(), 0, LEN as libc::off_t) } {
            0 => {}
            errno => Err(failed("allocate")(std::io::Error::from_raw_os_error(errno)))?,
        }
        let map = MmapOptions::new()
            .len(LEN)
            .map_raw(&file)
            .map_err(failed("map"))?;
        Ok(Arc::new(Doorbells { map, file, path }))
    }

    /// `robot`'s doorbell; none for an id past the file (such a robot is always rung).
    fn of(&self, robot: RobotId) -> Option<&Doorbell> {
        let index = usize::try_from(robot).ok().filter(|&i| i < MAX_ROBOTS)?;
        // SAFETY: the mapping is page-aligned and `LEN` long, so it holds `MAX_ROBOTS`
        // doorbells; any bit pattern is a valid `AtomicU32`, and other processes touch the
        // file only through atomics. It lives as long as `self`.
        Some(unsafe { &*self.map.as_ptr().cast::<Doorbell>().add(index) })
    }

    /// Arms `robot`'s doorbell; call it before looking at the robot's inboxes, or after a
    /// ring that failed, so that the next message rings.
    pub(crate) fn arm(&self, robot: RobotId) {
        if let Some(bell) = self.of(robot) {
            bell.armed.store(1, Ordering::SeqCst);
        }
        // Orders the store before the inboxes' loads.
        fence(Ordering::SeqCst);
    }

    /// Whether the sender of a message now in `robot`'s inbox is to ring it: true for the
    /// first sender since the robot armed, and for a robot without a doorbell.
    pub(crate) fn answer(&self, robot: RobotId) -> bool {
        // Orders the message's stores before the doorbell's load.
        fence(Ordering::SeqCst);
        self.of(robot)
            .is_none_or(|bell| bell.armed.swap(0, Ordering::SeqCst) == 1)
    }
}

impl Drop for Doorbells {
    fn drop(&mut self) {
        // This process's own shared lock would refuse the exclusive one; a robot of the
        // domain that still maps the file keeps its own.
        let _ = lock(&self.file, libc::LOCK_UN);
        if let Err(e) = remove_if_unused(&self.path) {
            tracing::warn!(path = %self.path.display(), "radio doorbells left: {e}");
        }
    }
}

/// Removes the doorbell file at `path` unless a live process maps it; whether it did. A
/// file that is gone is not an error.
pub(crate) fn remove_if_unused(path: &Path) -> std::io::Result<bool> {
    let file = match File::open(path) {
        Ok(file) => file,
        Err(e) if e.kind() == ErrorKind::NotFound => return Ok(false),
        Err(e) => return Err(e),
    };
    match lock(&file, libc::LOCK_EX | libc::LOCK_NB) {
        Ok(()) => {}
        Err(e) if e.kind() == ErrorKind::WouldBlock => return Ok(false),
        Err(e) => return Err(e),
    }
    // Under the exclusive lock no one else can unlink this file, and no other can take
    // its name while it has it.
    if !is_at(&file, path)? {
        return Ok(false);
    }
    remove_present(path)
}

/// Takes (or, with `LOCK_UN`, releases) a `flock` on `file`, waiting through signals.
fn lock(file: &File, operation: libc::c_int) -> std::io::Result<()> {
    loop {
        // SAFETY: a valid descriptor for the call.
        if unsafe { libc::flock(file.as_raw_fd(), operation) } == 0 {
            return Ok(());
        }
        let e = std::io::Error::last_os_error();
        if e.kind() != ErrorKind::Interrupted {
            return Err(e);
        }
    }
}

/// Whether `path` still names the open `file`.
fn is_at(file: &File, path: &Path) -> std::io::Result<bool> {
    let open = file.metadata()?;
    match std::fs::metadata(path) {
        Ok(named) => Ok(named.dev() == open.dev() && named.ino() == open.ino()),
        Err(e) if e.kind() == ErrorKind::NotFound => Ok(false),
        Err(e) => Err(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(test: &str) -> RunName {
        RunName::new(&format!("doorbells{test}{}", std::process::id())).expect("a run name")
    }

    #[test]
    fn the_last_process_to_let_go_removes_the_file() {
        let run = run("last");
        let (first, second) = (
            Doorbells::open(&run).expect("open"),
            Doorbells::open(&run).expect("open again"),
        );
        second.arm(4);
        assert!(first.answer(4), "one file: the other mapping sees the arm");
        drop(first);
        assert!(path(&run).exists(), "still mapped by the second");
        drop(second);
        assert!(!path(&run).exists(), "removed by the last");
    }

    #[test]
    fn cleanup_leaves_a_mapped_file_and_removes_a_left_one() {
        let run = run("cleanup");
        let bells = Doorbells::open(&run).expect("open");
        assert!(!remove_if_unused(&path(&run)).expect("a look"), "in use");
        assert!(path(&run).exists());
        drop(bells);
        // What a killed robot leaves: the file, and no lock on it.
        std::fs::write(path(&run), vec![0u8; LEN]).expect("a left file");
        assert!(
            remove_if_unused(&path(&run)).expect("a look"),
            "left: removed"
        );
        assert!(!path(&run).exists());
    }

    #[test]
    fn a_robot_that_opens_after_the_file_went_gets_a_new_one_that_others_share() {
        let run = run("again");
        drop(Doorbells::open(&run).expect("open"));
        let (one, two) = (
            Doorbells::open(&run).expect("open after removal"),
            Doorbells::open(&run).expect("open"),
        );
        one.arm(0);
        assert!(two.answer(0), "the new file is shared");
        assert!(!two.answer(0), "and answered once");
    }
}
