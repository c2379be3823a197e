//! The one error type of the wire: naming, opening, waiting on and cleaning up a run's
//! services, over iceoryx2 or zenoh.

use std::fmt::Debug;

/// Longest run name: keeps every file name well under `NAME_MAX`.
pub(crate) const MAX_RUN_NAME: usize = 48;

/// Errors of naming, opening and cleaning up a run's services.
#[derive(Debug, thiserror::Error)]
pub enum WireError {
    #[error("run name `{0}` must be 1 to {MAX_RUN_NAME} characters of A-Z, a-z, 0-9, `-` and `_`")]
    BadRunName(String),
    #[error("iceoryx2 could not {what}: {detail}")]
    Iceoryx { what: String, detail: String },
    #[error("zenoh could not {what}: {detail}")]
    Zenoh { what: String, detail: String },
    #[error(
        "{0} needs zenoh's TLS transport, which this build leaves out: build with `--features tls` (docs/deployment.md, \"Encryption\")"
    )]
    NoTls(String),
    #[error("run `{run}` already has a live `{node}` on the zenoh network")]
    NodeTaken { run: String, node: String },
    #[error(
        "`{node}` speaks wire format v{found}, this build v{ours}: build every process from one version"
    )]
    OtherFormat { node: String, found: u32, ours: u32 },
    #[error("run `{run}` is in use by {alive} live iceoryx2 node(s)")]
    RunActive { run: String, alive: usize },
    /// A system call on a run's socket or descriptor that failed: a wait, a wake-up.
    #[error("could not {what}: {source}")]
    Os {
        what: String,
        source: std::io::Error,
    },
    #[error("could not remove {path}: {source}")]
    Io {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
    #[error("cannot read {path} to look for a run's files: {source}")]
    Unreadable {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
}

impl WireError {
    /// Whether what the user asked is at fault (a process exits with 2), not the run.
    pub fn is_bad_input(&self) -> bool {
        matches!(self, WireError::BadRunName(_) | WireError::NoTls(_))
    }
}

/// A failed system call of the run's own sockets and files, as a `map_err` argument: the
/// error says what could not be done.
pub(crate) fn os(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> WireError {
    move |source| WireError::Os {
        what: what.into(),
        source,
    }
}

/// A zenoh failure to `what`: the one error every process's zenoh endpoints report.
pub fn zenoh(what: impl Into<String>, e: impl std::fmt::Display) -> WireError {
    WireError::Zenoh {
        what: what.into(),
        detail: e.to_string(),
    }
}

/// An iceoryx2 failure to `what`: the one error every process's ports report.
pub fn iceoryx(what: impl Into<String>, detail: impl Debug) -> WireError {
    WireError::Iceoryx {
        what: what.into(),
        detail: format!("{detail:?}"),
    }
}
