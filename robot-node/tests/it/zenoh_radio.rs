//! Neighbour messages over real zenoh sessions on loopback: robots on separate "hosts" (one
//! session each, joined to the port the first session was given) exchanging tagged GNN
//! messages through the same `Neighbourhood` as over iceoryx2, in lockstep as world-sim's
//! steps would keep them; and two runs on one network that never hear each other.

use robot_node::Neighbourhood;
use robot_node::net::ZenohRadio;
use std::sync::Barrier;
use std::time::Duration;
use tracking::{GnnMessage, NeighbourMessage, RobotId};
use wire::RunName;
use wire::zenoh::{ZenohEndpoints, listening_on, open_session};

/// Steps each robot plays; the first few may pass while the sessions learn of each other's
/// subscriptions.
const STEPS: u64 = 60;
const HOP: Duration = Duration::from_millis(500);

fn gnn(step: u64, sender: RobotId, value: f32) -> NeighbourMessage {
    NeighbourMessage::Gnn(GnnMessage {
        step,
        layer: 0,
        hop: 1,
        sender,
        degree: 1,
        vector: vec![value, value + 0.5],
    })
}

/// A session that listens on a port the OS picks, and the endpoints it got.
fn listening() -> (zenoh::Session, Vec<String>) {
    let session = open_session(&ZenohEndpoints {
        listen: vec!["tcp/127.0.0.1:0".to_owned()],
        ..ZenohEndpoints::default()
    })
    .unwrap();
    let endpoints = listening_on(&session);
    assert!(
        endpoints
            .iter()
            .any(|e| e.starts_with("tcp/127.0.0.1:") && !e.ends_with(":0")),
        "the session says which port it got: {endpoints:?}"
    );
    (session, endpoints)
}

/// A session joined to `endpoints`. It listens too: peers that learn of each other through
/// the first session (zenoh's gossip) then connect directly, as robots on many hosts would.
fn joined(endpoints: &[String]) -> zenoh::Session {
    open_session(&ZenohEndpoints {
        listen: vec!["tcp/127.0.0.1:0".to_owned()],
        connect: endpoints.to_vec(),
        ..ZenohEndpoints::default()
    })
    .unwrap()
}

/// Robot `me` of `run` plays `STEPS` steps, each exchanging `value(step)` with `peer`; what
/// it heard at each step.
fn play(
    session: zenoh::Session,
    run: &RunName,
    me: RobotId,
    peer: RobotId,
    value: impl Fn(u64) -> f32,
    barrier: &Barrier,
) -> Vec<Vec<NeighbourMessage>> {
    let radio = ZenohRadio::new(session, run, me).unwrap();
    let mut hood = Neighbourhood::new(Box::new(radio), HOP);
    (0..STEPS)
        .map(|step| {
            barrier.wait();
            hood.begin_step(step);
            hood.exchange(&[peer], gnn(step, me, value(step))).unwrap()
        })
        .collect()
}

#[test]
fn two_hosts_exchange_tagged_messages_over_zenoh() {
    let run = RunName::new(&format!("zr-{}", std::process::id())).unwrap();
    let (first, endpoints) = listening();
    let second = joined(&endpoints);
    let barrier = Barrier::new(2);
    let (heard_by_0, heard_by_1) = std::thread::scope(|s| {
        let one = s.spawn(|| play(second, &run, 1, 0, |t| t as f32, &barrier));
        let zero = play(first, &run, 0, 1, |t| -(t as f32), &barrier);
        (zero, one.join().unwrap())
    });
    let linked = (0..STEPS as usize)
        .find(|&t| !heard_by_0[t].is_empty() && !heard_by_1[t].is_empty())
        .expect("the sessions connect");
    assert!(linked < STEPS as usize / 2, "linked only at step {linked}");
    // From then on every exchange arrives whole, in its own step.
    for t in linked..STEPS as usize {
        let step = t as u64;
        assert_eq!(heard_by_0[t], vec![gnn(step, 1, step as f32)], "step {t}");
        assert_eq!(
            heard_by_1[t],
            vec![gnn(step, 0, -(step as f32))],
            "step {t}"
        );
    }
}

#[test]
fn another_run_on_the_same_network_is_never_heard() {
    let pid = std::process::id();
    let ours = RunName::new(&format!("zr-ours-{pid}")).unwrap();
    let theirs = RunName::new(&format!("zr-theirs-{pid}")).unwrap();
    // One network: every session joined to the first one. Both runs have a robot 0 and a
    // robot 1; ours send non-negative values, theirs negative ones.
    let (hub, endpoints) = listening();
    let sessions = [joined(&endpoints), joined(&endpoints), joined(&endpoints)];
    let [s1, s2, s3] = sessions;
    let barrier = Barrier::new(4);
    let heard = std::thread::scope(|s| {
        let ours1 = s.spawn(|| play(s1, &ours, 1, 0, |t| t as f32, &barrier));
        let theirs0 = s.spawn(|| play(s2, &theirs, 0, 1, |t| -1000.0 - t as f32, &barrier));
        let theirs1 = s.spawn(|| play(s3, &theirs, 1, 0, |t| -2000.0 - t as f32, &barrier));
        let ours0 = play(hub, &ours, 0, 1, |t| t as f32 + 0.25, &barrier);
        [
            ours0,
            ours1.join().unwrap(),
            theirs0.join().unwrap(),
            theirs1.join().unwrap(),
        ]
    });
    let value = |m: &NeighbourMessage| match m {
        NeighbourMessage::Gnn(g) => g.vector[0],
        _ => f32::NAN,
    };
    for (robot, steps) in heard.iter().enumerate() {
        let ours = robot < 2;
        let messages: Vec<f32> = steps.iter().flatten().map(value).collect();
        assert!(!messages.is_empty(), "robot {robot} heard its neighbour");
        assert!(
            messages.iter().all(|&v| (v >= 0.0) == ours),
            "robot {robot} heard another run: {messages:?}"
        );
    }
}
