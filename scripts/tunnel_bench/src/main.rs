//! Round trip of a 161-byte message (the shipped GNN's larger neighbour message) between two
//! iceoryx2 domains on this machine, two ways:
//!
//! - tunnel: each domain has an `iceoryx2-link` tunnel over a zenoh carrier (peer sessions
//!   on loopback), and the two applications talk plain iceoryx2 (publish-subscribe plus an
//!   event to wake the other side), the tunnels relaying both;
//! - direct: the two applications put and subscribe on zenoh themselves, as the project's
//!   `ZenohRadio` does.
//!
//! Prints p50/p90/p99 of the round trip in microseconds for each, `ROUNDS` round trips after
//! `WARMUP`. A project of its own, outside the workspace (the carrier builds zenoh with TLS,
//! QUIC and more):
//!
//!     cd scripts/tunnel_bench && cargo run --release

use iceoryx2::config::Config;
use iceoryx2::prelude::*;
use iceoryx2_integrations_zenoh_link_carrier::ZenohCarrier;
use iceoryx2_link::Link;
use iceoryx2_link_tunnel::Tunnel;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use zenoh::Wait;

const ROUNDS: usize = 1000;
const WARMUP: usize = 200;
type Payload = [u8; 161];

fn domain(name: &str) -> Config {
    let mut config = Config::default();
    config.global.prefix = FileName::new(format!("tb.{name}.").as_bytes()).unwrap();
    config
        .global
        .set_root_path(&Path::new(format!("/dev/shm/iceoryx2/tb-{name}/").as_bytes()).unwrap());
    config
}

fn session(listen: &str, connect: Option<&str>) -> zenoh::Session {
    let mut c = zenoh::Config::default();
    c.insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    c.insert_json5("listen/endpoints", &format!("[\"{listen}\"]"))
        .unwrap();
    if let Some(e) = connect {
        c.insert_json5("connect/endpoints", &format!("[\"{e}\"]"))
            .unwrap();
    }
    zenoh::open(c).wait().unwrap()
}

fn locator(s: &zenoh::Session) -> String {
    s.info().locators().wait()[0].to_string()
}

/// A tunnel of `config`'s domain over `session`, driven reactively until `stop`.
fn tunnel(
    config: Config,
    session: zenoh::Session,
    stop: Arc<AtomicBool>,
    poll: Duration,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let node = NodeBuilder::new()
            .config(&config)
            .create::<ipc::Service>()
            .unwrap();
        let carrier = ZenohCarrier::open(session).unwrap();
        let mut link = Link::new(node, Tunnel::new(carrier, &config));
        let listener = link.listener().unwrap();
        // Discovery lists the domain's services (files); it runs every 100 ms, the
        // propagation of samples and events at every wake-up.
        let mut discovered = Instant::now() - Duration::from_secs(1);
        while !stop.load(Ordering::Relaxed) {
            let _ = listener.timed_wait(|_| {}, poll);
            if discovered.elapsed() >= Duration::from_millis(100) {
                let _ = link.discover();
                discovered = Instant::now();
            }
            let _ = link.propagate();
        }
    })
}

/// One side of the iceoryx2 ping-pong in `config`'s domain: sends on `out`, answers on `inp`.
struct Side {
    publisher: iceoryx2::port::publisher::Publisher<ipc::Service, Payload, ()>,
    subscriber: iceoryx2::port::subscriber::Subscriber<ipc::Service, Payload, ()>,
    notifier: iceoryx2::port::notifier::Notifier<ipc::Service>,
    listener: iceoryx2::port::listener::Listener<ipc::Service>,
    _node: Node<ipc::Service>,
}

impl Side {
    fn new(config: &Config, out: &str, inp: &str) -> Side {
        let node = NodeBuilder::new()
            .config(config)
            .create::<ipc::Service>()
            .unwrap();
        let pubsub = |name: &str| {
            node.service_builder(&ServiceName::new(name).unwrap())
                .publish_subscribe::<Payload>()
                .open_or_create()
                .unwrap()
        };
        let event = |name: &str| {
            node.service_builder(&ServiceName::new(&format!("{name}-wake")).unwrap())
                .event()
                .open_or_create()
                .unwrap()
        };
        Side {
            publisher: pubsub(out).publisher_builder().create().unwrap(),
            subscriber: pubsub(inp).subscriber_builder().create().unwrap(),
            notifier: event(out).notifier_builder().create().unwrap(),
            listener: event(inp).listener_builder().create().unwrap(),
            _node: node,
        }
    }

    fn send(&self, v: u8) {
        self.publisher.send_copy([v; 161]).unwrap();
        self.notifier.notify().unwrap();
    }

    /// Waits for a message, at most `timeout`.
    fn receive(&self, timeout: Duration) -> Option<u8> {
        let until = Instant::now() + timeout;
        loop {
            if let Some(s) = self.subscriber.receive().unwrap() {
                return Some(s.payload()[0]);
            }
            let now = Instant::now();
            if now >= until {
                return None;
            }
            let _ = self
                .listener
                .timed_wait(|_| {}, (until - now).min(Duration::from_micros(50)));
        }
    }
}

fn percentiles(mut us: Vec<f64>) -> String {
    us.sort_by(f64::total_cmp);
    let at = |q: f64| us[((us.len() - 1) as f64 * q) as usize];
    format!(
        "p50 {:.0} us, p90 {:.0} us, p99 {:.0} us ({} round trips)",
        at(0.5),
        at(0.9),
        at(0.99),
        us.len()
    )
}

fn through_tunnels(poll: Duration) -> String {
    let (a, b) = (domain("a"), domain("b"));
    let stop = Arc::new(AtomicBool::new(false));
    let sa = session("tcp/127.0.0.1:0", None);
    let sb = session("tcp/127.0.0.1:0", Some(&locator(&sa)));
    let ta = tunnel(a.clone(), sa, stop.clone(), poll);
    let tb = tunnel(b.clone(), sb, stop.clone(), poll);
    let pong_stop = stop.clone();
    let pong = std::thread::spawn(move || {
        let side = Side::new(&b, "pong", "ping");
        while !pong_stop.load(Ordering::Relaxed) {
            if let Some(v) = side.receive(Duration::from_millis(50)) {
                side.send(v);
            }
        }
    });
    let side = Side::new(&a, "ping", "pong");
    // Until the tunnels have mirrored both services, pings are lost.
    let start = Instant::now();
    loop {
        side.send(0);
        if side.receive(Duration::from_millis(100)).is_some() {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the tunnels never connected"
        );
    }
    while side.receive(Duration::from_millis(200)).is_some() {}
    let mut us = Vec::new();
    for i in 0..ROUNDS + WARMUP {
        let t = Instant::now();
        side.send((i % 200) as u8 + 1);
        loop {
            match side.receive(Duration::from_secs(2)) {
                Some(v) if v == (i % 200) as u8 + 1 => break,
                Some(_) => continue,
                None => panic!("round trip {i} lost"),
            }
        }
        if i >= WARMUP {
            us.push(t.elapsed().as_nanos() as f64 / 1000.0);
        }
    }
    stop.store(true, Ordering::Relaxed);
    for t in [pong, ta, tb] {
        t.join().unwrap();
    }
    percentiles(us)
}

fn direct() -> String {
    let sa = session("tcp/127.0.0.1:0", None);
    let sb = session("tcp/127.0.0.1:0", Some(&locator(&sa)));
    let stop = Arc::new(AtomicBool::new(false));
    let pong_stop = stop.clone();
    let pong = std::thread::spawn(move || {
        let sub = sb.declare_subscriber("tb/ping").wait().unwrap();
        let publisher = sb.declare_publisher("tb/pong").wait().unwrap();
        while !pong_stop.load(Ordering::Relaxed) {
            if let Ok(Some(s)) = sub.recv_timeout(Duration::from_millis(50)) {
                publisher.put(s.payload().clone()).wait().unwrap();
            }
        }
    });
    let sub = sa.declare_subscriber("tb/pong").wait().unwrap();
    let publisher = sa.declare_publisher("tb/ping").wait().unwrap();
    while !publisher.matching_status().wait().unwrap().matching() {
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(300));
    let mut us = Vec::new();
    for i in 0..ROUNDS + WARMUP {
        let t = Instant::now();
        publisher.put(vec![(i % 200) as u8; 161]).wait().unwrap();
        sub.recv_timeout(Duration::from_secs(2))
            .unwrap()
            .expect("a pong");
        if i >= WARMUP {
            us.push(t.elapsed().as_nanos() as f64 / 1000.0);
        }
    }
    stop.store(true, Ordering::Relaxed);
    pong.join().unwrap();
    percentiles(us)
}

fn main() {
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
    for round in 1..=1 {
        println!("round {round} direct zenoh: {}", direct());
        for poll_us in [1_000, 100] {
            let poll = Duration::from_micros(poll_us);
            println!(
                "round {round} iceoryx2 over the zenoh tunnel, tunnels woken at most every {poll_us} us: {}",
                through_tunnels(poll)
            );
        }
    }
}
