//! zenoh's user/password authentication, configured as docs/deployment.md says (a zenoh
//! config file per process, given with `--zenoh-config`): a process with the team's
//! credentials joins the router and sees the run's members; one with a wrong password is
//! refused by the router and sees nobody.

use std::path::PathBuf;
use wire::RunName;
use wire::zenoh::{ZenohEndpoints, announce, listening_on, members, open_router, open_session};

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
/// learns of the others' tokens within a few queries).
fn seen(session: &zenoh::Session, run: &RunName) -> Vec<(String, u32)> {
    for _ in 0..10 {
        let found = members(session, run).unwrap();
        if !found.is_empty() {
            return found;
        }
    }
    Vec::new()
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
    assert_eq!(seen(&teammate, &run), robot_0);

    let intruder = join(peer_config("intruder.json5", "robot", "guess"));
    if let Ok(intruder) = intruder {
        assert!(members(&intruder, &run).unwrap().is_empty());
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
