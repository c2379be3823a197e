//! `launch certs`: a team's certificate authority and one certificate per machine, for zenoh
//! over mutual TLS between hosts (docs/deployment.md, "Encryption").
//!
//! Every machine gets a folder: the team's CA certificate, its own certificate (valid for the
//! addresses it is reached at, and for loopback) and key, and a zenoh config that names them
//! with mutual TLS on, to give to every process of the machine with `--zenoh-config`. A
//! process whose certificate the team's CA did not sign is refused by every listener, and a
//! listener whose certificate it did not sign is refused by every process.

//!
//! Making them needs the `tls` feature (`cargo build --release --workspace --features tls`);
//! without it the command says so and makes nothing.

use clap::Args;
use std::path::{Path, PathBuf};

/// Arguments of `launch certs`.
#[derive(Clone, Debug, Args)]
pub struct CertsArgs {
    /// Directory to write the CA and one folder per machine into (created if missing; must
    /// not hold a CA already).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// A machine of the team and the addresses (IP or DNS name) the others reach it at:
    /// `NAME=ADDR[,ADDR...]`, e.g. `a=192.168.1.10` (repeatable).
    #[arg(long = "machine", value_name = "NAME=ADDRS", required = true, value_parser = parse_machine)]
    pub machines: Vec<Machine>,
    /// Where each machine's folder will be on that machine (`DIR/NAME`), as its zenoh config
    /// names the files; by default where it is written.
    #[arg(long, value_name = "DIR")]
    pub installed_at: Option<PathBuf>,
    /// Days the certificates are valid.
    #[arg(long, default_value_t = 365, value_parser = clap::value_parser!(u32).range(1..=36500))]
    pub days: u32,
}

/// A machine named on the command line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Machine {
    pub name: String,
    pub addresses: Vec<String>,
}

fn parse_machine(text: &str) -> Result<Machine, String> {
    let (name, addresses) = text
        .split_once('=')
        .ok_or_else(|| format!("`{text}` is not NAME=ADDR[,ADDR...]"))?;
    let name_ok = !name.is_empty()
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
    if !name_ok {
        return Err(format!(
            "machine name `{name}`: letters, digits, `-` and `_` only"
        ));
    }
    let addresses: Vec<String> = addresses.split(',').map(str::to_owned).collect();
    if addresses.iter().any(|a| a.is_empty()) {
        return Err(format!("machine `{name}` has an empty address"));
    }
    Ok(Machine {
        name: name.to_owned(),
        addresses,
    })
}

/// Why certificates could not be made or written.
#[derive(Debug, thiserror::Error)]
pub enum CertsError {
    #[error("machine `{0}` is named twice")]
    DuplicateMachine(String),
    #[error("{0} already holds a team's CA: remove it or choose another --out")]
    CaExists(PathBuf),
    #[cfg(feature = "tls")]
    #[error("cannot make the certificate of {what}: {source}")]
    Generate { what: String, source: rcgen::Error },
    #[error(
        "this launch was built without TLS: build the team's binaries with `cargo build --release --workspace --features tls`"
    )]
    NoTls,
    #[error(transparent)]
    Write(#[from] support::WriteError),
    #[error("cannot create {path}: {source}")]
    CreateDir {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl CertsError {
    /// 2 for what the arguments asked, 1 for a failure while making or writing.
    pub fn exit_code(&self) -> u8 {
        match self {
            CertsError::DuplicateMachine(_) | CertsError::CaExists(_) | CertsError::NoTls => 2,
            _ => 1,
        }
    }
}

/// The files of the CA: its certificate, and its key (kept off the robots).
pub const CA_CERT: &str = "ca.pem";
pub const CA_KEY: &str = "ca-key.pem";
/// A machine's folder: its certificate, key and zenoh config (and the CA's certificate).
pub const CERT: &str = "cert.pem";
pub const KEY: &str = "key.pem";
pub const ZENOH_CONFIG: &str = "zenoh.json5";

/// Makes the team's CA and every machine's certificate, key and zenoh config under
/// `args.out`; checks everything it can before writing anything.
pub fn make_certs(args: &CertsArgs) -> Result<(), CertsError> {
    let mut names: Vec<&str> = args.machines.iter().map(|m| m.name.as_str()).collect();
    names.sort_unstable();
    if let Some(twice) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(CertsError::DuplicateMachine(twice[0].to_owned()));
    }
    if args.out.join(CA_CERT).exists() {
        return Err(CertsError::CaExists(args.out.clone()));
    }
    let files = issue::files(args)?;
    for (path, text, secret) in files {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|source| CertsError::CreateDir {
                path: dir.to_path_buf(),
                source,
            })?;
        }
        if secret {
            support::write_secret_atomically(&path, text.as_bytes())?;
        } else {
            support::write_atomically(&path, text.as_bytes())?;
        }
    }
    Ok(())
}

/// A file to write: its path, its text, and whether it is a secret (a key: mode 0600).
type Files = Vec<(PathBuf, String, bool)>;

/// The CA and the machines' certificates, keys and configs, made with `rcgen`.
#[cfg(feature = "tls")]
mod issue {
    use super::{
        CA_CERT, CA_KEY, CERT, CertsArgs, CertsError, Files, KEY, ZENOH_CONFIG, absolute,
        zenoh_config,
    };
    use rcgen::{
        BasicConstraints, CertificateParams, DistinguishedName, DnType, ExtendedKeyUsagePurpose,
        IsCa, Issuer, KeyPair, KeyUsagePurpose,
    };

    pub(super) fn files(args: &CertsArgs) -> Result<Files, CertsError> {
        let generate = |what: &str| {
            let what = what.to_owned();
            move |source| CertsError::Generate { what, source }
        };
        let ca_key = KeyPair::generate().map_err(generate("the CA"))?;
        let mut ca_params =
            params(Vec::new(), "tracking team CA", args.days).map_err(generate("the CA"))?;
        ca_params.is_ca = IsCa::Ca(BasicConstraints::Constrained(0));
        ca_params.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign];
        let ca_cert = ca_params.self_signed(&ca_key).map_err(generate("the CA"))?;
        let issuer = Issuer::new(ca_params, &ca_key);
        let mut files: Files = vec![
            (args.out.join(CA_CERT), ca_cert.pem(), false),
            (args.out.join(CA_KEY), ca_key.serialize_pem(), true),
        ];
        for machine in &args.machines {
            let what = format!("machine `{}`", machine.name);
            let key = KeyPair::generate().map_err(generate(&what))?;
            let mut names = machine.addresses.clone();
            names.extend(["127.0.0.1".to_owned(), "localhost".to_owned()]);
            names.dedup();
            let mut leaf = params(names, &machine.name, args.days).map_err(generate(&what))?;
            leaf.key_usages = vec![KeyUsagePurpose::DigitalSignature];
            leaf.extended_key_usages = vec![
                ExtendedKeyUsagePurpose::ServerAuth,
                ExtendedKeyUsagePurpose::ClientAuth,
            ];
            let cert = leaf.signed_by(&key, &issuer).map_err(generate(&what))?;
            let folder = args.out.join(&machine.name);
            let installed = match &args.installed_at {
                Some(dir) => dir.join(&machine.name),
                None => absolute(&folder),
            };
            files.push((folder.join(CA_CERT), ca_cert.pem(), false));
            files.push((folder.join(CERT), cert.pem(), false));
            files.push((folder.join(KEY), key.serialize_pem(), true));
            files.push((folder.join(ZENOH_CONFIG), zenoh_config(&installed), false));
        }
        Ok(files)
    }

    /// Certificate parameters named `common_name`, valid from an hour ago (clocks of a team
    /// differ) for `days` days, for `names` (IP addresses or DNS names).
    fn params(
        names: Vec<String>,
        common_name: &str,
        days: u32,
    ) -> Result<CertificateParams, rcgen::Error> {
        let mut params = CertificateParams::new(names)?;
        let mut subject = DistinguishedName::new();
        subject.push(DnType::CommonName, common_name);
        params.distinguished_name = subject;
        let now = rcgen::date_time_ymd(1970, 1, 1) + std::time::Duration::from_secs(unix_seconds());
        params.not_before = now - std::time::Duration::from_secs(3600);
        params.not_after = now + std::time::Duration::from_secs(u64::from(days) * 86_400);
        Ok(params)
    }

    fn unix_seconds() -> u64 {
        support::unix_time_ns() / 1_000_000_000
    }
}

/// Without the `tls` feature: nothing is made.
#[cfg(not(feature = "tls"))]
mod issue {
    use super::{CertsArgs, CertsError, Files};

    pub(super) fn files(_: &CertsArgs) -> Result<Files, CertsError> {
        Err(CertsError::NoTls)
    }
}

#[cfg_attr(not(feature = "tls"), allow(dead_code))]
fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// The zenoh config of a machine whose files are in `dir`: mutual TLS, the team's CA the only
/// one trusted, server names checked against the addresses connected to.
#[cfg_attr(not(feature = "tls"), allow(dead_code))]
fn zenoh_config(dir: &Path) -> String {
    let file = |name: &str| serde_json::to_string(&dir.join(name).display().to_string()).unwrap();
    format!(
        "// This machine's zenoh config for a team over mutual TLS (made by `launch certs`):\n\
         // give it to every process of the machine with --zenoh-config, with tls/ endpoints.\n\
         {{\n  transport: {{\n    link: {{\n      tls: {{\n\
         \x20       root_ca_certificate: {ca},\n\
         \x20       listen_certificate: {cert},\n\
         \x20       listen_private_key: {key},\n\
         \x20       connect_certificate: {cert},\n\
         \x20       connect_private_key: {key},\n\
         \x20       enable_mtls: true,\n\
         \x20       verify_name_on_connect: true,\n\
         \x20     }},\n    }},\n  }},\n}}\n",
        ca = file(CA_CERT),
        cert = file(CERT),
        key = file(KEY),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn machines_parse_and_bad_ones_are_refused() {
        assert_eq!(
            parse_machine("a=10.0.0.1,a.local").unwrap(),
            Machine {
                name: "a".into(),
                addresses: vec!["10.0.0.1".into(), "a.local".into()]
            }
        );
        for bad in ["a", "=10.0.0.1", "a b=1.2.3.4", "a=", "a=1.2.3.4,"] {
            assert!(parse_machine(bad).is_err(), "{bad}");
        }
    }
}
