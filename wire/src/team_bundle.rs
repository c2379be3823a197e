//! The team's current weights bundle, held on one host for robots that join late.
//!
//! A coordinator's push reaches the robots running when it is sent; the weights service
//! keeps it only while the pushing coordinator lives. A process that lives as long as the
//! run (world-sim, or the launcher of a team without one) keeps every bundle pushed (as
//! opaque bytes), and once the team has switched to a version it publishes that bundle
//! itself, with the service's history: a robot respawned later receives it as it subscribes
//! and stages it before its first decision, so it decides with the team's version from its
//! first step. One holder per host, not one per robot: every publisher's data segment holds
//! a copy of the bundle per subscriber.

use crate::{
    Ipc, RunName, WeightsPublisher, WeightsService, WireError, WireWeightsHeader, iceoryx,
    open_weights, publish_weights,
};
use iceoryx2::node::Node;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use std::collections::BTreeMap;
use tracking::rollout::INITIAL_VERSION;

/// Bundles kept at most while waiting for a switch: the newest pushes.
const KEPT: usize = 4;

/// The bundles pushed into a run, and the team's one republished for late joiners.
pub struct TeamBundle {
    service: WeightsService,
    pushed: Subscriber<Ipc, [u8], WireWeightsHeader>,
    /// Pushed bundles by version: their header and bytes.
    held: BTreeMap<u32, (WireWeightsHeader, Vec<u8>)>,
    /// The publisher of the version the team uses, and that version.
    team: Option<(u32, WeightsPublisher)>,
}

impl TeamBundle {
    pub fn open(node: &Node<Ipc>, run: &RunName) -> Result<TeamBundle, WireError> {
        let service = open_weights(node, run)?;
        let pushed = service
            .subscriber_builder()
            .create()
            .map_err(|e| iceoryx("subscribe to pushed weights", e))?;
        Ok(TeamBundle {
            service,
            pushed,
            held: BTreeMap::new(),
            team: None,
        })
    }

    /// Takes what was pushed since the last step and, once the team decides with `version`,
    /// publishes that version's bundle for late joiners (and connects any new one).
    pub fn step(&mut self, version: u32) -> Result<(), WireError> {
        while let Some(sample) = self
            .pushed
            .receive()
            .map_err(|e| iceoryx("receive pushed weights", e))?
        {
            let header = *sample.user_header();
            if self.team.as_ref().is_none_or(|(v, _)| *v != header.version) {
                self.held
                    .insert(header.version, (header, sample.payload().to_vec()));
            }
        }
        while self.held.len() > KEPT {
            self.held.pop_first();
        }
        let republished = self.team.as_ref().map(|(v, _)| *v);
        if version > INITIAL_VERSION
            && republished != Some(version)
            && let Some((header, bytes)) = self.held.remove(&version)
        {
            self.held.retain(|&v, _| v > version);
            self.team = Some((version, publish_weights(&self.service, header, &bytes)?));
            tracing::info!(
                version,
                "holding the team's weights for robots that join late"
            );
        }
        if let Some((_, publisher)) = &self.team
            && let Err(e) = publisher.update_connections()
        {
            tracing::debug!("team weights connections: {e:?}");
        }
        Ok(())
    }
}
