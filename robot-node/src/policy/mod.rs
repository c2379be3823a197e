//! How a robot chooses its primitive from its observation and its neighbours' messages.
//!
//! A policy sees one [`Observation`] and talks only through its [`Neighbourhood`]: it cannot
//! see the world. `decent` and `gnn` communicate, `myopic` and `random` do not.

mod decent;
mod local;

pub use decent::Decent;
pub use local::{Myopic, Random};

use crate::neighbourhood::Neighbourhood;
use crate::radio::RadioError;
use std::fmt;
use std::str::FromStr;
use tracking::{Observation, Primitive, RobotId};

/// A policy's choice for one step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Decision {
    pub primitive: Primitive,
    /// Version of the weights that made the choice; 0 for a policy without weights.
    pub weights_version: u32,
}

impl Decision {
    pub fn of(primitive: Primitive) -> Decision {
        Decision {
            primitive,
            weights_version: 0,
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
}

/// A robot's decision rule.
pub trait Policy {
    fn decide(
        &mut self,
        obs: &Observation,
        hood: &mut Neighbourhood,
    ) -> Result<Decision, PolicyError>;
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
