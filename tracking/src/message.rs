//! What neighbours say to each other, in one form whatever carries it.
//!
//! A message carries its [`Tag`], so the receiver decides what is current, late or early.
//! Transports (iceoryx2, zenoh, an in-process hub) convert these types to their own at the
//! boundary and nowhere else.

use crate::{Cell, RobotId, TargetId};

/// When in a step a message belongs: its step, and for the GNN its layer and hop. Tags order
/// the exchanges of an episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Tag {
    pub step: u64,
    pub layer: u16,
    pub hop: u16,
}

impl Tag {
    /// The layer of a step's intents: after every exchange of the policy.
    pub const INTENT_LAYER: u16 = u16::MAX;

    /// The tag of step `step`'s intents.
    pub fn intent(step: u64) -> Tag {
        Tag {
            step,
            layer: Tag::INTENT_LAYER,
            hop: 0,
        }
    }
}

/// The sender's coverage sets at a step, as `(target, primitive mask)` pairs: what the
/// decentralized greedy exchanges.
#[derive(Clone, Debug, PartialEq)]
pub struct CoverageMessage {
    pub step: u64,
    pub sender: RobotId,
    pub targets: Vec<(TargetId, u8)>,
}

/// One GNN exchange: the sender's vector at `(step, layer, hop)`.
#[derive(Clone, Debug, PartialEq)]
pub struct GnnMessage {
    pub step: u64,
    pub layer: u16,
    /// `1..K`.
    pub hop: u16,
    pub sender: RobotId,
    /// The sender's degree, for the receivers' shift-operator weights.
    pub degree: u32,
    pub vector: Vec<f32>,
}

/// The move the sender means to fly at `step`: from its cell (as it knows it) to the
/// endpoint of its choice after the geofence, told to its neighbours once it has decided, so
/// that the separation rule can judge it by what it will do rather than by everywhere it
/// could go (`crate::safety::separation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IntentMessage {
    pub step: u64,
    pub sender: RobotId,
    pub from: Cell,
    pub endpoint: Cell,
}

/// A message between neighbours.
#[derive(Clone, Debug, PartialEq)]
pub enum NeighbourMessage {
    Coverage(CoverageMessage),
    Gnn(GnnMessage),
    Intent(IntentMessage),
}

/// A command from the process that numbers the steps (world-sim) to every robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    /// The episode is over after `last_step`: exit.
    Stop { last_step: u64 },
}

/// What a policy exchanges: a transport may keep one link per kind and neighbour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MessageKind {
    Coverage,
    Gnn,
    Intent,
}

impl NeighbourMessage {
    pub fn kind(&self) -> MessageKind {
        match self {
            NeighbourMessage::Coverage(_) => MessageKind::Coverage,
            NeighbourMessage::Gnn(_) => MessageKind::Gnn,
            NeighbourMessage::Intent(_) => MessageKind::Intent,
        }
    }

    pub fn sender(&self) -> RobotId {
        match self {
            NeighbourMessage::Coverage(m) => m.sender,
            NeighbourMessage::Gnn(m) => m.sender,
            NeighbourMessage::Intent(m) => m.sender,
        }
    }

    /// Coverage is exchanged once per step, at layer 0 hop 0; GNN hops start at 1; intents
    /// come last ([`Tag::intent`]).
    pub fn tag(&self) -> Tag {
        match self {
            NeighbourMessage::Coverage(m) => Tag {
                step: m.step,
                layer: 0,
                hop: 0,
            },
            NeighbourMessage::Gnn(m) => m.tag(),
            NeighbourMessage::Intent(m) => Tag::intent(m.step),
        }
    }
}

impl GnnMessage {
    pub fn tag(&self) -> Tag {
        Tag {
            step: self.step,
            layer: self.layer,
            hop: self.hop,
        }
    }
}
