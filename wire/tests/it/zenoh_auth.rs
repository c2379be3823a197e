//! zenoh's user/password authentication, configured as docs/deployment.md says (a zenoh
//! config file per process, given with `--zenoh-config`): a process with the team's
//! credentials joins the router, sees the run's members and hears what they put on the run's
//! keys; one with a wrong password is refused by the router, sees nobody however long it
//! asks, and hears nothing.

use std::path::PathBuf;
use std::time::Duration;
use wire::RunName;
use wire::zenoh::{ZenohEndpoints, announce, listening_on, members, open_router, open_session};
use zenoh::Wait;

/// Queries for the run's members a new session makes at most before it counts as seeing
/// nobody.
const MEMBER_POLLS: u32 = 10;
/// Queries the intruder makes at least, however few the teammate needed.
const MIN_INTRUDER_POLLS: u32 = 3;
/// Messages the member puts at most, one every [`PUT_PAUSE`], for the teammate to hear one.
const PUT_TRIES: u32 = 100;
const PUT_PAUSE: Duration = Duration::from_millis(50);

/// A file in the temporary directory, unique to this test process.
fn scratch(name: &str, text: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("zenoh-auth-{}-{name}", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path
}

/// The config of a process behind a firewall, presenting `user`/`password`: a zenoh client
/// of the router, listening nowhere, reaching the team through the router only.
fn peer_config(name: &str, user: &str, password: &str) -> PathBuf {
    scratch(
        name,
        &format!(
            r#"{{ mode: "client", listen: {{ endpoints: [] }},
                 transport: {{ auth: {{ usrpwd: {{ user: "{user}", password: "{password}" }} }} }} }}"#
        ),
    )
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

#[test]
fn only_processes_with_the_team_credentials_join_the_router() {
    let dictionary = scratch("dictionary", "robot:s3cret\n");
    let router_config = scratch(
        "router.json5",
        &format!(
            r#"{{ transport: {{ auth: {{ usrpwd: {{ dictionary_file: "{}" }} }} }} }}"#,
            dictionary.display()
        ),
    );
    let router = open_router(&ZenohEndpoints {
        listen: vec!["tcp/127.0.0.1:0".to_owned()],
        config: Some(router_config.clone()),
        ..ZenohEndpoints::default()
    })
    .unwrap();
    let endpoint = listening_on(&router).remove(0);
    let join = |config: PathBuf| {
        open_session(&ZenohEndpoints {
            connect: vec![endpoint.clone()],
            config: Some(config),
            ..ZenohEndpoints::default()
        })
    };
    let run = RunName::new(&format!("auth-{}", std::process::id())).unwrap();

    let member = join(peer_config("member.json5", "robot", "s3cret")).unwrap();
    let _presence = announce(&member, &run, "robot-0").unwrap();
    let teammate = join(peer_config("teammate.json5", "robot", "s3cret")).unwrap();
    let robot_0 = [("robot-0".to_owned(), wire::zenoh::FORMAT_VERSION)];
    let (found, polls) = seen(&teammate, &run);
    assert_eq!(found, robot_0);

    // Refused at once or opened and cut off: either way it must learn nothing. One query
    // made at once would see nobody even through a router that let it in, before the
    // router had told it of anyone; so it asks as often as the teammate needed to, and a
    // few times at least.
    let intruder = join(peer_config("intruder.json5", "robot", "guess")).ok();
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
    let put = || {
        member
            .put(control.as_str(), vec![7u8; 8])
            .wait()
            .expect("the member puts a message");
        std::thread::sleep(PUT_PAUSE);
    };
    let mut tries = 0;
    while heard.try_recv().unwrap().is_none() {
        assert!(
            tries < PUT_TRIES,
            "the teammate heard none of the {PUT_TRIES} messages the member put on `{control}`"
        );
        put();
        tries += 1;
    }
    for _ in 0..tries {
        put();
    }
    if let Some(overheard) = &overheard
        && let Some(sample) = overheard.try_recv().unwrap()
    {
        panic!(
            "the intruder heard a message put on `{}` by the team",
            sample.key_expr()
        );
    }
    for name in [
        "dictionary",
        "router.json5",
        "member.json5",
        "teammate.json5",
        "intruder.json5",
    ] {
        let _ = std::fs::remove_file(
            std::env::temp_dir().join(format!("zenoh-auth-{}-{name}", std::process::id())),
        );
    }
}
