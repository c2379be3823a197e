//! The vendored iceoryx2's port ids (patch 3, `vendor/README.md`): made without reading
//! `/proc/self/status` each time, they must still be what upstream's are, this process's
//! host pid and a creation time beside a counter, and never repeat.

use iceoryx2::unique_id_generator::unique_system_id::UniqueSystemId;
use std::collections::HashSet;
use wire::{RunName, cleanup_run, open_gnn_inbox};

/// This process's pid on the host, as Linux states it (the first of `NSpid`).
fn host_pid() -> u32 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    let line = status
        .lines()
        .find_map(|l| l.strip_prefix("NSpid:"))
        .expect("an NSpid line");
    line.split_whitespace()
        .next()
        .and_then(|p| p.parse().ok())
        .expect("a pid")
}

#[test]
fn port_ids_name_this_process_and_never_repeat() {
    let run = RunName::new(&format!("portids{}", std::process::id())).unwrap();
    let node = run.node("ids").unwrap();
    let mut ids = HashSet::new();
    let mut ports = Vec::new();
    for robot in 0..4 {
        let inbox = open_gnn_inbox(&node, &run, robot).unwrap();
        for _ in 0..2 {
            let publisher = inbox.publisher_builder().create().unwrap();
            let subscriber = inbox.subscriber_builder().create().unwrap();
            for id in [publisher.id().value(), subscriber.id().value()] {
                let id = UniqueSystemId::from(id);
                assert_eq!(id.pid().value() as u32, host_pid(), "{id:?}");
                assert!(ids.insert(id), "{id:?} twice");
            }
            ports.push((publisher, subscriber));
        }
    }
    drop((ports, node));
    cleanup_run(&run).unwrap();
}
