//! One launcher per run name: a second launch of a running run would share (and then
//! remove) the first one's shared memory.
//!
//! The lock is an advisory `flock` on `<tmp>/tracking-launch/<run>.lock`, so it is released
//! by the kernel whatever way the launcher dies. The file is removed while still locked; a
//! launcher that locked a file just removed by another sees that the path no longer names
//! its file, and tries again.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// A held run lock; released (and its file removed) on drop.
#[derive(Debug)]
pub struct RunLock {
    file: File,
    path: PathBuf,
}

/// Why a run could not be locked.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    #[error(
        "run `{run}` is already running (launcher pid {holder}, lock {path}); wait for it, stop it, or choose another --run"
    )]
    Held {
        run: String,
        holder: String,
        path: PathBuf,
    },
    #[error("cannot lock run `{run}` at {path}: {source}")]
    Io {
        run: String,
        path: PathBuf,
        source: std::io::Error,
    },
}

/// The folder of run locks.
pub fn lock_dir() -> PathBuf {
    std::env::temp_dir().join("tracking-launch")
}

impl RunLock {
    /// Locks `run` under [`lock_dir`], or says who holds it.
    pub fn acquire(run: &str) -> Result<RunLock, LockError> {
        RunLock::acquire_in(&lock_dir(), run)
    }

    /// Locks `run` under `dir`.
    pub fn acquire_in(dir: &Path, run: &str) -> Result<RunLock, LockError> {
        let path = dir.join(format!("{run}.lock"));
        let io = |source| LockError::Io {
            run: run.to_owned(),
            path: path.clone(),
            source,
        };
        std::fs::create_dir_all(dir).map_err(io)?;
        loop {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(io)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    let mut holder = String::new();
                    let _ = file.read_to_string(&mut holder);
                    let holder = holder.trim();
                    return Err(LockError::Held {
                        run: run.to_owned(),
                        holder: if holder.is_empty() { "unknown" } else { holder }.to_owned(),
                        path,
                    });
                }
                Err(TryLockError::Error(e)) => return Err(io(e)),
            }
            let same = match (std::fs::metadata(&path), file.metadata()) {
                (Ok(on_disk), Ok(ours)) => {
                    on_disk.ino() == ours.ino() && on_disk.dev() == ours.dev()
                }
                _ => false,
            };
            if !same {
                continue;
            }
            file.set_len(0).map_err(io)?;
            file.rewind().map_err(io)?;
            writeln!(file, "{}", std::process::id()).map_err(io)?;
            return Ok(RunLock { file, path });
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_lock_of_a_run_is_refused_and_names_the_holder() {
        let dir = tempfile::tempdir().unwrap();
        let first = RunLock::acquire_in(dir.path(), "demo").unwrap();
        let e = RunLock::acquire_in(dir.path(), "demo").unwrap_err();
        let message = e.to_string();
        assert!(
            message.starts_with("run `demo` is already running"),
            "{message}"
        );
        assert!(
            message.contains(&format!("pid {}", std::process::id())),
            "{message}"
        );
        drop(first);
        assert!(!dir.path().join("demo.lock").exists());
        RunLock::acquire_in(dir.path(), "demo").unwrap();
    }

    #[test]
    fn other_runs_are_independent() {
        let dir = tempfile::tempdir().unwrap();
        let _a = RunLock::acquire_in(dir.path(), "a").unwrap();
        let _b = RunLock::acquire_in(dir.path(), "b").unwrap();
    }
}
