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
        if let Some(endpoints) = tls_endpoints(&config)
            && !cfg!(feature = "tls")
        {
            return Err(WireError::NoTls(endpoints));
        }
        Ok(config)
    }

    /// Whether any endpoint or config file is given: the process joins a zenoh network.
    pub fn is_set(&self) -> bool {
        !self.listen.is_empty() || !self.connect.is_empty() || self.config.is_some()
    }
}

/// The endpoints of `config` that are `tls/` ones, said as an error names them; `None` if
/// there are none.
fn tls_endpoints(config: &zenoh::Config) -> Option<String> {
    ["listen/endpoints", "connect/endpoints"]
        .into_iter()
        .filter_map(|key| {
            let endpoints = config.get_json(key).ok()?;
            endpoints
                .contains("\"tls/")
                .then(|| format!("`{key}` {endpoints}"))
        })
        .reduce(|a, b| format!("{a} and {b}"))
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
    fn tls_endpoints_are_found_where_a_build_without_tls_must_refuse_them() {
        let tcp = ZenohEndpoints {
            listen: vec!["tcp/0.0.0.0:0".into()],
            connect: vec!["tcp/127.0.0.1:7447".into()],
            config: None,
        };
        let mut config = zenoh::Config::default();
        config
            .insert_json5("listen/endpoints", r#"["tcp/0.0.0.0:0"]"#)
            .unwrap();
        assert_eq!(tls_endpoints(&config), None);
        config
            .insert_json5("connect/endpoints", r#"["tls/10.0.0.1:7447"]"#)
            .unwrap();
        let found = tls_endpoints(&config).expect("a tls/ endpoint");
        assert!(found.contains("connect/endpoints") && found.contains("tls/10.0.0.1:7447"));
        assert!(tcp.config("peer").is_ok());
    }
}
