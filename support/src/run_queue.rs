//! How long a thread has waited for a CPU: the part of a latency that is this host's load,
//! not the work.

use std::fs::File;
use std::os::unix::fs::FileExt;
use std::time::Duration;

/// The calling thread's run-queue time, as Linux counts it (`/proc/thread-self/schedstat`:
/// time on a CPU, time runnable but waiting for one, timeslices). The file is opened once and
/// re-read in place, a microsecond or two a look.
pub struct RunQueueClock {
    file: File,
    buffer: [u8; 96],
}

impl RunQueueClock {
    /// The clock of the calling thread; `None` where the kernel does not keep it (no
    /// `/proc`, schedstats compiled out).
    pub fn of_this_thread() -> Option<RunQueueClock> {
        let mut clock = RunQueueClock {
            file: File::open("/proc/thread-self/schedstat").ok()?,
            buffer: [0; 96],
        };
        clock.waited().map(|_| clock)
    }

    /// The thread's total time runnable but not running, so far.
    pub fn waited(&mut self) -> Option<Duration> {
        let read = self.file.read_at(&mut self.buffer, 0).ok()?;
        let text = std::str::from_utf8(&self.buffer[..read]).ok()?;
        let ns = text.split_ascii_whitespace().nth(1)?.parse().ok()?;
        Some(Duration::from_nanos(ns))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_thread_that_yields_to_a_busy_one_waits() {
        let Some(mut clock) = RunQueueClock::of_this_thread() else {
            // CI runs on Linux with schedstats: there, a missing clock is a failure.
            assert!(
                std::env::var_os("CI").is_none(),
                "no /proc/thread-self/schedstat"
            );
            eprintln!("no /proc/thread-self/schedstat here: nothing to check");
            return;
        };
        let before = clock.waited().unwrap();
        // Twice as many spinning threads as cores: a thread that yields its CPU waits for
        // it to come back. Re-reading the open file gives fresh values.
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let spinners: Vec<_> = (0..2 * crate::cores())
            .map(|_| {
                let stop = std::sync::Arc::clone(&stop);
                std::thread::spawn(move || {
                    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                        std::hint::spin_loop();
                    }
                })
            })
            .collect();
        let until = std::time::Instant::now() + Duration::from_millis(100);
        while std::time::Instant::now() < until {
            std::thread::yield_now();
        }
        stop.store(true, std::sync::atomic::Ordering::Relaxed);
        spinners.into_iter().for_each(|s| s.join().unwrap());
        assert!(clock.waited().unwrap() > before);
    }
}
