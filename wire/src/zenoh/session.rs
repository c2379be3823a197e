//! Opening a zenoh session for a process of the team, or a router for a team's hosts.

use crate::WireError;
use std::path::PathBuf;
use zenoh::{Session, Wait};

/// Where a session listens and whom it connects to, as zenoh endpoints (`tcp/HOST:PORT`),
/// on top of an optional zenoh configuration file. A listen endpoint with port 0 gets a free
/// port from the OS; [`listening_on`] says which.
#[derive(clap::Args, Clone, Debug, Default, PartialEq, Eq)]
pub struct ZenohEndpoints {
    /// A zenoh endpoint to listen on, for instance `tcp/0.0.0.0:7447` (repeatable; port 0
    /// takes a free port).
    #[arg(long = "zenoh-listen", value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// A zenoh endpoint to connect to, a router's or a peer's, for instance
    /// `tcp/192.168.1.10:7447` (repeatable).
    #[arg(long = "zenoh-connect", value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// A zenoh configuration file (JSON5: TLS, user/password authentication, ...); the
    /// endpoints above are added to it.
    #[arg(long = "zenoh-config", value_name = "FILE")]
    pub config: Option<PathBuf>,
}

use crate::error::zenoh as zenoh_error;

impl ZenohEndpoints {
    /// The zenoh config of a session in `mode` (`peer` or `router`), unless the config file
    /// names a mode (a process behind a firewall is a `client` of the router). Multicast
    /// scouting is off: a team is joined by the endpoints it is given, so that runs and
    /// tests on one network never find each other by accident.
    fn config(&self, mode: &str) -> Result<zenoh::Config, WireError> {
        let mut config = match &self.config {
            Some(path) => zenoh::Config::from_file(path)
                .map_err(|e| zenoh_error(format!("read the config file {}", path.display()), e))?,
            None => zenoh::Config::default(),
        };
        let list = |items: &[String]| serde_json::to_string(items).expect("strings serialize");
        let mut settings = vec![("scouting/multicast/enabled", "false".to_owned())];
        if config.get_json("mode").is_ok_and(|m| m == "null") || self.config.is_none() {
            settings.push(("mode", format!("\"{mode}\"")));
        }
        if !self.listen.is_empty() {
            settings.push(("listen/endpoints", list(&self.listen)));
        }
        if !self.connect.is_empty() {
            settings.push(("connect/endpoints", list(&self.connect)));
        }
        for (key, value) in settings {
            config
                .insert_json5(key, &value)
                .map_err(|e| zenoh_error(format!("set `{key}` to {value}"), e))?;
        }
        refuse_tls_unless_built(&config, cfg!(feature = "tls"))?;
        Ok(config)
    }

    /// Whether any endpoint or config file is given: the process joins a zenoh network.
    pub fn is_set(&self) -> bool {
        !self.listen.is_empty() || !self.connect.is_empty() || self.config.is_some()
    }
}

/// Refuses a `config` with `tls/` endpoints in a build without zenoh's TLS transport
/// (`tls_built`: the `tls` feature), naming them; zenoh itself would only say the protocol
/// is unknown.
fn refuse_tls_unless_built(config: &zenoh::Config, tls_built: bool) -> Result<(), WireError> {
    let tls = ["listen/endpoints", "connect/endpoints"]
        .into_iter()
        .filter_map(|key| {
            let endpoints = config.get_json(key).ok()?;
            endpoints
                .contains("\"tls/")
                .then(|| format!("`{key}` {endpoints}"))
        })
        .reduce(|a, b| format!("{a} and {b}"));
    match tls {
        Some(endpoints) if !tls_built => Err(WireError::NoTls(endpoints)),
        _ => Ok(()),
    }
}

/// A peer session on `endpoints`.
pub fn open_session(endpoints: &ZenohEndpoints) -> Result<Session, WireError> {
    zenoh::open(endpoints.config("peer")?)
        .wait()
        .map_err(|e| zenoh_error("open a session", e))
}

/// A zenoh router on `endpoints`, in this process: the rendezvous of a team's hosts when no
/// `zenohd` is at hand (the launcher starts one for `--hosts`).
pub fn open_router(endpoints: &ZenohEndpoints) -> Result<Session, WireError> {
    zenoh::open(endpoints.config("router")?)
        .wait()
        .map_err(|e| zenoh_error("open a router", e))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_build_without_tls_refuses_tls_endpoints_and_names_them() {
        let mut config = zenoh::Config::default();
        config
            .insert_json5("listen/endpoints", r#"["tcp/0.0.0.0:0"]"#)
            .unwrap();
        assert!(refuse_tls_unless_built(&config, false).is_ok());
        config
            .insert_json5("connect/endpoints", r#"["tls/10.0.0.1:7447"]"#)
            .unwrap();
        assert!(refuse_tls_unless_built(&config, true).is_ok());
        let refused = refuse_tls_unless_built(&config, false).unwrap_err();
        assert!(refused.is_bad_input());
        let said = refused.to_string();
        assert!(said.contains("connect/endpoints") && said.contains("tls/10.0.0.1:7447"));
        assert!(said.contains("--features tls"), "{said}");
    }
}
