//! One hop, three ways, in one run: the one-way latency of a message between two processes
//! on this host, through the robot's own radio (`IpcRadio`: an iceoryx2 inbox and a
//! datagram doorbell), through plain iceoryx2 publish-subscribe with an event (as
//! iceoryx2's own `publish_subscribe_with_event` example does it), and through zenoh peers
//! on loopback.
//!
//! ```sh
//! cargo build --release --workspace --examples
//! target/release/examples/hop_latency [--messages 2000] [--rounds 10] [--gap-us 500] [--out docs/hop-latency.json]
//! ```
//!
//! The ways take turns, `--rounds` rounds of each (the machine's load drifts over a run;
//! turns share it alike). The parent sends, the child (this program again, `echo WAY RUN`)
//! receives. Every message
//! carries its send time on `CLOCK_MONOTONIC`, which both processes share; the child takes
//! the difference when it has the message in hand and prints the samples. The receiver is
//! idle between messages (`--gap-us` apart): this is the floor a hop costs, not a loaded
//! team's.

use hdrhistogram::Histogram;
use iceoryx2::prelude::*;
use robot_node::Radio;
use robot_node::ipc::{Links, connect_radio};
use std::error::Error;
use std::io::{BufRead, Write};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tracking::{GnnMessage, MessageKind, NeighbourMessage};
use wire::{RunName, cleanup_run, monotonic_ns, quiet_iceoryx_log};

const WAYS: [&str; 3] = ["radio", "iceoryx2", "zenoh"];
const PARENT: u32 = 0;
const CHILD: u32 = 1;

type Result<T> = std::result::Result<T, Box<dyn Error>>;

fn main() -> Result<()> {
    quiet_iceoryx_log();
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("echo") {
        return echo(&args[2], &RunName::new(&args[3])?, args[4].parse()?);
    }
    let flag = |name: &str, default: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1).cloned())
            .unwrap_or_else(|| default.to_owned())
    };
    let messages: u64 = flag("--messages", "2000").parse()?;
    let rounds: u64 = flag("--rounds", "10").parse::<u64>()?.max(1);
    let gap = Duration::from_micros(flag("--gap-us", "500").parse()?);
    let out = flag("--out", "docs/hop-latency.json");
    let mut report = serde_json::Map::new();
    let mut pooled: Vec<Vec<u64>> = vec![Vec::new(); WAYS.len()];
    for round in 0..rounds {
        for (way, samples) in WAYS.iter().zip(&mut pooled) {
            let run = RunName::new(&format!("hop{}{way}{round}", std::process::id()))?;
            let measured = measure(way, &run, messages / rounds, gap);
            cleanup_run(&run)?;
            samples.extend(measured?);
        }
    }
    println!("way        p50 us   p99 us   max us   messages");
    for (way, samples) in WAYS.into_iter().zip(pooled) {
        let mut histogram = Histogram::<u64>::new(3)?;
        for ns in &samples {
            histogram.record(*ns)?;
        }
        let us = |q: f64| histogram.value_at_quantile(q) as f64 / 1000.0;
        let max = histogram.max() as f64 / 1000.0;
        println!(
            "{way:<10} {:>7.1} {:>8.1} {:>8.1}   {}",
            us(0.5),
            us(0.99),
            max,
            samples.len()
        );
        report.insert(
            way.to_owned(),
            serde_json::json!({"p50_us": us(0.5), "p99_us": us(0.99), "max_us": max,
                               "received": samples.len(), "sent": messages}),
        );
    }
    let radio = report["radio"]["p50_us"].as_f64().unwrap_or(f64::NAN);
    let plain = report["iceoryx2"]["p50_us"].as_f64().unwrap_or(f64::NAN);
    report.insert("radio_over_iceoryx2_p50".to_owned(), (radio / plain).into());
    report.insert("gap_us".to_owned(), (gap.as_micros() as u64).into());
    std::fs::write(&out, serde_json::to_string_pretty(&report)? + "\n")?;
    println!(
        "radio / plain iceoryx2 at p50: {:.2}x ({out})",
        radio / plain
    );
    Ok(())
}

/// Starts the child for `way`, sends it `messages` stamped messages `gap` apart, and returns
/// the one-way latencies it measured, in nanoseconds.
fn measure(way: &str, run: &RunName, messages: u64, gap: Duration) -> Result<Vec<u64>> {
    let port = free_port()?;
    let mut child = Command::new(std::env::current_exe()?)
        .args(["echo", way, run.as_str(), &port.to_string()])
        .stdout(Stdio::piped())
        .spawn()?;
    let mut lines = std::io::BufReader::new(child.stdout.take().ok_or("no stdout")?).lines();
    let ready = lines.next().ok_or("the child ended")??;
    if ready != "ready" {
        return Err(format!("the child said {ready:?}").into());
    }
    let mut send = sender(way, run, port)?;
    // A few unmeasured messages open every route and link.
    for i in 0..messages + 50 {
        send(i < 50)?;
        std::thread::sleep(gap);
    }
    drop(send);
    let samples = lines.next().ok_or("no samples")??;
    child.wait()?;
    Ok(serde_json::from_str(&samples)?)
}

/// A port no one listens on, for the zenoh child.
fn free_port() -> Result<u16> {
    Ok(std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port())
}

/// The parent's side of `way`: a closure sending one stamped message (`warm`: not measured).
fn sender(way: &str, run: &RunName, port: u16) -> Result<Box<dyn FnMut(bool) -> Result<()>>> {
    match way {
        "radio" => {
            let links = Links {
                peers: vec![CHILD],
                kind: MessageKind::Gnn,
            };
            let mut radio = connect_radio(run, PARENT, Some(&links))?;
            Ok(Box::new(move |warm| {
                let message = NeighbourMessage::Gnn(GnnMessage {
                    step: monotonic_ns(),
                    layer: 0,
                    hop: u16::from(warm),
                    sender: PARENT,
                    degree: 1,
                    vector: vec![0.0; 32],
                });
                radio.send(&[CHILD], &message)?;
                Ok(())
            }))
        }
        "iceoryx2" => {
            let node = NodeBuilder::new().create::<ipc::Service>()?;
            let (data, event) = plain_services(&node, run)?;
            let publisher = data.publisher_builder().create()?;
            let notifier = event.notifier_builder().create()?;
            Ok(Box::new(move |warm| {
                let _keep = &node;
                publisher.send_copy([monotonic_ns(), u64::from(warm)])?;
                notifier.notify()?;
                Ok(())
            }))
        }
        _ => {
            let endpoints = wire::zenoh::ZenohEndpoints {
                connect: vec![format!("tcp/127.0.0.1:{port}")],
                ..Default::default()
            };
            let session = wire::zenoh::open_session(&endpoints)?;
            let publisher = zenoh::Wait::wait(session.declare_publisher(key(run)))
                .map_err(|e| e.to_string())?;
            Ok(Box::new(move |warm| {
                let _keep = &session;
                let mut bytes = monotonic_ns().to_le_bytes().to_vec();
                bytes.push(u8::from(warm));
                zenoh::Wait::wait(publisher.put(bytes)).map_err(|e| e.to_string())?;
                Ok(())
            }))
        }
    }
}

type PlainData =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, [u64; 2], ()>;
type PlainEvent = iceoryx2::service::port_factory::event::PortFactory<ipc::Service>;

fn plain_services(node: &Node<ipc::Service>, run: &RunName) -> Result<(PlainData, PlainEvent)> {
    let data = node
        .service_builder(&format!("hop/{run}/data").as_str().try_into()?)
        .publish_subscribe::<[u64; 2]>()
        .open_or_create()?;
    let event = node
        .service_builder(&format!("hop/{run}/event").as_str().try_into()?)
        .event()
        .open_or_create()?;
    Ok((data, event))
}

fn key(run: &RunName) -> String {
    format!("hop/{run}")
}

/// The child: receives until a quiet second, then prints the measured samples as JSON.
fn echo(way: &str, run: &RunName, port: u16) -> Result<()> {
    let mut samples: Vec<u64> = Vec::new();
    let mut take = |sent_ns: u64, warm: bool| {
        let now = monotonic_ns();
        if !warm {
            samples.push(now.saturating_sub(sent_ns));
        }
    };
    let ready = || -> Result<()> {
        println!("ready");
        std::io::stdout().flush()?;
        Ok(())
    };
    let quiet = Duration::from_secs(1);
    match way {
        "radio" => {
            // The child only receives: its inbox is all it needs.
            let mut radio = connect_radio(run, CHILD, None)?;
            ready()?;
            let mut inbox = Vec::new();
            loop {
                inbox.clear();
                radio.receive(Instant::now() + quiet, &mut inbox)?;
                if inbox.is_empty() {
                    break;
                }
                for m in &inbox {
                    if let NeighbourMessage::Gnn(g) = m {
                        take(g.step, g.hop == 1);
                    }
                }
            }
        }
        "iceoryx2" => {
            let node = NodeBuilder::new().create::<ipc::Service>()?;
            let (data, event) = plain_services(&node, run)?;
            let subscriber = data.subscriber_builder().create()?;
            let listener = event.listener_builder().create()?;
            ready()?;
            loop {
                if listener.timed_wait(|_| {}, quiet)? == 0 {
                    break;
                }
                while let Some(sample) = subscriber.receive()? {
                    let [sent, warm] = *sample;
                    take(sent, warm == 1);
                }
            }
        }
        _ => {
            let endpoints = wire::zenoh::ZenohEndpoints {
                listen: vec![format!("tcp/127.0.0.1:{port}")],
                ..Default::default()
            };
            let session = wire::zenoh::open_session(&endpoints)?;
            // Measured in zenoh's callback, where an application has the sample in hand.
            let (tx, rx) = std::sync::mpsc::channel::<(u64, bool)>();
            let _subscriber = zenoh::Wait::wait(session.declare_subscriber(key(run)).callback(
                move |sample| {
                    let now = monotonic_ns();
                    let bytes = sample.payload().to_bytes();
                    if bytes.len() == 9 {
                        let sent = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes"));
                        let _ = tx.send((now.saturating_sub(sent), bytes[8] == 1));
                    }
                },
            ))
            .map_err(|e| e.to_string())?;
            ready()?;
            while let Ok((latency, warm)) = rx.recv_timeout(quiet) {
                if !warm {
                    samples.push(latency);
                }
            }
        }
    }
    println!("{}", serde_json::to_string(&samples)?);
    Ok(())
}
