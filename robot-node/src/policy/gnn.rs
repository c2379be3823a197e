//! The learned policy: the GNN's staged per-robot inference, one exchange with the
//! neighbours per filter hop.
//!
//! The robot extracts its features from its own observation, runs its local MLP, and for each
//! filter layer and hop sends its vector (tagged with the step, layer and hop) to the robots
//! within communication range and combines what they send back. A neighbour silent past the
//! hop deadline is left out of that hop and of the rest of the step, as if out of range.
//! With every neighbour heard, the choice equals the batched forward's on the same snapshot.

use super::{Decision, Policy, PolicyError, neighbours};
use crate::neighbourhood::Neighbourhood;
use models::features::FeatureConfigError;
use models::signing::TeamPublicKey;
use models::{Bundle, RobotInference, StagedModel, Step};
use std::sync::Arc;
use tracking::rollout::{PushedWeights, Staging, WeightsState};
use tracking::{GnnMessage, MessageKind, NeighbourMessage, Observation, RobotConfig};

/// Why a bundle cannot run on a robot.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum UnfitBundle {
    #[error(transparent)]
    OtherRobots(#[from] FeatureConfigError),
}

/// Checks that `bundle` can run on a robot configured as `robot`: its features were built for
/// such robots. Its messages fit the wire whatever their width (both transports carry a
/// vector as long as the network sends).
pub fn check_bundle(bundle: &Bundle, robot: &RobotConfig) -> Result<(), UnfitBundle> {
    bundle.manifest().features.check_robots(robot)?;
    Ok(())
}

/// The GNN policy: neighbours within the robot's `r_c`, which its features were built for.
pub struct Gnn {
    robot: RobotConfig,
    weights: Staging<RobotInference>,
    /// The team's public key: pushed bundles must carry its signature.
    team_key: Option<TeamPublicKey>,
    features: Vec<f32>,
}

fn inference(bundle: &Bundle) -> RobotInference {
    RobotInference::new(Arc::new(StagedModel::new(bundle)))
}

impl Gnn {
    /// The policy running `bundle` as the initial version on a robot configured as `robot`;
    /// refused if the bundle does not fit it ([`check_bundle`]).
    pub fn new(bundle: &Bundle, robot: &RobotConfig) -> Result<Gnn, UnfitBundle> {
        check_bundle(bundle, robot)?;
        Ok(Gnn {
            robot: *robot,
            weights: Staging::new(inference(bundle)),
            team_key: None,
            features: Vec::new(),
        })
    }

    /// The same policy accepting only pushed bundles signed with `key`'s team key.
    pub fn with_team_key(mut self, key: TeamPublicKey) -> Gnn {
        self.team_key = Some(key);
        self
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
        let near = neighbours(obs, self.robot.communication_range);
        let version = self.weights.active_version();
        let inference = self.weights.active_mut();
        let model = Arc::clone(inference.model());
        self.features.resize(model.features().width(), 0.0);
        model.features().extract_into(obs, &mut self.features);
        let mut step = inference.start(
            obs.step,
            obs.robot,
            &self.features,
            near.len() as u32,
            &obs.targets,
        )?;
        loop {
            let sent = match step {
                Step::Done { action, logits } => {
                    return Ok(Decision {
                        primitive: action,
                        weights_version: version,
                        logits: Some(logits),
                    });
                }
                Step::Send(m) => m,
            };
            let heard: Vec<GnnMessage> = hood
                .exchange(&near, NeighbourMessage::Gnn(sent))?
                .into_iter()
                .filter_map(|m| match m {
                    NeighbourMessage::Gnn(g) => Some(g),
                    _ => None,
                })
                .collect();
            step = inference.absorb(&heard)?;
        }
    }

    fn offer_weights(&mut self, pushed: &PushedWeights) -> Result<(), PolicyError> {
        let (version, bytes) = (pushed.version, &pushed.bytes);
        self.weights
            .offer(version, || {
                if let Some(key) = &self.team_key {
                    key.verify(&pushed.signed_message(), pushed.signature.as_ref())
                        .map_err(|e| e.to_string())?;
                }
                let bundle = Bundle::from_bytes(bytes).map_err(|e| e.to_string())?;
                check_bundle(&bundle, &self.robot).map_err(|e| e.to_string())?;
                Ok::<_, String>(inference(&bundle))
            })
            .map_err(PolicyError::Weights)
    }

    fn use_weights(&mut self, version: u32) -> Result<(), PolicyError> {
        self.weights
            .switch_to(version)
            .map_err(PolicyError::Weights)
    }

    fn weights(&self) -> WeightsState {
        self.weights.state()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use models::{FeatureConfig, FeatureSet, GnnConfig, Manifest, Training, Weights};

    /// A bundle of zero weights for `architecture`.
    fn zeros(architecture: GnnConfig) -> Bundle {
        let layout = Weights::layout(&architecture);
        let values: Vec<Vec<f32>> = layout
            .iter()
            .map(|(_, s)| vec![0.0; s.iter().product()])
            .collect();
        let tensors = layout
            .iter()
            .zip(&values)
            .map(|((n, s), v)| (n.clone(), s.clone(), &v[..]));
        let weights = Weights::from_tensors(&architecture, tensors).unwrap();
        let features = FeatureConfig::paper(FeatureSet::Rich);
        Bundle::new(
            Manifest::new(architecture, features, Training::default()),
            weights,
        )
        .unwrap()
    }

    #[test]
    fn a_network_of_any_width_fits_the_wire() {
        let mut architecture = GnnConfig::for_features(FeatureSet::Rich);
        architecture.filters = vec![1000, 16];
        let wide = zeros(architecture);
        assert_eq!(wide.manifest().architecture.widest_message(), 1000);
        assert_eq!(check_bundle(&wide, &RobotConfig::PAPER), Ok(()));
        assert!(Gnn::new(&wide, &RobotConfig::PAPER).is_ok());
    }
}
