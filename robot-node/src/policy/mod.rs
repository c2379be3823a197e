//! How a robot chooses its primitive from its observation and its neighbours' messages.
//!
//! A policy sees one [`Observation`] and talks only through its [`Neighbourhood`]: it cannot
//! see the world. `decent` and `gnn` communicate, `myopic` and `random` do not
//! (`tracking::PolicyKind` is the registry of names and properties).

mod decent;
mod gnn;
mod local;

pub use decent::Decent;
pub use gnn::{Gnn, UnfitBundle, check_bundle};
pub use local::{Myopic, Random};

use crate::neighbourhood::Neighbourhood;
use crate::radio::RadioError;
use tracking::MessageKind;
use tracking::policy::{PolicyKind, UnknownPolicy};
use tracking::rollout::{NO_VERSION, PushedWeights, RolloutError, WeightsState};
use tracking::{Observation, Primitive, RobotId};

/// A policy's choice for one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    pub primitive: Primitive,
    /// Version of the weights that made the choice; 0 for a policy without weights.
    pub weights_version: u32,
    /// The network's scores of the primitives, for a learned policy.
    pub logits: Option<[f32; Primitive::COUNT]>,
}

impl Decision {
    /// A choice made without weights.
    pub fn of(primitive: Primitive) -> Decision {
        Decision {
            primitive,
            weights_version: NO_VERSION,
            logits: None,
        }
    }
}

/// Why a policy could not decide; the robot then stays in place and goes on.
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    #[error(transparent)]
    Radio(#[from] RadioError),
    #[error("inference: {0}")]
    Inference(#[from] models::staged::StagedError),
    #[error("weights version {0} ignored: this policy has no weights")]
    NoWeights(u32),
    #[error("weights: {0}")]
    Weights(#[from] RolloutError),
}

/// A robot's decision rule.
pub trait Policy {
    fn decide(
        &mut self,
        obs: &Observation,
        hood: &mut Neighbourhood,
    ) -> Result<Decision, PolicyError>;

    /// The messages this policy exchanges with its neighbours; `None` if it talks to nobody.
    fn message_kind(&self) -> Option<MessageKind> {
        None
    }

    /// New weights were pushed: validate them (and their signature, if the team has a key)
    /// and hold them, without using them, until the team switches ([`Policy::use_weights`]).
    /// A rejected bundle leaves the active weights in use.
    fn offer_weights(&mut self, pushed: &PushedWeights) -> Result<(), PolicyError> {
        Err(PolicyError::NoWeights(pushed.version))
    }

    /// The team decides with weights `version` from this step on (`NO_VERSION`: none
    /// announced, keep the active weights).
    fn use_weights(&mut self, _version: u32) -> Result<(), PolicyError> {
        Ok(())
    }

    /// The versions this policy holds, reported with every action so that the team can
    /// switch at one step boundary once every robot holds the new version.
    fn weights(&self) -> WeightsState {
        WeightsState::default()
    }
}

/// `kind`, if a robot can run it alone: the `--policy` parser of a robot process.
pub fn robot_policy(name: &str) -> Result<PolicyKind, String> {
    let kind: PolicyKind = name.parse().map_err(|e: UnknownPolicy| e.to_string())?;
    if kind.runs_on_a_robot() {
        Ok(kind)
    } else {
        Err(format!(
            "{kind} needs the whole team's coverage sets; a robot runs one of {}",
            PolicyKind::names(PolicyKind::on_a_robot())
        ))
    }
}

/// The ids of the robots within communication range `range` of the observer, ascending.
pub fn neighbours(obs: &Observation, range: f32) -> Vec<RobotId> {
    let mut ids: Vec<RobotId> = obs.neighbours(range).map(|r| r.id).collect();
    ids.sort_unstable();
    ids.dedup();
    ids
}
