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
//! Then two designs not taken, timed the same way: an outbox per robot that neighbours
//! subscribe to, and a blackboard per robot that neighbours read.

use iceoryx2::node::Node;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::ZeroCopySend;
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
    let all = parts.waker + parts.inbox_service + parts.publisher + send + receive;
    println!(
        "a link in all, with its first message: {:.1}",
        per_link(all)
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
    let all = service_time + subscriber_time + send + receive;
    println!(
        "a link in all, with its first message: {:.1} (and a waker)",
        per_link(all)
    );
    blackboard(run, links)
}

/// A blackboard value: one layer's message, at most [`GNN_INITIAL_VECTOR`] values (a
/// blackboard's values have a fixed size).
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
struct Slot {
    header: WireGnnHeader,
    len: u32,
    values: [f32; GNN_INITIAL_VECTOR],
}

/// The third design: every robot writes its messages, one key per layer, into a
/// blackboard of its own, made at start-up, and a robot links to a neighbour by opening the
/// neighbour's blackboard and making a reader. No port per pair on the writer's side, no
/// connection, no data segment per link; the latest value per key only.
fn blackboard(run: &RunName, links: u32) -> Result<(), Box<dyn Error>> {
    let owner = run.node("bb-owner")?;
    let receiver = run.node("bb-receiver")?;
    let name = |i: u32| {
        iceoryx2::prelude::ServiceName::new(&format!("tt/{run}/robot/{i}/board"))
            .map_err(|e| format!("{e:?}"))
    };
    let empty = Slot {
        header: WireGnnHeader::default(),
        len: 0,
        values: [0.0; GNN_INITIAL_VECTOR],
    };
    let mut writers = Vec::new();
    let start = Instant::now();
    for i in 0..links {
        let service = owner
            .service_builder(&name(i)?)
            .blackboard_creator::<u32>()
            .max_readers(wire::MAX_ROBOTS)
            .max_nodes(wire::MAX_ROBOTS + 8)
            .add::<Slot>(0, empty)
            .add::<Slot>(1, empty)
            .add::<Slot>(2, empty)
            .add::<Slot>(3, empty)
            .create()?;
        let writer = service.writer_builder().create()?;
        let entry = writer.entry::<Slot>(&0)?;
        writers.push((service, writer, entry));
    }
    let made = start.elapsed();
    let (mut service_time, mut reader_time) = (Duration::ZERO, Duration::ZERO);
    let mut readers = Vec::new();
    for i in 0..links {
        let service = timed(&mut service_time, || {
            receiver
                .service_builder(&name(i)?)
                .blackboard_opener::<u32>()
                .max_readers(wire::MAX_ROBOTS)
                .max_nodes(wire::MAX_ROBOTS + 8)
                .open()
                .map_err(Box::<dyn Error>::from)
        })?;
        let (reader, entry) = timed(&mut reader_time, || -> Result<_, Box<dyn Error>> {
            let reader = service.reader_builder().create()?;
            let entry = reader.entry::<Slot>(&0)?;
            Ok((reader, entry))
        })?;
        readers.push((service, reader, entry));
    }
    let (mut send, mut receive) = (Duration::ZERO, Duration::ZERO);
    for ((_, _, writer), (_, _, reader)) in writers.iter().zip(&readers) {
        timed(&mut send, || {
            let mut slot = empty;
            slot.len = 64;
            slot.values[..64].fill(1.0);
            writer.update_with_copy(slot);
        });
        let got = timed(&mut receive, || reader.get());
        if got.len != 64 {
            return Err("a value written to a blackboard was not read".into());
        }
    }
    let per_link = |d: Duration| d.as_secs_f64() * 1e6 / f64::from(links);
    println!("a blackboard per robot instead, mean of {links} (us):");
    println!("  board and its writer, at start-up {:7.1}", per_link(made));
    println!(
        "  a link: board service opened      {:7.1}",
        per_link(service_time)
    );
    println!(
        "  a link: reader and its entry      {:7.1}",
        per_link(reader_time)
    );
    println!(
        "first message: write {:.1}, read {:.1}",
        per_link(send),
        per_link(receive)
    );
    let all = service_time + reader_time + send + receive;
    println!(
        "a link in all, with its first message: {:.1} (and a waker)",
        per_link(all)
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
