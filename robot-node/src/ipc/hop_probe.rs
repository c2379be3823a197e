//! This host's floor for one hop: the one-way latency of a GNN message through the robot's
//! own radio (an iceoryx2 inbox and its doorbell) to a receiver that is idle, blocked
//! waiting for it. With a robot's own compute it makes the floor a decision cannot beat on
//! this host; the launcher measures it after each run, on the machine the run used, and
//! states the run's decisions against it. `robot-node/examples/hop_latency.rs` compares the
//! same hop between two processes with plain iceoryx2 and zenoh.

use super::{IpcError, Links, connect_radio};
use crate::radio::{Radio, RadioError};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use tracking::{GnnMessage, MessageKind, NeighbourMessage};
use wire::RunName;

const SENDER: u32 = 0;
const RECEIVER: u32 = 1;
/// Messages sent before the measured ones, to open the link and warm both ends.
const WARM: usize = 20;
/// The receiver gives up after this long without a message.
const QUIET: Duration = Duration::from_secs(1);

/// A probe that could not run.
#[derive(Debug, thiserror::Error)]
pub enum ProbeError {
    #[error("the hop probe: {0}")]
    Ipc(#[from] IpcError),
    #[error("the hop probe: {0}")]
    Radio(#[from] RadioError),
    #[error("the hop probe's receiving thread panicked")]
    Panicked,
}

/// `messages` one-way latencies, `gap` apart, between two radios of run `run` (a run of its
/// own: its iceoryx2 files are the caller's to remove, e.g. with `wire::cleanup_run`).
pub fn idle_hop(
    run: &RunName,
    messages: usize,
    gap: Duration,
) -> Result<Vec<Duration>, ProbeError> {
    let (ready, is_ready) = mpsc::channel();
    let receiver_run = run.clone();
    let receiver = std::thread::spawn(move || -> Result<Vec<(u64, Instant)>, ProbeError> {
        let mut radio = connect_radio(&receiver_run, RECEIVER, None)?;
        let _ = ready.send(());
        let (mut heard, mut inbox) = (Vec::new(), Vec::new());
        while heard.len() < WARM + messages {
            inbox.clear();
            radio.receive(Instant::now() + QUIET, &mut inbox)?;
            if inbox.is_empty() {
                break;
            }
            let now = Instant::now();
            heard.extend(inbox.iter().filter_map(|m| match m {
                NeighbourMessage::Gnn(g) => Some((g.step, now)),
                _ => None,
            }));
        }
        Ok(heard)
    });
    let sent = match is_ready.recv() {
        Ok(()) => send(run, messages, gap),
        Err(_) => Ok(Vec::new()),
    };
    let heard = receiver.join().map_err(|_| ProbeError::Panicked)??;
    let sent = sent?;
    Ok(heard
        .into_iter()
        .filter_map(|(i, at)| sent.get(usize::try_from(i).ok()?).map(|s| at - *s))
        .skip(WARM)
        .collect())
}

/// Sends the warm-up and `messages` measured messages; when each was sent.
fn send(run: &RunName, messages: usize, gap: Duration) -> Result<Vec<Instant>, ProbeError> {
    let links = Links {
        peers: vec![RECEIVER],
        kind: MessageKind::Gnn,
    };
    let mut radio = connect_radio(run, SENDER, Some(&links))?;
    let mut sent = Vec::with_capacity(WARM + messages);
    for i in 0..WARM + messages {
        let message = NeighbourMessage::Gnn(GnnMessage {
            step: i as u64,
            layer: 0,
            hop: 1,
            sender: SENDER,
            degree: 1,
            vector: vec![0.0; 32],
        });
        sent.push(Instant::now());
        radio.send(&[RECEIVER], &message)?;
        std::thread::sleep(gap);
    }
    Ok(sent)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_measured_message_arrives_once_after_it_was_sent() {
        let run = RunName::new(&format!("probe-{}", std::process::id())).unwrap();
        let hops = idle_hop(&run, 30, Duration::from_micros(200)).unwrap();
        wire::cleanup_run(&run).unwrap();
        assert_eq!(hops.len(), 30);
        assert!(hops.iter().all(|h| *h > Duration::ZERO));
    }
}
