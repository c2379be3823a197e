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
    GNN_INITIAL_VECTOR, Ipc, RadioWaker, RadioWakes, RunName, WireGnnHeader, cleanup_run,
    open_existing_gnn_inbox, open_gnn_inbox, quiet_iceoryx_log, wait_readable,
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
    outbox(run, links)
}

/// The other design: every robot publishes once into an outbox of its own, made at start-up,
/// and a robot links to a neighbour by subscribing to the neighbour's outbox. Times the
/// link (the outbox service opened, a subscriber created) and the first message over it
/// (the publisher's send, which connects to the new subscriber, and the receive).
fn outbox(run: &RunName, links: u32) -> Result<(), Box<dyn Error>> {
    let owner = run.node("outbox-owner")?;
    let receiver = run.node("outbox-receiver")?;
    let name = |i: u32| {
        iceoryx2::prelude::ServiceName::new(&format!("tt/{run}/robot/{i}/outbox"))
            .map_err(|e| format!("{e:?}"))
    };
    let builder = |node: &Node<Ipc>, i: u32| -> Result<_, Box<dyn Error>> {
        Ok(node
            .service_builder(&name(i)?)
            .publish_subscribe::<[f32]>()
            .user_header::<WireGnnHeader>()
            .max_publishers(1)
            .max_subscribers(wire::MAX_ROBOTS)
            .max_nodes(wire::MAX_ROBOTS + 8)
            .subscriber_max_buffer_size(8)
            .history_size(4)
            .enable_safe_overflow(true))
    };
    let mut publishers = Vec::new();
    let start = Instant::now();
    for i in 0..links {
        let service = builder(&owner, i)?.create()?;
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(GNN_INITIAL_VECTOR)
            .create()?;
        publishers.push((service, publisher));
    }
    let made = start.elapsed();
    let (mut service_time, mut subscriber_time) = (Duration::ZERO, Duration::ZERO);
    let mut subscribers = Vec::new();
    for i in 0..links {
        let service = timed(&mut service_time, || {
            builder(&receiver, i)?
                .open()
                .map_err(Box::<dyn Error>::from)
        })?;
        let subscriber = timed(&mut subscriber_time, || {
            service.subscriber_builder().create()
        })?;
        subscribers.push((service, subscriber));
    }
    let (mut send, mut receive) = (Duration::ZERO, Duration::ZERO);
    for ((_, publisher), (_, subscriber)) in publishers.iter().zip(&subscribers) {
        timed(&mut send, || -> Result<(), Box<dyn Error>> {
            publisher
                .loan_slice_uninit(64)?
                .write_from_fn(|_| 1.0)
                .send()?;
            Ok(())
        })?;
        let got = timed(&mut receive, || subscriber.receive())?;
        if got.is_none() {
            return Err("a message sent into an outbox did not arrive".into());
        }
    }
    let per_link = |d: Duration| d.as_secs_f64() * 1e6 / f64::from(links);
    println!("an outbox per robot instead, mean of {links} (us):");
    println!(
        "  outbox and its publisher, at start-up {:7.1}",
        per_link(made)
    );
    println!(
        "  a link: outbox service opened         {:7.1}",
        per_link(service_time)
    );
    println!(
        "  a link: subscriber                    {:7.1}",
        per_link(subscriber_time)
    );
    println!(
        "first message: send {:.1}, receive {:.1}",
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
        inbox
            .publisher_builder()
            .initial_max_slice_len(GNN_INITIAL_VECTOR)
            .create()
    })?;
    Ok((waker, publisher))
}
