//! The learned policy: the GNN's staged per-robot inference, one exchange with the
//! neighbours per filter hop.
//!
//! The robot extracts its features from its own observation, runs its local MLP, and for each
//! filter layer and hop sends its vector (tagged with the step, layer and hop) to the robots
//! within communication range and combines what they send back. A neighbour silent past the
//! hop deadline is left out of that hop and of the rest of the step, as if out of range.
//! With every neighbour heard, the choice equals the batched forward's on the same snapshot.

use super::{Decision, Policy, PolicyError, WeightsState, neighbours};
use crate::neighbourhood::Neighbourhood;
use crate::radio::{GnnMessage, Message, MessageKind};
use models::{Bundle, Neighbour, RobotInference, StagedModel, Step};
use std::sync::Arc;
use tracking::Observation;

/// The weights a robot holds, under the version the team knows them by.
struct Loaded {
    version: u32,
    inference: RobotInference,
}

impl Loaded {
    fn new(version: u32, bundle: &Bundle) -> Loaded {
        Loaded {
            version,
            inference: RobotInference::new(Arc::new(StagedModel::new(bundle))),
        }
    }
}

/// The GNN policy with communication range `range`.
pub struct Gnn {
    range: f32,
    active: Loaded,
    /// A validated bundle waiting for the team's switch.
    staged: Option<Loaded>,
    /// The last version offered and rejected.
    rejected: u32,
    features: Vec<f32>,
}

/// The version of the weights a robot starts with.
pub const INITIAL_VERSION: u32 = 1;

impl Gnn {
    /// The policy running `bundle` as version [`INITIAL_VERSION`].
    pub fn new(bundle: &Bundle, range: f32) -> Gnn {
        Gnn {
            range,
            active: Loaded::new(INITIAL_VERSION, bundle),
            staged: None,
            rejected: 0,
            features: Vec::new(),
        }
    }
}

impl Policy for Gnn {
    fn message_kind(&self) -> Option<MessageKind> {
        Some(MessageKind::Gnn)
    }

    fn decide(
        &mut self,
        obs: &Observation,
        hood: &mut Neighbourhood,
    ) -> Result<Decision, PolicyError> {
        let near = neighbours(obs, self.range);
        let inference = &mut self.active.inference;
        let model = Arc::clone(inference.model());
        self.features.resize(model.features().width(), 0.0);
        model.features().extract_into(obs, &mut self.features);
        let mut step = inference
            .start(&self.features, near.len() as u32)
            .map_err(|e| PolicyError::Inference(e.to_string()))?;
        loop {
            let sent = match step {
                Step::Done { action, logits } => {
                    return Ok(Decision {
                        primitive: action,
                        weights_version: self.active.version,
                        logits: Some(logits),
                    });
                }
                Step::Send(m) => GnnMessage {
                    step: obs.step,
                    layer: m.layer as u16,
                    hop: m.hop as u16,
                    sender: obs.robot,
                    degree: m.degree,
                    vector: m.vector.to_vec(),
                },
            };
            let (layer, hop) = (usize::from(sent.layer), usize::from(sent.hop));
            let heard = hood.exchange(&near, Message::Gnn(sent))?;
            let inbox: Vec<Neighbour<'_>> = heard
                .iter()
                .filter_map(|m| match m {
                    Message::Gnn(g) => Some(Neighbour {
                        id: g.sender,
                        degree: g.degree,
                        vector: &g.vector,
                    }),
                    Message::Coverage(_) => None,
                })
                .collect();
            step = inference
                .absorb(layer, hop, &inbox)
                .map_err(|e| PolicyError::Inference(e.to_string()))?;
        }
    }

    fn offer_weights(&mut self, version: u32, bytes: &[u8]) -> Result<(), PolicyError> {
        if version <= self.active.version {
            return Err(PolicyError::Weights(format!(
                "version {version} is not newer than the active version {}",
                self.active.version
            )));
        }
        match Bundle::from_bytes(bytes) {
            Ok(bundle) => {
                self.staged = Some(Loaded::new(version, &bundle));
                Ok(())
            }
            Err(e) => {
                self.rejected = version;
                Err(PolicyError::Weights(format!(
                    "version {version} rejected: {e}"
                )))
            }
        }
    }

    fn use_weights(&mut self, version: u32) -> Result<(), PolicyError> {
        if version == 0 || version == self.active.version {
            return Ok(());
        }
        match self.staged.take() {
            Some(staged) if staged.version == version => {
                self.active = staged;
                Ok(())
            }
            other => {
                self.staged = other;
                Err(PolicyError::Weights(format!(
                    "the team switched to weights version {version}, which this robot does not hold (active {})",
                    self.active.version
                )))
            }
        }
    }

    fn weights(&self) -> WeightsState {
        WeightsState {
            active: self.active.version,
            staged: self.staged.as_ref().map_or(0, |s| s.version),
            rejected: self.rejected,
        }
    }
}
