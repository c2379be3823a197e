//! Opening a zenoh session for a process of the team.

use crate::WireError;
use zenoh::{Session, Wait};

/// Where a session listens and whom it connects to, as zenoh endpoints (`tcp/HOST:PORT`).
/// A listen endpoint with port 0 gets a free port from the OS; [`listening_on`] says which.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ZenohEndpoints {
    pub listen: Vec<String>,
    pub connect: Vec<String>,
}

fn zenoh_error(what: &str, e: impl std::fmt::Display) -> WireError {
    WireError::Zenoh {
        what: what.to_owned(),
        detail: e.to_string(),
    }
}

/// A peer session on `endpoints`. Multicast scouting is off: a team is joined by the
/// endpoints it is given, so that runs and tests on one network never find each other by
/// accident.
pub fn open_session(endpoints: &ZenohEndpoints) -> Result<Session, WireError> {
    let mut config = zenoh::Config::default();
    let list = |items: &[String]| serde_json::to_string(items).expect("strings serialize");
    for (key, value) in [
        ("mode", "\"peer\"".to_owned()),
        ("scouting/multicast/enabled", "false".to_owned()),
        ("listen/endpoints", list(&endpoints.listen)),
        ("connect/endpoints", list(&endpoints.connect)),
    ] {
        config
            .insert_json5(key, &value)
            .map_err(|e| zenoh_error(&format!("set `{key}` to {value}"), e))?;
    }
    zenoh::open(config)
        .wait()
        .map_err(|e| zenoh_error("open a session", e))
}

/// The endpoints `session` listens on, with the ports the OS gave it.
pub fn listening_on(session: &Session) -> Vec<String> {
    session
        .info()
        .locators()
        .wait()
        .into_iter()
        .map(|l| l.to_string())
        .collect()
}
