//! Removing what a run leaves behind in `/dev/shm` and the iceoryx2 root directory.
//!
//! A process that exits normally removes its own ports; one that is killed leaves its node
//! and port files. iceoryx2 removes a dead node's resources when asked
//! ([`DeadNodeView::blocking_remove_stale_resources`]); whatever is left after that (a
//! service whose last user died mid-creation, for instance) carries the run's file prefix,
//! so it is removed by name. A run with live nodes is never touched.

use super::error::{WireError, iceoryx};
use super::service::{Ipc, RunName};
use iceoryx2::node::{Node, NodeState, NodeView};
use iceoryx2::prelude::{CallbackProgression, SemanticString};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Where POSIX shared memory lives on Linux.
pub(crate) const SHM_DIR: &str = "/dev/shm";
/// How long to wait for another process already cleaning up a dead node.
const CLEANUP_WAIT: Duration = Duration::from_secs(1);

/// What [`cleanup_run`] removed.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CleanupReport {
    /// Dead nodes whose resources iceoryx2 removed.
    pub dead_nodes: usize,
    /// Dead nodes iceoryx2 could not clean (their files are removed by name instead).
    pub failed_nodes: usize,
    /// Files removed by name.
    pub files: Vec<PathBuf>,
}

/// The names of the live nodes (`world-sim`, `robot-3`, ...) in `run`'s host domain.
pub fn live_nodes(run: &RunName) -> Result<Vec<String>, WireError> {
    let config = run.config()?;
    let mut alive = Vec::new();
    list_nodes(&config, |state| {
        if let NodeState::Alive(view) = state {
            alive.push(
                view.details()
                    .as_ref()
                    .map_or_else(String::new, |d| d.name().as_str().to_owned()),
            );
        }
    })?;
    Ok(alive)
}

/// The names of the services in `run`'s host domain (`tt/<run>/robot/3/gnn`, ...).
pub fn services(run: &RunName) -> Result<Vec<String>, WireError> {
    use iceoryx2::service::Service as _;
    let config = run.config()?;
    let service_dir = run.root_dir() + "services";
    if !Path::new(&service_dir).exists() {
        return Ok(Vec::new());
    }
    let mut names = Vec::new();
    Ipc::list(&config, |service| {
        names.push(service.static_details.name().as_str().to_owned());
        CallbackProgression::Continue
    })
    .map_err(|e| iceoryx("list the run's services", e))?;
    names.sort();
    Ok(names)
}

/// Whether any process of `run` is alive on any host of this machine: a second run of that
/// name must not start.
pub fn run_is_active(run: &RunName) -> Result<bool, WireError> {
    for host in hosts(run) {
        if !live_nodes(&host)?.is_empty() {
            return Ok(true);
        }
    }
    Ok(false)
}

/// `run` in every host domain this machine has a root directory for (host 0 always).
fn hosts(run: &RunName) -> Vec<RunName> {
    let others = std::fs::read_dir(run.on_host(0).root_dir())
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.strip_prefix("host-")?.parse().ok())
        .filter(|&h: &u32| h > 0);
    std::iter::once(0)
        .chain(others)
        .map(|h| run.on_host(h))
        .collect()
}

/// Removes every iceoryx2 resource of `run` on every host of this machine: first the dead
/// nodes through iceoryx2, then any file left with the run's prefix. Refuses while a node of
/// the run is alive.
pub fn cleanup_run(run: &RunName) -> Result<CleanupReport, WireError> {
    let mut report = CleanupReport::default();
    let mut alive = 0;
    for host in hosts(run) {
        alive += remove_dead_nodes(&host, &mut report)?;
    }
    if alive > 0 {
        return Err(WireError::RunActive {
            run: run.to_string(),
            alive,
        });
    }
    for path in leftover_files(run)? {
        match remove_leftover(&path) {
            Ok(true) => report.files.push(path),
            Ok(false) => {}
            Err(source) => return Err(WireError::Io { path, source }),
        }
    }
    Ok(report)
}

/// Removes what `run`'s host domain leaves in `/dev/shm` once none of its processes lives
/// (iceoryx2 keeps a management segment per domain after its last node has gone). Each
/// process of a run started without the launcher calls it as it exits; while another node
/// of the domain is alive it does nothing. Returns the files removed.
pub fn tidy_domain(run: &RunName) -> Result<Vec<PathBuf>, WireError> {
    if remove_dead_nodes(run, &mut CleanupReport::default())? > 0 {
        return Ok(Vec::new());
    }
    let prefix = run.host_file_prefix();
    // Host 0's prefix is also the start of the other hosts' (`tt.<run>.h1.`); its own files
    // continue with a hex hash or the doorbells' name, never with `h` (a new file of a
    // domain must not either).
    let ours = |name: &str| {
        name.strip_prefix(&prefix)
            .is_some_and(|rest| run.host() > 0 || !rest.starts_with('h'))
    };
    let mut removed = Vec::new();
    for path in leftover_files(run)? {
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default();
        if ours(name) && remove_leftover(&path).unwrap_or(false) {
            removed.push(path);
        }
    }
    Ok(removed)
}

/// Removes a file a run left; whether it did. The radio doorbells are removed only while no
/// live robot maps them ([`crate::doorbells`]); a file that is gone is not an error.
fn remove_leftover(path: &Path) -> std::io::Result<bool> {
    let is_doorbells = path
        .file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.ends_with(crate::doorbells::FILE_NAME));
    if is_doorbells {
        return crate::doorbells::remove_if_unused(path);
    }
    remove_present(path)
}

/// Removes the file at `path`; whether it was there to remove.
pub(crate) fn remove_present(path: &Path) -> std::io::Result<bool> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(e),
    }
}

/// Every file in `/dev/shm` and under the iceoryx2 root (every host's) whose name has the
/// run's prefix. A directory that cannot be read is an error, never an empty list: "nothing
/// left" must mean that nothing was found. An iceoryx2 root that does not exist (no run has
/// created it yet) holds nothing.
pub fn leftover_files(run: &RunName) -> Result<Vec<PathBuf>, WireError> {
    let prefix = run.file_prefix();
    let root = run.on_host(0).root_dir();
    let mut found = Vec::new();
    collect_prefixed(Path::new(SHM_DIR), &prefix, &mut found)?;
    match collect_prefixed(Path::new(&root), &prefix, &mut found) {
        Err(WireError::Unreadable { source, .. })
            if source.kind() == std::io::ErrorKind::NotFound => {}
        other => other?,
    }
    found.sort();
    found.dedup();
    Ok(found)
}

/// Adds the files under `dir` named with `prefix` to `found`. A directory that vanishes
/// while it is read (another run cleaning up) is skipped; one that cannot be read fails.
fn collect_prefixed(dir: &Path, prefix: &str, found: &mut Vec<PathBuf>) -> Result<(), WireError> {
    let unreadable = |source: std::io::Error| WireError::Unreadable {
        path: dir.to_path_buf(),
        source,
    };
    for entry in std::fs::read_dir(dir).map_err(unreadable)? {
        let entry = match entry {
            Ok(entry) => entry,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(unreadable(e)),
        };
        let path = entry.path();
        let kind = match entry.file_type() {
            Ok(kind) => kind,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(unreadable(e)),
        };
        if kind.is_dir() {
            match collect_prefixed(&path, prefix, found) {
                Err(WireError::Unreadable { source, .. })
                    if source.kind() == std::io::ErrorKind::NotFound => {}
                other => other?,
            }
        } else if entry.file_name().to_string_lossy().starts_with(prefix) {
            found.push(path);
        }
    }
    Ok(())
}

/// Removes the resources of `domain`'s dead nodes (a robot's dead predecessor's ports, which
/// hold slots of its services) while the run goes on; returns how many were removed.
pub fn remove_dead_nodes_of(domain: &RunName) -> Result<usize, WireError> {
    let mut report = CleanupReport::default();
    remove_dead_nodes(domain, &mut report)?;
    Ok(report.dead_nodes)
}

/// Removes the resources of `domain`'s dead nodes through iceoryx2 (counted in `report`);
/// returns how many of its nodes are alive.
fn remove_dead_nodes(domain: &RunName, report: &mut CleanupReport) -> Result<usize, WireError> {
    let mut alive = 0;
    list_nodes(&domain.config()?, |state| match state {
        NodeState::Alive(_) => alive += 1,
        NodeState::Dead(view) => match view.blocking_remove_stale_resources(CLEANUP_WAIT) {
            Ok(()) => report.dead_nodes += 1,
            Err(e) => {
                tracing::warn!(run = %domain, "iceoryx2 could not clean a dead node: {e:?}");
                report.failed_nodes += 1;
            }
        },
        NodeState::Inaccessible(_) | NodeState::Undefined(_) => report.failed_nodes += 1,
    })?;
    Ok(alive)
}

/// Calls `each` with the state of every node of `config`; a missing node directory means
/// no nodes.
fn list_nodes(
    config: &iceoryx2::config::Config,
    mut each: impl FnMut(NodeState<Ipc>),
) -> Result<(), WireError> {
    let node_dir = String::from_utf8_lossy(config.global.node_dir().as_bytes()).into_owned();
    if !Path::new(&node_dir).exists() {
        return Ok(());
    }
    Node::<Ipc>::list(config, |state| {
        each(state);
        CallbackProgression::Continue
    })
    .map_err(|e| iceoryx("list the run's nodes", e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_directory_that_cannot_be_read_is_an_error_not_an_empty_list() {
        let mut found = Vec::new();
        let missing = Path::new("/nonexistent/tt-shm");
        let e = collect_prefixed(missing, "tt.x.", &mut found).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/tt-shm"), "{e}");
        let dir = std::env::temp_dir().join(format!("tt-collect-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::write(dir.join("sub").join("tt.x.file"), b"").unwrap();
        std::fs::write(dir.join("tt.y.file"), b"").unwrap();
        collect_prefixed(&dir, "tt.x.", &mut found).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(found, [dir.join("sub").join("tt.x.file")]);
    }
}
