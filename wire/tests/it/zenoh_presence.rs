//! Who is in a run on the zenoh network: a process announces itself once, a second process
//! with the same name in a run of that name is refused, a process of another wire format is
//! refused by name, and another run's members are not seen.

use std::time::Duration;
use wire::zenoh::{FORMAT_VERSION, ZenohEndpoints, announce, listening_on, members, open_session};
use wire::{RunName, WireError};
use zenoh::Wait;

fn joined(endpoints: &[String]) -> zenoh::Session {
    open_session(&ZenohEndpoints {
        listen: vec!["tcp/127.0.0.1:0".to_owned()],
        connect: endpoints.to_vec(),
        ..ZenohEndpoints::default()
    })
    .unwrap()
}

#[test]
fn duplicates_and_other_wire_formats_are_refused_by_name() {
    let first = joined(&[]);
    let endpoints = listening_on(&first);
    let run = RunName::new(&format!("presence-{}", std::process::id())).unwrap();
    let other_run = RunName::new(&format!("presence-other-{}", std::process::id())).unwrap();
    let _robot_0 = announce(&first, &run, "robot-0").unwrap();
    let _elsewhere = announce(&first, &other_run, "robot-5").unwrap();

    let second = joined(&endpoints);
    assert!(matches!(
        announce(&second, &run, "robot-0"),
        Err(WireError::NodeTaken { .. })
    ));
    let _robot_1 = announce(&second, &run, "robot-1").unwrap();
    let seen = members(&second, &run).unwrap();
    assert_eq!(
        seen,
        [
            ("robot-0".to_owned(), FORMAT_VERSION),
            ("robot-1".to_owned(), FORMAT_VERSION)
        ],
        "the other run's robot-5 is not among them"
    );

    // A process built for the next format announces itself under its version.
    let newer = format!("tt/{run}/alive/robot-7/v{}", FORMAT_VERSION + 1);
    let _token = first.liveliness().declare_token(newer).wait().unwrap();
    std::thread::sleep(Duration::from_millis(200));
    let third = joined(&endpoints);
    match announce(&third, &run, "robot-2") {
        Err(e @ WireError::OtherFormat { .. }) => {
            let message = e.to_string();
            assert!(
                message.contains("robot-7") && message.contains("wire format"),
                "{message}"
            );
        }
        other => panic!(
            "a process of another wire format was not refused: {:?}",
            other.err()
        ),
    }
}
