//! The team spread over simulated hosts: each host its own iceoryx2 domain, the hosts joined
//! by a zenoh router on loopback. The design's invariant holds over the network as on one
//! host (the same actions as one batched forward, logits within 1e-4, no robot missing),
//! robots of different hosts share no iceoryx2 resource, and a robot already on the network
//! cannot be started twice.

use crate::common;

use common::{
    HOST, Setup, Team, assert_bundle_matches_batched, assert_gnn_matches_batched, assert_no_files,
    check_against_planner, run_name,
};
use std::process::Command;
use std::time::Duration;
use wire::{Hosts, cleanup_run, live_nodes, services};

#[test]
fn gnn_over_two_hosts_equals_the_batched_forward() {
    assert_gnn_matches_batched("gnn-2hosts", 8, 2, 30, 12);
}

/// The wire follows the network: a bundle whose second layer's exchange sends 300 values
/// (past the 128 a publisher first has room for, which the wire also used to cap), and
/// whose claims round sends as many values as a robot sees targets, runs over iceoryx2
/// within a host and zenoh between them, and the invariant holds.
#[test]
fn a_network_wider_than_any_shipped_one_equals_the_batched_forward_on_both_transports() {
    let shipped = models::default_bundle();
    let mut manifest = shipped.manifest().clone();
    manifest.architecture.filters = vec![300, 16];
    manifest.architecture.claims = Some(24);
    let device = burn::prelude::Device::flex();
    device.seed(5);
    let gnn = gnn::Gnn::new(&manifest.architecture, &device).unwrap();
    let bundle = gnn.to_bundle(manifest).unwrap();
    assert_eq!(bundle.manifest().architecture.widest_message(), 300);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("wide.bundle");
    bundle.save(&path).unwrap();
    assert_bundle_matches_batched("gnn-wide", Some(&path), 8, 2, 30, 12);
}

#[test]
fn gnn_with_every_robot_on_its_own_host_equals_the_batched_forward() {
    assert_gnn_matches_batched("gnn-8hosts", 8, 8, 30, 3);
}

#[test]
fn decent_over_three_hosts_equals_the_planner() {
    let run = run_name("decent-3hosts");
    let (robots, steps, seed) = (9, 30, 11);
    let setup = Setup {
        hosts: 3,
        ..Setup::decent(robots, steps, seed, 5_000)
    };
    let mut team = Team::start(&run, &setup);
    team.wait(Duration::from_secs(120));
    assert!(team.sim.wait().unwrap().success());
    let lines = team.lines();
    assert_eq!(lines.len(), steps as usize);
    assert!(check_against_planner(&lines, robots as usize, seed) > 0);
    let network: u32 = lines
        .iter()
        .flat_map(|l| &l.robots)
        .map(|r| r.sent.network)
        .sum();
    assert!(network > 0, "neighbour messages crossed hosts over zenoh");
    assert!(
        lines
            .iter()
            .all(|l| l.messages.network > 0 && l.messages.local > 0)
    );
    // A clean run leaves nothing by itself: every process tidies its host's domain on exit.
    assert_no_files(&run);
}

/// The robot id in a service name `tt/<run>/robot/<id>/...`, if it is a robot's.
fn robot_of(service: &str) -> Option<u32> {
    service.split('/').nth(3)?.parse().ok()
}

#[test]
fn robots_of_different_hosts_share_no_iceoryx2_resource() {
    let run = run_name("domains");
    let (robots, hosts) = (6, 3);
    // 1000 steps of 20 ms: the team must still be running when the checks below have read
    // every host's nodes and services and started a second robot 1, on a loaded machine too.
    let setup = Setup {
        hosts,
        period_ms: 20,
        ..Setup::decent(robots, 1000, 4, 5_000)
    };
    let mut team = Team::start(&run, &setup);
    team.wait_for_steps(10);
    let placement = Hosts::new(hosts).unwrap();
    for host in 0..hosts {
        let domain = run.on_host(host);
        let mut nodes = live_nodes(&domain).unwrap();
        nodes.sort();
        let mut expected: Vec<String> = (0..robots)
            .filter(|&i| placement.host_of(i) == host)
            .map(wire::robot_node_name)
            .collect();
        if host == wire::SIM_HOST {
            expected.push(wire::SIM_NODE.to_owned());
        }
        expected.sort();
        assert_eq!(nodes, expected, "the nodes of host {host}");
        let names = services(&domain).unwrap();
        assert!(!names.is_empty(), "host {host} has services");
        for name in &names {
            match robot_of(name) {
                Some(i) => assert_eq!(placement.host_of(i), host, "{name} on host {host}"),
                None => assert_eq!(host, wire::SIM_HOST, "{name}: a team service off host 0"),
            }
        }
    }

    // Robot 1 again, on its host: the network already has a live robot-1 in this run.
    let second = Command::new(HOST)
        .args(team.robot_args(1))
        .output()
        .unwrap();
    assert!(!second.status.success());
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert!(stderr.contains("robot-1"), "{stderr}");
    team.wait(Duration::from_secs(120));
    // The refused robot and every process of the team have exited: on every host the last
    // of them tidied the domain, leaving nothing.
    assert_no_files(&run);
    let _ = cleanup_run(&run);
}

#[test]
fn the_team_goes_on_when_the_router_or_a_robot_of_another_host_dies() {
    let run = run_name("deaths");
    let (robots, steps) = (6, 60);
    let setup = Setup {
        hosts: 2,
        period_ms: 20,
        ..Setup::decent(robots, steps, 6, 300)
    };
    let mut team = Team::start(&run, &setup);
    team.wait_for_steps(10);
    // The router goes: the peers it introduced keep their direct links.
    team.stop_router();
    team.wait_for_steps(20);
    // Robot 3 (host 1) is killed: the others decide with whom they still hear.
    team.robots[3].kill().unwrap();
    team.robots[3].wait().unwrap();
    team.wait(Duration::from_secs(120));
    assert!(team.sim.wait().unwrap().success());
    let lines = team.lines();
    assert_eq!(lines.len(), steps as usize);
    for line in &lines {
        let allowed: &[u32] = if line.step < 20 { &[] } else { &[3] };
        assert!(
            line.missing.iter().all(|m| allowed.contains(m)),
            "step {}: missing {:?}",
            line.step,
            line.missing
        );
    }
    assert_eq!(
        lines.last().unwrap().missing,
        [3],
        "robot 3 is reported missing"
    );
    let late = &lines[lines.len() - 1];
    assert!(
        late.messages.network > 0,
        "the other host is still reached over zenoh"
    );
    // Every process of the team has exited (`team.wait`): the robots left on host 1 removed
    // the killed robot 3's files as the last of them tidied the domain.
    assert_no_files(&run);
    let _ = cleanup_run(&run);
}

#[test]
fn a_robot_of_another_host_restarted_after_a_push_is_handed_the_teams_weights() {
    let run = run_name("handover");
    let robots = 6;
    // 1000 steps of 20 ms: the push must reach the robots of the other host while the team
    // runs; with a 4 s episode it once ended with 5 of 6 robots holding the new version.
    let setup = Setup {
        robots,
        steps: 1000,
        seed: 5,
        deadline_ms: 5_000,
        period_ms: 20,
        policy: &["--policy", "gnn"],
        decisions: false,
        hosts: 2,
        wake_limit: 0,
        scenario: "paper",
    };
    let mut team = Team::start(&run, &setup);
    team.wait_for_steps(10);
    let network = team.network_session();
    let outcome = coordinator::push::push(&coordinator::push::Push {
        run: &run,
        bundle: &common::other_bundle(),
        version: Some(2),
        key: None,
        switch_at: None,
        timeout: Duration::from_secs(30),
        network: network.as_ref(),
    })
    .unwrap();
    let coordinator::push::PushOutcome::Switched { version: 2, step } = outcome else {
        panic!("the push was not taken: {outcome:?}");
    };
    // The pusher is gone: nothing but the team itself holds version 2 for robots on host 1.
    drop(network);
    team.wait_for_steps(step as usize + 3);
    let placement = Hosts::new(2).unwrap();
    let far = (0..robots)
        .find(|&i| placement.host_of(i) != wire::SIM_HOST)
        .expect("a robot off world-sim's host");
    let restarted = team.lines().len() as u64;
    team.restart(far as usize);
    team.wait(Duration::from_secs(120));
    let back: Vec<u32> = team
        .lines()
        .iter()
        .filter(|l| l.step > restarted)
        .filter_map(|l| l.robots.iter().find(|r| r.id == far))
        .map(|r| r.weights_version)
        .collect();
    assert!(!back.is_empty(), "robot {far} came back");
    assert!(
        back.iter().all(|&v| v == 2),
        "robot {far} after its restart: versions {back:?}"
    );
    // Every process of the team, the restarted robot included, has exited (`team.wait`):
    // the killed predecessor's files went with the last of its host to exit.
    assert_no_files(&run);
    let _ = cleanup_run(&run);
}
