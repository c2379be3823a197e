//! Who is in a run on the zenoh network: each process holds a liveliness token
//! `tt/<run>/alive/<node>/v<FORMAT_VERSION>` while it lives (zenoh drops it when the process
//! dies or loses the network).
//!
//! The token's key is the one key outside the versioned prefix, so that a process built
//! for another wire format is seen and refused by name instead of silently never heard.

use super::FORMAT_VERSION;
use crate::{RunName, WireError};
use std::time::Duration;
use zenoh::Wait;
use zenoh::liveliness::LivelinessToken;

/// How long a query for the run's members waits for answers.
const ASK_TIMEOUT: Duration = Duration::from_millis(1500);
/// How often, and at most how long, a new session is watched while it links to the peers the
/// router tells it of.
const SETTLE_POLL: Duration = Duration::from_millis(50);
const SETTLE_MAX: Duration = Duration::from_secs(3);
/// Polls without a new peer after which a session counts as linked to all it will find.
const SETTLED_AFTER: u32 = 4;

/// The liveliness key of `node` in `run`, speaking format `version`.
fn token_key(run: &RunName, node: &str, version: u32) -> String {
    format!("tt/{run}/alive/{node}/v{version}")
}

/// A process's presence in a run: dropped, it is gone.
pub struct Presence {
    _token: LivelinessToken,
}

/// The members of `run` on the network, as (node, wire format version).
pub fn members(session: &zenoh::Session, run: &RunName) -> Result<Vec<(String, u32)>, WireError> {
    let replies = session
        .liveliness()
        .get(format!("tt/{run}/alive/**"))
        .timeout(ASK_TIMEOUT)
        .wait()
        .map_err(|e| zenoh_error("ask who is in the run", e))?;
    let mut found = Vec::new();
    while let Ok(reply) = replies.recv() {
        let Ok(sample) = reply.result() else {
            continue;
        };
        let key = sample.key_expr().as_str();
        let mut parts = key.rsplitn(3, '/');
        let version = parts.next().and_then(|v| v.strip_prefix('v')?.parse().ok());
        if let (Some(version), Some(node)) = (version, parts.next()) {
            found.push((node.to_owned(), version));
        }
    }
    found.sort();
    found.dedup();
    Ok(found)
}

/// Waits until `session` stops finding new peers (at most [`SETTLE_MAX`]). Peers learn of each
/// other's liveliness tokens over their direct links, not from the router, so a session
/// that has just opened sees only part of the run until it has linked to the rest.
fn settle(session: &zenoh::Session) {
    let start = std::time::Instant::now();
    let (mut seen, mut quiet) = (usize::MAX, 0);
    while quiet < SETTLED_AFTER && start.elapsed() < SETTLE_MAX {
        let peers = session.info().peers_zid().wait().count();
        if peers == seen {
            quiet += 1;
        } else {
            (seen, quiet) = (peers, 0);
        }
        std::thread::sleep(SETTLE_POLL);
    }
}

/// Announces `node` in `run`, after checking that no live process already is `node` in a run
/// of that name and that every member speaks this build's wire format.
pub fn announce(
    session: &zenoh::Session,
    run: &RunName,
    node: &str,
) -> Result<Presence, WireError> {
    settle(session);
    let members = members(session, run)?;
    if let Some((other, version)) = members.iter().find(|(_, v)| *v != FORMAT_VERSION) {
        return Err(WireError::OtherFormat {
            node: other.clone(),
            found: *version,
            ours: FORMAT_VERSION,
        });
    }
    if members.iter().any(|(n, _)| n == node) {
        return Err(WireError::NodeTaken {
            run: run.to_string(),
            node: node.to_owned(),
        });
    }
    let token = session
        .liveliness()
        .declare_token(token_key(run, node, FORMAT_VERSION))
        .wait()
        .map_err(|e| zenoh_error("announce the process", e))?;
    Ok(Presence { _token: token })
}

use crate::error::zenoh as zenoh_error;
