//! How a robot chooses its primitive from its observation and its neighbours' messages.
//!
//! A policy sees one [`Observation`] and talks only through its [`Neighbourhood`]: it cannot
//! see the world. `decent` and `gnn` communicate, `myopic` and `random` do not.

mod decent;
mod gnn;
mod local;

pub use decent::Decent;
pub use gnn::{Gnn, INITIAL_VERSION};
pub use local::{Myopic, Random};

use crate::neighbourhood::Neighbourhood;
use crate::radio::{MessageKind, RadioError};
use std::fmt;
use std::str::FromStr;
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
            weights_version: 0,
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
    Inference(String),
    #[error("weights: {0}")]
    Weights(String),
}

/// Which weights versions a policy holds: reported with every action so that world-sim can
/// switch the whole team at one step boundary, once every robot holds the new version.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WeightsState {
    /// The version deciding now; 0 for a policy without weights.
    pub active: u32,
    /// A validated version waiting for the switch; 0 if none.
    pub staged: u32,
    /// The last version offered and rejected; 0 if none.
    pub rejected: u32,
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

    /// New weights arrived as version `version`: validate them and hold them, without using
    /// them, until the team switches ([`Policy::use_weights`]). A rejected bundle leaves the
    /// active weights in use.
    fn offer_weights(&mut self, version: u32, _bytes: &[u8]) -> Result<(), PolicyError> {
        Err(PolicyError::Weights(format!(
            "version {version} ignored: this policy has no weights"
        )))
    }

    /// The team decides with weights `version` from this step on (0: the initial weights).
    fn use_weights(&mut self, _version: u32) -> Result<(), PolicyError> {
        Ok(())
    }

    /// The versions this policy holds.
    fn weights(&self) -> WeightsState {
        WeightsState::default()
    }
}

/// The policies by their command-line names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolicyKind {
    Gnn,
    Decent,
    Myopic,
    Random,
}

impl PolicyKind {
    pub const ALL: [PolicyKind; 4] = [
        PolicyKind::Gnn,
        PolicyKind::Decent,
        PolicyKind::Myopic,
        PolicyKind::Random,
    ];

    pub fn name(self) -> &'static str {
        match self {
            PolicyKind::Gnn => "gnn",
            PolicyKind::Decent => "decent",
            PolicyKind::Myopic => "myopic",
            PolicyKind::Random => "random",
        }
    }
}

impl fmt::Display for PolicyKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A policy name that is not one of [`PolicyKind::ALL`].
#[derive(Debug, thiserror::Error)]
#[error("unknown policy `{0}` (expected one of gnn, decent, myopic, random)")]
pub struct UnknownPolicy(pub String);

impl FromStr for PolicyKind {
    type Err = UnknownPolicy;

    fn from_str(s: &str) -> Result<PolicyKind, UnknownPolicy> {
        PolicyKind::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| UnknownPolicy(s.to_owned()))
    }
}

/// The ids of the robots within communication range `range` of the observer, ascending.
pub fn neighbours(obs: &Observation, range: f32) -> Vec<RobotId> {
    let mut ids: Vec<RobotId> = obs.neighbors(range).map(|r| r.id).collect();
    ids.sort_unstable();
    ids.dedup();
    ids
}
