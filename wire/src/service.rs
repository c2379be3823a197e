//! Service naming, isolation and limits: every process of a run opens its services here.
//!
//! A run is isolated twice: every service is named `tt/<run>/...`, and every node uses an
//! iceoryx2 config whose `global.prefix` is the run's file prefix
//! ([`RunName::file_prefix`], `tt.<run>-<hash>.`), so the files of two runs never share a
//! name and one run's cleanup never touches another's.
//!
//! A run can span hosts ([`RunName::on_host`]): each host is its own iceoryx2 domain, with
//! its own root directory and prefix, and the hosts are joined by zenoh (`crate::zenoh`).
//! Host 0 is world-sim's and keeps the single-host names. A domain's iceoryx2 root directory
//! carries its file prefix too ([`RunName::root_dir`]), so that everything a run creates is
//! found, and removed, by name. The topics and event services themselves, and their limits,
//! are in `crate::topic`.

use super::payload::MAX_ROBOTS;
use crate::error::{MAX_RUN_NAME, WireError, iceoryx};
pub use crate::ipc::Ipc;
use iceoryx2::config::Config;
use iceoryx2::node::{Node, NodeBuilder};
use iceoryx2::prelude::{FileName, NodeName, Path, SemanticString, ServiceName};
use iceoryx2::service::port_factory::publish_subscribe;
use std::fmt::{self, Debug};
use tracking::RobotId;

/// An opened publish-subscribe service carrying `T`.
pub type PubSub<T> = publish_subscribe::PortFactory<Ipc, T, ()>;

/// Where POSIX shared memory lives on Linux; every run keeps its iceoryx2 node and service
/// files here too, on a memory file system.
pub(crate) const SHM_DIR: &str = "/dev/shm";
/// How a domain's iceoryx2 root directory ends, after the domain's file prefix.
pub(crate) const ROOT_DIR_SUFFIX: &str = "iox2";

/// Sets iceoryx2's console log to errors only, unless `IOX2_LOG_LEVEL` says otherwise: the
/// run's config is defined in code ([`RunName::config`]), yet iceoryx2 warns of a missing
/// config file. Every binary calls this at start.
pub fn quiet_iceoryx_log() {
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
}

/// The name of world-sim's node in every run: robots watch it to know the world is alive.
pub const SIM_NODE: &str = "world-sim";
/// The name of a coordinator's node while it pushes weights into a run.
pub const COORDINATOR_NODE: &str = "coordinator";
/// The node of a launcher recording the actions of a team without world-sim.
pub const RECORDER_NODE: &str = "recorder";

/// The name of robot `id`'s node.
pub fn robot_node_name(id: RobotId) -> String {
    format!("robot-{id}")
}

/// Nodes a service admits: every robot, world-sim, the launcher, a coordinator, respawns.
pub(crate) const MAX_NODES: usize = MAX_ROBOTS + 8;
/// How much of a run's name its file prefix shows: an event's Unix socket, at
/// `<root dir>/<prefix><listener id, up to 39 digits>.event`, must fit the 107 bytes of a
/// socket path, and the prefix is in that path twice.
const PREFIX_NAME_CHARS: usize = 8;

/// A validated run name and the host whose iceoryx2 domain a process uses, and everything
/// derived from them.
#[derive(Clone, PartialEq, Eq, Hash)]
pub struct RunName {
    name: String,
    host: u32,
}

impl RunName {
    pub fn new(name: &str) -> Result<RunName, WireError> {
        let ok = !name.is_empty()
            && name.len() <= MAX_RUN_NAME
            && name
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
        if ok {
            Ok(RunName {
                name: name.to_owned(),
                host: 0,
            })
        } else {
            Err(WireError::BadRunName(name.to_owned()))
        }
    }

    pub fn as_str(&self) -> &str {
        &self.name
    }

    /// The same run in host `host`'s iceoryx2 domain: its own root directory
    /// (`/dev/shm/<prefix>h<h>.iox2/`) and file prefix (`<prefix>h<h>.`), so that no shared-memory
    /// resource is shared between hosts. Service names, the run's id and zenoh keys do not
    /// depend on the host.
    pub fn on_host(&self, host: u32) -> RunName {
        RunName {
            name: self.name.clone(),
            host,
        }
    }

    /// The host whose domain this name opens.
    pub fn host(&self) -> u32 {
        self.host
    }

    /// A 64-bit tag of the run (the content hash of the name), carried in every payload so
    /// that a message that somehow crossed runs is recognised.
    pub fn id(&self) -> u64 {
        support::content_hash(self.name.as_bytes())
    }

    /// The prefix of every file the run's nodes and services create, on every host: host
    /// `h`'s prefix is this one followed by `h<h>.`. It is `tt.<name>-<hash>.`, the name cut to
    /// its first 8 characters and the hash (6 hex digits of [`RunName::id`]) telling apart the
    /// runs whose names begin alike. Neither part holds a `.`, so no run's prefix begins
    /// another's.
    pub fn file_prefix(&self) -> String {
        let shown = &self.name[..self.name.len().min(PREFIX_NAME_CHARS)];
        format!("tt.{shown}-{:06x}.", self.id() & 0xff_ffff)
    }

    /// The prefix of the files of this host's domain.
    pub fn host_file_prefix(&self) -> String {
        match self.host {
            0 => self.file_prefix(),
            h => format!("{}h{h}.", self.file_prefix()),
        }
    }

    /// The iceoryx2 root directory of this host's domain, `/dev/shm/<host file
    /// prefix>iox2/`: a run's own, named like its files, so that nothing of it is left in
    /// a directory that other runs share.
    pub fn root_dir(&self) -> String {
        format!("{SHM_DIR}/{}{ROOT_DIR_SUFFIX}/", self.host_file_prefix())
    }

    /// The iceoryx2 config of the run: iceoryx2's defaults with the run's prefix. Defined in
    /// code rather than read from an `iceoryx2.toml`, so every process of a run agrees.
    ///
    /// Dead nodes are not looked for when a service is opened or a node created: iceoryx2
    /// would parse the details file of every node of the service on each open, and of the
    /// domain on each node creation (N^2 over a start-up: most of 21 s at N = 256, see
    /// `docs/results.md`). A restarted robot cleans them
    /// ([`remove_dead_nodes_of`](super::remove_dead_nodes_of)), the launcher at the end.
    ///
    /// The node and service files live under [`RunName::root_dir`], in memory: iceoryx2's default
    /// (`/tmp/iceoryx2`) is on disk here, and every port opened syncs files there.
    pub fn config(&self) -> Result<Config, WireError> {
        let mut config = Config::default();
        config.global.prefix = FileName::new(self.host_file_prefix().as_bytes())
            .map_err(|e| iceoryx("use the run's file prefix", e))?;
        config.global.set_root_path(
            &Path::new(self.root_dir().as_bytes())
                .map_err(|e| iceoryx("use the root directory", e))?,
        );
        config.global.service.cleanup_dead_nodes_on_open = false;
        config.global.node.cleanup_dead_nodes_on_creation = false;
        Ok(config)
    }

    /// A node of this run named `name` (`world-sim`, `robot-3`, `launch`, ...).
    pub fn node(&self, name: &str) -> Result<Node<Ipc>, WireError> {
        let node_name =
            NodeName::new(name).map_err(|e| iceoryx(format!("name a node `{name}`"), e))?;
        NodeBuilder::new()
            .name(&node_name)
            .config(&self.config()?)
            .create::<Ipc>()
            .map_err(|e| iceoryx(format!("create node `{name}`"), e))
    }

    pub(crate) fn service_name(&self, path: fmt::Arguments<'_>) -> Result<ServiceName, WireError> {
        let name = format!("tt/{}/{}", self.name, path);
        ServiceName::new(&name).map_err(|e| iceoryx(format!("name service `{name}`"), e))
    }
}

impl fmt::Display for RunName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name)
    }
}

impl Debug for RunName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "RunName({} on host {})", self.name, self.host)
    }
}

impl std::str::FromStr for RunName {
    type Err = WireError;

    fn from_str(s: &str) -> Result<RunName, WireError> {
        RunName::new(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_names_are_validated_and_prefixes_unambiguous() {
        assert!(RunName::new("run-1_a").is_ok());
        for bad in ["", "a.b", "a/b", "ä", &"x".repeat(49)] {
            assert!(RunName::new(bad).is_err(), "{bad:?}");
        }
        let a = RunName::new("a").unwrap().file_prefix();
        let ab = RunName::new("a_b").unwrap().file_prefix();
        assert!(!ab.starts_with(&a));
        assert_ne!(
            RunName::new("a").unwrap().id(),
            RunName::new("b").unwrap().id()
        );
    }

    #[test]
    fn prefixes_tell_long_names_apart_and_keep_sockets_within_their_path_limit() {
        let long = "x".repeat(MAX_RUN_NAME);
        let (a, b) = (format!("{long}a"), format!("{long}b"));
        let a = RunName::new(&a[1..]).unwrap();
        let b = RunName::new(&b[1..]).unwrap();
        assert_ne!(a.file_prefix(), b.file_prefix());
        assert!(!a.file_prefix().starts_with(&b.file_prefix()));
        let far = a.on_host(crate::MAX_ROBOTS as u32 - 1);
        // An event's socket: the root directory, the prefix, a listener id (a u128, up to 39
        // digits) and `.event`.
        let id = u128::MAX.to_string().len();
        let socket = far.root_dir().len() + far.host_file_prefix().len() + id + ".event".len();
        assert!(socket <= 107, "socket paths of {socket} bytes");
    }

    #[test]
    fn each_host_is_its_own_domain() {
        let run = RunName::new("r").unwrap();
        let (h0, h1, h2) = (run.on_host(0), run.on_host(1), run.on_host(2));
        assert_eq!(h0, run);
        assert_eq!((h1.id(), h1.as_str()), (run.id(), "r"));
        let roots = [h0.root_dir(), h1.root_dir(), h2.root_dir()];
        let prefixes = [
            h0.host_file_prefix(),
            h1.host_file_prefix(),
            h2.host_file_prefix(),
        ];
        for i in 0..3 {
            assert!(prefixes[i].starts_with(&run.file_prefix()));
            for j in 0..3 {
                if i != j {
                    assert_ne!(roots[i], roots[j]);
                    assert_ne!(prefixes[i], prefixes[j]);
                }
            }
        }
    }
}
