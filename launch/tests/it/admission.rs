//! Who may join a team's zenoh network, configured as docs/deployment.md says (a zenoh config
//! file per process, given with `--zenoh-config`): with user/password authentication, and
//! with mutual TLS and the certificates `launch certs` makes. A process with the team's
//! credentials joins the router, sees the run's members and hears what they put on the run's
//! keys; one without (a wrong password, a certificate of another CA) sees nobody however long
//! it asks, hears nothing, and nothing it puts reaches the team.

use crate::common::HOST;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;
use wire::RunName;
use wire::zenoh::{ZenohEndpoints, announce, listening_on, members, open_router, open_session};
use zenoh::Wait;

/// Queries for the run's members a new session makes at most before it counts as seeing
/// nobody.
const MEMBER_POLLS: u32 = 10;
/// Queries the intruder makes at least, however few the teammate needed.
const MIN_INTRUDER_POLLS: u32 = 3;
/// Messages a sender puts at most, one every [`PUT_PAUSE`], for the teammate to hear one.
const PUT_TRIES: u32 = 100;
const PUT_PAUSE: Duration = Duration::from_millis(50);

/// A folder of this test process's own.
fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("admission-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The run's members as `session` sees them once the network has told it (a new session
/// learns of the others' tokens within a few queries), and the queries that took.
fn seen(session: &zenoh::Session, run: &RunName) -> (Vec<(String, u32)>, u32) {
    for polls in 1..=MEMBER_POLLS {
        let found = members(session, run).unwrap();
        if !found.is_empty() {
            return (found, polls);
        }
    }
    (Vec::new(), MEMBER_POLLS)
}

/// How each process of a test joins the network.
struct Joining {
    /// The router's endpoints and config.
    router: ZenohEndpoints,
    member: ZenohEndpoints,
    teammate: ZenohEndpoints,
    intruder: ZenohEndpoints,
}

/// Opens a session for `endpoints`, connected to `router`.
fn join(endpoints: &ZenohEndpoints, router: &str) -> Result<zenoh::Session, wire::WireError> {
    open_session(&ZenohEndpoints {
        connect: vec![router.to_owned()],
        ..endpoints.clone()
    })
}

/// Puts on `key` from `sender` until `heard` receives one, then as many times again; the
/// number of puts.
fn put_until_heard(
    sender: &zenoh::Session,
    key: &str,
    heard: &zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
) -> u32 {
    let put = || {
        sender
            .put(key, vec![7u8; 8])
            .wait()
            .expect("a session puts a message");
        std::thread::sleep(PUT_PAUSE);
    };
    let mut tries = 0;
    while heard.try_recv().unwrap().is_none() {
        assert!(
            tries < PUT_TRIES,
            "the teammate heard none of the {PUT_TRIES} messages put on `{key}`"
        );
        put();
        tries += 1;
    }
    for _ in 0..tries {
        put();
    }
    tries
}

/// The member announces itself; the teammate must see it and hear it, the intruder must
/// neither see nor hear anything, and what the intruder puts must not reach the teammate.
fn assert_only_the_team_is_heard(joining: &Joining, test: &str) {
    let router = open_router(&joining.router).expect("the router opens");
    let endpoint = listening_on(&router).remove(0);
    let run = RunName::new(&format!("{test}-{}", std::process::id())).unwrap();
    let member = join(&joining.member, &endpoint).unwrap();
    let _presence = announce(&member, &run, "robot-0").unwrap();
    let teammate = join(&joining.teammate, &endpoint).unwrap();
    let (found, polls) = seen(&teammate, &run);
    assert_eq!(found, [("robot-0".to_owned(), wire::zenoh::FORMAT_VERSION)]);

    // Refused at once or opened and cut off: either way it must learn nothing. One query
    // made at once would see nobody even through a router that let it in, before the
    // router had told it of anyone; so it asks as often as the teammate needed to, and a
    // few times at least.
    let intruder = join(&joining.intruder, &endpoint).ok();
    if let Some(intruder) = &intruder {
        for poll in 1..=polls.max(MIN_INTRUDER_POLLS) {
            let found = members(intruder, &run).unwrap();
            assert!(
                found.is_empty(),
                "the intruder saw {found:?} on its query {poll}"
            );
        }
    }

    // The team's messages: the member puts on the run's control key until the teammate hears
    // one (without that, hearing nothing would prove nothing), then as long again; the
    // intruder, subscribed to every key of the run all along, hears none.
    let keys = format!("{}/**", wire::zenoh::run_prefix(&run));
    let heard = teammate.declare_subscriber(keys.clone()).wait().unwrap();
    let overheard = intruder
        .as_ref()
        .map(|intruder| intruder.declare_subscriber(keys.clone()).wait().unwrap());
    let control = wire::zenoh::control_key(&run);
    let tries = put_until_heard(&member, control.as_str(), &heard);
    if let Some(overheard) = &overheard
        && let Some(sample) = overheard.try_recv().unwrap()
    {
        panic!(
            "the intruder heard a message put on `{}` by the team",
            sample.key_expr()
        );
    }
    // And the other way: as many messages from the intruder reach no one.
    while heard.try_recv().unwrap().is_some() {}
    if let Some(intruder) = &intruder {
        for _ in 0..tries.max(MIN_INTRUDER_POLLS) {
            intruder
                .put(control.as_str(), vec![9u8; 8])
                .wait()
                .expect("the intruder's session puts");
            std::thread::sleep(PUT_PAUSE);
        }
        assert!(
            heard.try_recv().unwrap().is_none(),
            "a message the intruder put reached the team"
        );
    }
}

/// A process behind a firewall presenting `user`/`password`: a zenoh client of the router,
/// listening nowhere, reaching the team through the router only.
fn client_with_password(dir: &Path, name: &str, password: &str) -> ZenohEndpoints {
    let config = write(
        dir,
        name,
        &format!(
            r#"{{ mode: "client", listen: {{ endpoints: [] }},
                 transport: {{ auth: {{ usrpwd: {{ user: "robot", password: "{password}" }} }} }} }}"#
        ),
    );
    ZenohEndpoints {
        config: Some(config),
        ..ZenohEndpoints::default()
    }
}

#[test]
fn only_processes_with_the_team_password_join_the_router() {
    let dir = scratch("password");
    let dictionary = write(&dir, "dictionary", "robot:s3cret\n");
    let router_config = write(
        &dir,
        "router.json5",
        &format!(
            r#"{{ transport: {{ auth: {{ usrpwd: {{ dictionary_file: "{}" }} }} }} }}"#,
            dictionary.display()
        ),
    );
    let joining = Joining {
        router: ZenohEndpoints {
            listen: vec!["tcp/127.0.0.1:0".to_owned()],
            config: Some(router_config),
            ..ZenohEndpoints::default()
        },
        member: client_with_password(&dir, "member.json5", "s3cret"),
        teammate: client_with_password(&dir, "teammate.json5", "s3cret"),
        intruder: client_with_password(&dir, "intruder.json5", "guess"),
    };
    assert_only_the_team_is_heard(&joining, "auth-password");
    let _ = std::fs::remove_dir_all(dir);
}

/// `launch certs` for machines `names`, all on loopback, into `dir`.
fn certs(dir: &Path, names: &[&str]) {
    let mut certs = Command::new(HOST);
    certs.arg("certs").arg("--out").arg(dir);
    for name in names {
        certs.arg("--machine").arg(format!("{name}=127.0.0.1"));
    }
    let out = certs.output().expect("launch certs runs");
    assert!(out.status.success(), "launch certs: {out:?}");
}

/// A peer of machine `name` of the certificates in `dir`, listening on loopback over TLS
/// only.
fn tls_peer(dir: &Path, name: &str) -> ZenohEndpoints {
    ZenohEndpoints {
        listen: vec!["tls/127.0.0.1:0".to_owned()],
        config: Some(dir.join(name).join("zenoh.json5")),
        ..ZenohEndpoints::default()
    }
}

#[test]
fn only_processes_with_a_certificate_of_the_team_ca_join_over_tls() {
    let dir = scratch("tls");
    let (team, other) = (dir.join("team"), dir.join("other"));
    certs(&team, &["router", "member", "teammate"]);
    certs(&other, &["intruder"]);
    let joining = Joining {
        router: tls_peer(&team, "router"),
        member: tls_peer(&team, "member"),
        teammate: tls_peer(&team, "teammate"),
        intruder: tls_peer(&other, "intruder"),
    };
    assert_only_the_team_is_heard(&joining, "auth-tls");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn certs_refuses_bad_machines_and_an_existing_ca_with_exit_2() {
    let dir = scratch("certs-bad");
    certs(&dir, &["a"]);
    let ca = std::fs::read(dir.join("ca.pem")).unwrap();
    for (args, says) in [
        (
            vec!["--machine", "a=127.0.0.1"],
            "already holds a team's CA",
        ),
        (vec!["--machine", "a b=127.0.0.1"], "letters, digits"),
        (
            vec!["--machine", "a=1.2.3.4", "--machine", "a=5.6.7.8"],
            "named twice",
        ),
    ] {
        let out = Command::new(HOST)
            .arg("certs")
            .arg("--out")
            .arg(if says.contains("CA") {
                dir.clone()
            } else {
                dir.join("new")
            })
            .args(&args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
    assert_eq!(
        std::fs::read(dir.join("ca.pem")).unwrap(),
        ca,
        "the CA is untouched"
    );
    assert!(
        !dir.join("new").exists(),
        "nothing is written for bad input"
    );
    use std::os::unix::fs::PermissionsExt;
    for key in [dir.join("ca-key.pem"), dir.join("a").join("key.pem")] {
        let mode = std::fs::metadata(&key).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600, "{} is readable by others", key.display());
    }
    let _ = std::fs::remove_dir_all(dir);
}
