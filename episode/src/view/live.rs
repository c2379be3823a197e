//! The live view: a Foxglove WebSocket server on a thread of its own, fed the steps as they
//! are played.
//!
//! The episode only hands each step over a bounded queue ([`LiveView::publish`] never
//! blocks and never waits for a client); the server's thread builds the messages
//! ([`StepView`]), only those some client subscribed to, and sends them. If that thread is
//! [`BACKLOG`] steps behind, steps are left out of the view; a client that reads too slowly
//! loses messages in the server's per-client backlog. Either way the view loses steps, never
//! the team its time.

use super::{StepView, Topic, channels};
use crate::StepRecord;
use foxglove::{Context, PartialMetadata, RawChannel};
use std::net::SocketAddr;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;
use tokio::sync::mpsc;

/// Steps queued for the server's thread at most.
pub const BACKLOG: usize = 64;

/// How long the server stays up after the last step, so that connected viewers receive it.
const LINGER: Duration = Duration::from_millis(200);

/// How long the server's shutdown may wait for its clients before it drops them.
const SHUTDOWN: Duration = Duration::from_secs(1);

/// Why the live view could not start.
#[derive(Debug, thiserror::Error)]
pub enum LiveViewError {
    #[error("cannot serve the Foxglove live view on {address}: {message}")]
    Start {
        address: SocketAddr,
        message: String,
    },
}

/// A running live view.
pub struct LiveView {
    steps: Option<mpsc::Sender<Queued>>,
    thread: Option<JoinHandle<()>>,
    address: SocketAddr,
    /// Steps not queued because the server's thread was [`BACKLOG`] steps behind.
    dropped: u64,
    /// Targets covered and greedy's, summed over the steps published so far.
    totals: (u64, u64),
}

/// A step for the server's thread, with the episode's totals before it: a step left out of
/// the queue still counts in the episode's ratio.
struct Queued {
    step: StepRecord,
    totals_before: (u64, u64),
}

impl LiveView {
    /// Starts serving on `address` (port 0: one the system picks) and returns once the server
    /// listens.
    pub fn start(address: SocketAddr) -> Result<LiveView, LiveViewError> {
        let fail = |message: String| LiveViewError::Start { address, message };
        let (steps, queue) = mpsc::channel(BACKLOG);
        let (bound_tx, bound_rx) = std::sync::mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("foxglove".to_owned())
            .spawn(move || serve(address, queue, bound_tx))
            .map_err(|e| fail(e.to_string()))?;
        match bound_rx.recv() {
            Ok(Ok(bound)) => Ok(LiveView {
                steps: Some(steps),
                thread: Some(thread),
                address: bound,
                dropped: 0,
                totals: (0, 0),
            }),
            Ok(Err(message)) => {
                let _ = thread.join();
                Err(fail(message))
            }
            Err(_) => {
                let _ = thread.join();
                Err(fail(
                    "the server's thread ended before it listened".to_owned(),
                ))
            }
        }
    }

    /// The address the server listens on.
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// Queues `step` for the viewers; drops it if the server is [`BACKLOG`] steps behind.
    pub fn publish(&mut self, step: &StepRecord) {
        let Some(steps) = &self.steps else { return };
        let totals_before = self.totals;
        self.totals.0 += step.covered as u64;
        self.totals.1 += step.greedy_covered as u64;
        let queued = Queued {
            step: step.clone(),
            totals_before,
        };
        if steps.try_send(queued).is_err() {
            self.dropped += 1;
            tracing::debug!(step = step.step, "the live view is behind: step dropped");
        }
    }

    /// Sends what is queued, then stops the server.
    pub fn finish(&mut self) {
        self.steps = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
        let dropped = std::mem::take(&mut self.dropped);
        if dropped > 0 {
            tracing::warn!(dropped, "the live view fell behind and left steps out");
        }
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        self.finish();
    }
}

/// The server's thread: listens, says where (or why not) on `bound`, then publishes every
/// step from `queue` until it closes.
fn serve(
    address: SocketAddr,
    mut queue: mpsc::Receiver<Queued>,
    bound: std::sync::mpsc::Sender<Result<SocketAddr, String>>,
) {
    let runtime = match tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
    {
        Ok(runtime) => runtime,
        Err(e) => {
            let _ = bound.send(Err(e.to_string()));
            return;
        }
    };
    runtime.block_on(async move {
        let context = Context::new();
        let topics = match open_channels(&context) {
            Ok(topics) => topics,
            Err(message) => {
                let _ = bound.send(Err(message));
                return;
            }
        };
        // Viewers connect to the bridge, which speaks both subprotocols; the SDK's server
        // listens on loopback behind it.
        let listener = match tokio::net::TcpListener::bind(address).await {
            Ok(listener) => listener,
            Err(e) => {
                let _ = bound.send(Err(e.to_string()));
                return;
            }
        };
        let server = context
            .websocket_server()
            .name("world-sim")
            .bind("127.0.0.1", 0)
            .tokio_runtime(&tokio::runtime::Handle::current())
            .start()
            .await;
        let (server, listening) = match (server, listener.local_addr()) {
            (Ok(server), Ok(listening)) => (server, listening),
            (Err(e), _) => {
                let _ = bound.send(Err(e.to_string()));
                return;
            }
            (_, Err(e)) => {
                let _ = bound.send(Err(e.to_string()));
                return;
            }
        };
        let behind = SocketAddr::from(([127, 0, 0, 1], server.port()));
        let bridge = tokio::spawn(super::subprotocol::bridge(listener, behind));
        let _ = bound.send(Ok(listening));
        let mut view = StepView::default();
        while let Some(Queued {
            step,
            totals_before,
        }) = queue.recv().await
        {
            view.set_totals(totals_before);
            for m in view.messages(&step, |t: Topic| topics[t as usize].has_sinks()) {
                let meta = PartialMetadata {
                    log_time: Some(m.log_time),
                };
                topics[m.topic as usize].log_with_meta(&m.data, meta);
            }
        }
        if server.client_count() > 0 {
            tokio::time::sleep(LINGER).await;
        }
        // A client that stopped reading must not hold world-sim's exit.
        let _ = tokio::time::timeout(SHUTDOWN, server.stop().wait()).await;
        bridge.abort();
    });
}

/// The view's channels on `context`, indexed by [`Topic`].
fn open_channels(context: &Arc<Context>) -> Result<Vec<Arc<RawChannel>>, String> {
    channels()
        .into_iter()
        .map(|c| {
            context
                .channel_builder(c.topic)
                .message_encoding(c.message_encoding)
                .schema(c.schema)
                .build_raw()
                .map_err(|e| format!("channel {}: {e}", c.topic))
        })
        .collect()
}
