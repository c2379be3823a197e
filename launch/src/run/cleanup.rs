//! Removing a run's iceoryx2 resources: once before the run (leftovers of a crashed run of
//! the same name would confuse the new one) and always after it, whatever way it ended.

use std::sync::{Mutex, Once};
use wire::{RunName, WireError, cleanup_run, leftover_files};

/// Removes the run's iceoryx2 nodes and files; the one place the launcher does.
pub fn remove_run_resources(run: &RunName) -> Result<(), WireError> {
    let report = cleanup_run(run)?;
    if report.dead_nodes + report.failed_nodes + report.files.len() > 0 {
        tracing::info!(
            run = %run,
            dead_nodes = report.dead_nodes,
            failed_nodes = report.failed_nodes,
            files = report.files.len(),
            "removed the run's iceoryx2 resources"
        );
    }
    let left = leftover_files(run)?;
    if !left.is_empty() {
        tracing::warn!(run = %run, "iceoryx2 files left after cleanup: {left:?}");
    }
    Ok(())
}

/// Cleans the run when dropped, so an early return still cleans, and on a panic: release
/// builds abort on panic (no unwinding, so no `Drop`), so a panic hook cleans the run before
/// the process ends (the children, told by their parent-death signal, then stop too).
pub struct CleanupOnDrop(RunName);

/// The run the panic hook cleans: the one a [`CleanupOnDrop`] guards now.
static GUARDED: Mutex<Option<RunName>> = Mutex::new(None);

impl CleanupOnDrop {
    pub fn new(run: RunName) -> CleanupOnDrop {
        static HOOK: Once = Once::new();
        HOOK.call_once(|| {
            let report = std::panic::take_hook();
            std::panic::set_hook(Box::new(move |info| {
                report(info);
                let guarded = GUARDED.try_lock().ok().and_then(|run| run.clone());
                if let Some(run) = guarded {
                    let _ = remove_run_resources(&run);
                }
            }));
        });
        *GUARDED.lock().unwrap_or_else(|e| e.into_inner()) = Some(run.clone());
        CleanupOnDrop(run)
    }
}

impl Drop for CleanupOnDrop {
    fn drop(&mut self) {
        *GUARDED.lock().unwrap_or_else(|e| e.into_inner()) = None;
        if let Err(e) = remove_run_resources(&self.0) {
            tracing::error!(run = %self.0, "could not remove the run's iceoryx2 resources: {e}");
        }
    }
}
