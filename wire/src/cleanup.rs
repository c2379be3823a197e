//! Removing what a run leaves behind in `/dev/shm`.
//!
//! A process that exits normally removes its own ports; one that is killed leaves its node
//! and port files. iceoryx2 removes a dead node's resources when asked
//! ([`DeadNodeView::blocking_remove_stale_resources`]); whatever is left after that (a
//! service whose last user died mid-creation, for instance, or the empty directories of a
//! domain) carries the run's file prefix, or lies in a directory that does, so it is removed
//! by name. A run with live nodes is never touched.

use super::error::{WireError, iceoryx};
use super::service::{Ipc, ROOT_DIR_SUFFIX, RunName, SHM_DIR};
use iceoryx2::node::{Node, NodeState, NodeView};
use iceoryx2::prelude::{CallbackProgression, SemanticString};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// How long to wait for another process already cleaning up a dead node.
const CLEANUP_WAIT: Duration = Duration::from_secs(1);

/// What [`cleanup_run`] removed.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CleanupReport {
    /// Dead nodes whose resources iceoryx2 removed.
    pub dead_nodes: usize,
    /// Dead nodes iceoryx2 could not clean (their files are removed by name instead).
    pub failed_nodes: usize,
    /// Files and directories removed by name.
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
    let others_prefix = format!("{}h", run.file_prefix());
    let others = std::fs::read_dir(SHM_DIR)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name();
            let rest = name.to_str()?.strip_prefix(&others_prefix)?;
            rest.strip_suffix(ROOT_DIR_SUFFIX)?
                .strip_suffix('.')?
                .parse()
                .ok()
        })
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
    // Deepest first: a directory's contents before the directory.
    for path in leftover_files(run)?.into_iter().rev() {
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
    // Host 0's prefix is also the start of the other hosts' (`tt.<run>-<hash>.h1.`); its own files
    // continue with a hex hash or the doorbells' name, never with `h` (a new file of a
    // domain must not either).
    let ours = |name: &str| {
        name.strip_prefix(&prefix)
            .is_some_and(|rest| run.host() > 0 || !rest.starts_with('h'))
    };
    let mut removed = Vec::new();
    for path in leftover_files(run)?.into_iter().rev() {
        let name = path
            .strip_prefix(SHM_DIR)
            .ok()
            .and_then(|p| p.components().next())
            .and_then(|c| c.as_os_str().to_str())
            .unwrap_or_default();
        if ours(name) && remove_leftover(&path).unwrap_or(false) {
            removed.push(path);
        }
    }
    Ok(removed)
}

/// Removes a file or an emptied directory a run left; whether it did. The radio doorbells
/// are removed only while no live robot maps them ([`crate::doorbells`]); a file that is gone
/// is not an error.
fn remove_leftover(path: &Path) -> std::io::Result<bool> {
    if path.is_dir() {
        return match std::fs::remove_dir(path) {
            Ok(()) => Ok(true),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
            Err(e) => Err(e),
        };
    }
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

/// Everything of `run` in `/dev/shm`, parents before their contents: the files named with the
/// run's prefix, and the iceoryx2 root directory of each of its host domains with all it
/// holds. A directory that cannot be read is an error, never an empty list: "nothing left"
/// must mean that nothing was found.
pub fn leftover_files(run: &RunName) -> Result<Vec<PathBuf>, WireError> {
    let mut found = Vec::new();
    collect_prefixed(Path::new(SHM_DIR), &run.file_prefix(), &mut found)?;
    found.sort();
    found.dedup();
    Ok(found)
}

/// Adds the entries of `dir` named with `prefix` to `found`, and everything inside those
/// that are directories.
fn collect_prefixed(dir: &Path, prefix: &str, found: &mut Vec<PathBuf>) -> Result<(), WireError> {
    each_entry(dir, false, |path, is_dir| {
        let ours = path
            .file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with(prefix));
        if !ours {
            return Ok(());
        }
        found.push(path.to_path_buf());
        if is_dir {
            collect_all(path, found)?;
        }
        Ok(())
    })
}

/// Adds everything under `dir` to `found`.
fn collect_all(dir: &Path, found: &mut Vec<PathBuf>) -> Result<(), WireError> {
    each_entry(dir, true, |path, is_dir| {
        found.push(path.to_path_buf());
        if is_dir {
            collect_all(path, found)?;
        }
        Ok(())
    })
}

/// Calls `each` with the path of every entry of `dir` and whether it is a directory. An
/// entry that vanishes while it is read (another process cleaning up) is skipped, and so is
/// `dir` itself if it `may_vanish`; one that cannot be read fails.
fn each_entry(
    dir: &Path,
    may_vanish: bool,
    mut each: impl FnMut(&Path, bool) -> Result<(), WireError>,
) -> Result<(), WireError> {
    let unreadable = |source: std::io::Error| WireError::Unreadable {
        path: dir.to_path_buf(),
        source,
    };
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if may_vanish && e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(unreadable(e)),
    };
    for entry in entries {
        let entry = match entry {
            Ok(entry) => entry,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(unreadable(e)),
        };
        match entry.file_type() {
            Ok(kind) => each(&entry.path(), kind.is_dir())?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(unreadable(e)),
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
    }

    #[test]
    fn a_run_owns_its_prefixed_entries_and_all_inside_its_directories() {
        let dir = std::env::temp_dir().join(format!("tt-collect-{}", std::process::id()));
        let root = dir.join("tt.x.iceoryx2");
        std::fs::create_dir_all(root.join("nodes").join("17")).unwrap();
        std::fs::create_dir_all(dir.join("shared")).unwrap();
        std::fs::write(root.join("nodes").join("17").join("node"), b"").unwrap();
        std::fs::write(dir.join("tt.x.data"), b"").unwrap();
        std::fs::write(dir.join("tt.y.data"), b"").unwrap();
        std::fs::write(dir.join("shared").join("tt.x.elsewhere"), b"").unwrap();
        let mut found = Vec::new();
        collect_prefixed(&dir, "tt.x.", &mut found).unwrap();
        found.sort();
        std::fs::remove_dir_all(&dir).unwrap();
        let nodes = root.join("nodes");
        let want = [
            dir.join("tt.x.data"),
            root.clone(),
            nodes.clone(),
            nodes.join("17"),
            nodes.join("17").join("node"),
        ];
        assert_eq!(found, want);
    }
}
