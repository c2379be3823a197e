//! A run's floor: what a decision with neighbours cannot beat on this host. It is the
//! robots' own compute (the run's p50) plus one hop to an idle receiver per exchange the
//! policy makes in a decision, the hop measured through the robots' radio
//! (`robot_node::ipc::hop_probe`) right after the run, on the machine the run used. What a
//! decision with neighbours takes beyond its floor is this host's load and the team's
//! waiting for each other; on a robot's own computer with an idle radio, a decision tends
//! to the floor.

use crate::report::summary::Summary;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Duration;
use tracking::PolicyKind;
use wire::RunName;

/// Messages the probe times, and how far apart: the receiver idles between them.
const PROBE_MESSAGES: usize = 300;
const PROBE_GAP: Duration = Duration::from_micros(300);

/// The floor of a run's decisions with neighbours, and how far above it they were.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Floor {
    /// One hop to an idle receiver through the robots' radio (iceoryx2 and its doorbell),
    /// p50 and p90, in microseconds.
    pub hop_us: f64,
    pub hop_p90_us: f64,
    /// Exchanges with the neighbours in one decision of the team's policy.
    pub exchanges: u32,
    /// The run's compute p50, in microseconds.
    pub compute_us: f64,
    /// `compute_us + exchanges x hop_us`.
    pub floor_us: f64,
    /// The decision p50 of the robot-steps with neighbours, over `floor_us`.
    pub with_neighbours_over_floor: Option<f64>,
}

/// Exchanges with the neighbours in one decision of `policy` (the GNN's with the bundle at
/// `weights`, else the shipped one): `K - 1` per graph filter and one for the claims round,
/// one for decent, none for the policies that do not talk. `None` if the bundle cannot be read.
pub fn exchanges(policy: PolicyKind, weights: Option<&Path>) -> Option<u32> {
    match policy {
        PolicyKind::Gnn => {
            let bundle = match weights {
                Some(path) => models::Bundle::load(path).ok()?,
                None => models::default_bundle(),
            };
            u32::try_from(bundle.manifest().architecture.exchanges()).ok()
        }
        PolicyKind::Decent => Some(1),
        _ => Some(0),
    }
}

/// Measures the hop on this host (as run `run`-hop, whose files it removes) and states the
/// floor of `summary`'s decisions; `None`, with a warning, if the probe fails or the run
/// has no compute figures.
pub fn measure(run: &RunName, exchanges: u32, summary: &Summary) -> Option<Floor> {
    let compute_us = summary.compute_us.as_ref()?.p50;
    let probe = RunName::new(&format!("{run}-hop")).ok()?;
    let hops = robot_node::ipc::hop_probe::idle_hop(&probe, PROBE_MESSAGES, PROBE_GAP);
    if let Err(e) = wire::cleanup_run(&probe) {
        tracing::warn!("the hop probe's files: {e}");
    }
    let mut hops: Vec<f64> = match hops {
        Ok(hops) if !hops.is_empty() => hops.iter().map(|h| h.as_secs_f64() * 1e6).collect(),
        Ok(_) => return None,
        Err(e) => {
            tracing::warn!("no floor in the report: {e}");
            return None;
        }
    };
    hops.sort_by(f64::total_cmp);
    let at = |q: f64| super::latencies::nearest_rank(&hops, q).unwrap_or(0.0);
    let (hop_us, hop_p90_us) = (at(50.0), at(90.0));
    let floor_us = compute_us + f64::from(exchanges) * hop_us;
    let with_neighbours = summary.decision_with_neighbours_us.as_ref();
    Some(Floor {
        hop_us,
        hop_p90_us,
        exchanges,
        compute_us,
        floor_us,
        with_neighbours_over_floor: with_neighbours
            .filter(|_| floor_us > 0.0)
            .map(|q| q.p50 / floor_us),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_decision_exchanges_once_per_filter_tap_after_the_first() {
        // The shipped network: two graph filters of K = 2 taps, and the claims round.
        assert_eq!(exchanges(PolicyKind::Gnn, None), Some(3));
        assert_eq!(exchanges(PolicyKind::Decent, None), Some(1));
        assert_eq!(exchanges(PolicyKind::Myopic, None), Some(0));
        assert_eq!(
            exchanges(PolicyKind::Gnn, Some(Path::new("/no/such.bundle"))),
            None
        );
    }
}
