//! The neighbourhood's exchanges against an in-process network.

use super::*;
use crate::radio::InProcessNet;
use tracking::GnnMessage;

fn gnn(step: u64, hop: u16, sender: RobotId, value: f32) -> NeighbourMessage {
    NeighbourMessage::Gnn(GnnMessage {
        step,
        layer: 0,
        hop,
        sender,
        degree: 1,
        vector: vec![value],
    })
}

#[test]
fn late_messages_are_dropped_and_early_ones_kept() {
    let net = InProcessNet::new();
    let mut other = net.radio(1);
    let mut hood = Neighbourhood::new(Box::new(net.radio(0)), Duration::from_millis(50));
    // Robot 1 is slow at step 3 and fast at step 5; robot 0 is at step 4.
    other.send(&[0], &gnn(3, 1, 1, 3.0)).unwrap();
    other.send(&[0], &gnn(5, 1, 1, 5.0)).unwrap();
    other.send(&[0], &gnn(4, 1, 1, 4.0)).unwrap();
    hood.begin_step(4);
    let got = hood.exchange(&[1], gnn(4, 1, 0, 0.0)).unwrap();
    assert_eq!(got, vec![gnn(4, 1, 1, 4.0)]);
    assert_eq!(hood.timing().late, 1);
    hood.begin_step(5);
    let got = hood.exchange(&[1], gnn(5, 1, 0, 0.0)).unwrap();
    assert_eq!(got, vec![gnn(5, 1, 1, 5.0)]);
}

#[test]
fn with_every_link_lost_the_robot_decides_alone_until_it_hears_again() {
    let net = InProcessNet::new();
    let mut other = net.radio(1);
    let deadline = Duration::from_millis(30);
    let mut hood = Neighbourhood::new(Box::new(net.radio(0)), deadline).with_lost_links(Some(2));
    // Two steps with robot 1 in range and silent: each waits out the deadline.
    for step in 0..2 {
        hood.begin_step(step);
        assert!(!hood.timing().alone, "step {step}");
        let waited = Instant::now();
        hood.exchange(&[1], gnn(step, 1, 0, 0.0)).unwrap();
        assert!(
            waited.elapsed() >= deadline,
            "step {step} waited for robot 1"
        );
    }
    hood.begin_step(2);
    assert!(hood.timing().alone);
    // Alone, it takes what has arrived without waiting; a message heard ends it.
    other.send(&[0], &gnn(2, 1, 1, 2.0)).unwrap();
    assert_eq!(
        hood.exchange(&[1], gnn(2, 1, 0, 0.0)).unwrap(),
        vec![gnn(2, 1, 1, 2.0)]
    );
    hood.begin_step(3);
    assert!(!hood.timing().alone);
}

#[test]
fn on_a_team_clock_no_exchange_waits_past_its_slot() {
    let net = InProcessNet::new();
    let _silent = net.radio(1);
    let epoch = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_millis() as u64;
    let clock = TeamClock::new(epoch, Duration::from_millis(40), 0.1).unwrap();
    let slot = clock.slot_at(std::time::SystemTime::now()).unwrap();
    let hop_deadline = Duration::from_secs(5);
    let mut hood = Neighbourhood::new(Box::new(net.radio(0)), hop_deadline).with_team_clock(clock);
    hood.begin_step(slot);
    let waited = Instant::now();
    assert!(
        hood.exchange(&[1], gnn(slot, 1, 0, 0.0))
            .unwrap()
            .is_empty()
    );
    assert!(
        waited.elapsed() < hop_deadline,
        "the exchange ended with its 40 ms slot, not at the hop deadline"
    );
    // A slot already over: nothing is waited for.
    hood.begin_step(slot.saturating_sub(2));
    let waited = Instant::now();
    hood.exchange(&[1], gnn(slot.saturating_sub(2), 1, 0, 0.0))
        .unwrap();
    assert!(waited.elapsed() < hop_deadline);
}

#[test]
fn a_silent_neighbour_is_waited_for_once_per_step() {
    let net = InProcessNet::new();
    let mut talker = net.radio(2);
    let _silent = net.radio(1);
    let mut hood = Neighbourhood::new(Box::new(net.radio(0)), Duration::from_millis(20));
    hood.begin_step(0);
    talker.send(&[0], &gnn(0, 1, 2, 1.0)).unwrap();
    talker.send(&[0], &gnn(0, 2, 2, 2.0)).unwrap();
    let first = hood.exchange(&[1, 2], gnn(0, 1, 0, 0.0)).unwrap();
    assert_eq!(first, vec![gnn(0, 1, 2, 1.0)]);
    let second = hood.exchange(&[1, 2], gnn(0, 2, 0, 0.0)).unwrap();
    assert_eq!(second, vec![gnn(0, 2, 2, 2.0)]);
    // Robot 1 was never heard from: its miss is a first contact, counted apart.
    assert_eq!(
        (hood.timing().missed, hood.timing().first_contacts_missed),
        (0, 1)
    );
    hood.begin_step(1);
    assert_eq!(hood.timing().missed, 0);
    // Both silent now: robot 2 was heard before, robot 1's first contact missed already.
    hood.exchange(&[1, 2], gnn(1, 1, 0, 0.0)).unwrap();
    assert_eq!(
        (hood.timing().missed, hood.timing().first_contacts_missed),
        (2, 0)
    );
}
