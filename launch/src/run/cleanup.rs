//! Removing a run's iceoryx2 resources: once before the run (leftovers of a crashed run of
//! the same name would confuse the new one) and always after it, whatever way it ended.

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

/// Cleans the run when dropped, so an early return or a panic still cleans.
pub struct CleanupOnDrop(pub RunName);

impl Drop for CleanupOnDrop {
    fn drop(&mut self) {
        if let Err(e) = remove_run_resources(&self.0) {
            tracing::error!(run = %self.0, "could not remove the run's iceoryx2 resources: {e}");
        }
    }
}
