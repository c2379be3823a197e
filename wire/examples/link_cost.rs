//! What opening a link to a neighbour costs, part by part: the CPU a robot spends the first
//! time it sends a neighbour a message (`robot-node/src/ipc/radio.rs` opens the same ports).
//!
//! ```sh
//! cargo build --release --workspace --examples
//! target/release/examples/link_cost 200
//! ```
//!
//! One process plays both sides: an owner creates N inboxes and binds N radio wake-ups (armed),
//! a sender opens a link to each, then sends one message over every link. Times are means per link.

use iceoryx2::node::Node;
use iceoryx2::port::publisher::Publisher;
use std::error::Error;
use std::time::{Duration, Instant};
use wire::{
    Ipc, RadioWaker, RadioWakes, RunName, WireGnnHeader, cleanup_run, open_existing_gnn_inbox,
    open_gnn_inbox, quiet_iceoryx_log, wait_readable,
};

type Link = (RadioWaker, Publisher<Ipc, [f32], WireGnnHeader>);

/// Time spent in each part of opening the links, summed over them.
#[derive(Default)]
struct Parts {
    waker: Duration,
    inbox_service: Duration,
    publisher: Duration,
}

fn timed<T>(total: &mut Duration, f: impl FnOnce() -> T) -> T {
    let start = Instant::now();
    let value = f();
    *total += start.elapsed();
    value
}

fn main() -> Result<(), Box<dyn Error>> {
    quiet_iceoryx_log();
    let links: u32 = match std::env::args().nth(1) {
        Some(n) => n.parse().map_err(|e| format!("links {n:?}: {e}"))?,
        None => 200,
    };
    let run = RunName::new(&format!("linkcost{}", std::process::id()))?;
    let result = measure(&run, links);
    cleanup_run(&run)?;
    result
}

fn measure(run: &RunName, links: u32) -> Result<(), Box<dyn Error>> {
    let owner = run.node("owner")?;
    let sender = run.node("sender")?;
    let mut inboxes = Vec::new();
    for i in 0..links {
        let inbox = open_gnn_inbox(&owner, run, i)?;
        let subscriber = inbox.subscriber_builder().create()?;
        let wakes = RadioWakes::bind(run, i)?;
        wakes.arm();
        inboxes.push((inbox, subscriber, wakes));
    }
    let own_wakes = RadioWakes::bind(run, links)?;
    let mut parts = Parts::default();
    let opened = (0..links)
        .map(|i| open_link(&sender, &own_wakes, run, i, &mut parts))
        .collect::<Result<Vec<Link>, _>>()?;
    let (mut send, mut receive) = (Duration::ZERO, Duration::ZERO);
    for ((waker, publisher), (_, subscriber, wakes)) in opened.iter().zip(&inboxes) {
        timed(&mut send, || -> Result<(), Box<dyn Error>> {
            publisher
                .loan_slice_uninit(64)?
                .write_from_fn(|_| 1.0)
                .send()?;
            waker.wake()?;
            Ok(())
        })?;
        wait_readable(
            [wakes.fd()],
            Instant::now() + Duration::from_secs(5),
            "wait",
        )?;
        wakes.clear()?;
        let got = timed(&mut receive, || subscriber.receive())?;
        if got.is_none() {
            return Err("a message sent over a new link did not arrive".into());
        }
    }
    let per_link = |d: Duration| d.as_secs_f64() * 1e6 / f64::from(links);
    println!("opening a link, mean of {links} (us):");
    println!("  neighbour's waker      {:7.1}", per_link(parts.waker));
    println!(
        "  inbox service          {:7.1}",
        per_link(parts.inbox_service)
    );
    println!("  publisher              {:7.1}", per_link(parts.publisher));
    println!(
        "first message: send + wake {:.1}, receive {:.1}",
        per_link(send),
        per_link(receive)
    );
    Ok(())
}

fn open_link(
    sender: &Node<Ipc>,
    own_wakes: &RadioWakes,
    run: &RunName,
    to: u32,
    parts: &mut Parts,
) -> Result<Link, Box<dyn Error>> {
    let waker = timed(&mut parts.waker, || own_wakes.waker(to))?;
    let inbox = timed(&mut parts.inbox_service, || {
        open_existing_gnn_inbox(sender, run, to)
    })?
    .ok_or("no inbox")?;
    let publisher = timed(&mut parts.publisher, || {
        inbox.publisher_builder().initial_max_slice_len(64).create()
    })?;
    Ok((waker, publisher))
}
