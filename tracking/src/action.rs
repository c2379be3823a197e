//! What a robot reports with each action: its choice and what the decision cost.

use crate::rollout::NO_VERSION;
use crate::{Primitive, RobotId, Rules};
use std::time::Duration;

/// A robot's action at one step and its timings, as its actuator receives it and world-sim
/// records it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ActionReport {
    pub step: u64,
    pub robot: RobotId,
    pub primitive: Primitive,
    /// The safety rules that decided `primitive` instead of the policy (none: the policy's
    /// own choice).
    pub safety: Rules,
    /// Observation received -> action handed to the actuator.
    pub decision: Duration,
    /// The decision minus waiting on and sending to neighbours.
    pub compute: Duration,
    /// Blocked waiting on neighbours.
    pub wait: Duration,
    /// Of the decision, the time the robot's thread was runnable but not running: queued
    /// for a CPU behind other processes of this host, which the robot's own computer would
    /// not be (zero where the kernel does not say).
    pub runnable: Duration,
    /// The weights version that made the decision (`NO_VERSION` for a policy without weights).
    pub weights_version: u32,
    /// A validated version held for the team's next switch (`NO_VERSION` if none).
    pub staged_version: u32,
    /// The last version rejected (`NO_VERSION` if none).
    pub rejected_version: u32,
    /// Neighbours within communication range.
    pub neighbours: u32,
    /// Neighbour messages that missed their deadline, first contacts apart.
    pub missed: u32,
    /// First contacts that missed their deadline: a neighbour's first message to this robot,
    /// which the neighbour may have sent on a link it opened on the spot (at most one per
    /// pair and episode).
    pub first_contacts_missed: u32,
    /// Neighbour messages this robot sent in the step.
    pub sent: MessagesSent,
}

/// Messages handed to the transports, one per message and recipient: over shared memory to
/// processes of the same host, over the network to other hosts. A message the network lost
/// (an injected fault, a failed put) is counted in `network` and in `network_dropped`.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
pub struct MessagesSent {
    /// Over shared memory, to processes of the same host.
    pub local: u32,
    /// Over zenoh, to other hosts.
    pub network: u32,
    /// Of those over zenoh, the ones lost.
    pub network_dropped: u32,
    /// The bytes of the messages handed to the network (zenoh's payloads, before its
    /// framing and TCP/IP headers).
    #[serde(default)]
    pub network_bytes: u32,
}

impl MessagesSent {
    /// What was sent since `earlier`, a reading of the same cumulative counts.
    pub fn since(self, earlier: MessagesSent) -> MessagesSent {
        MessagesSent {
            local: self.local.wrapping_sub(earlier.local),
            network: self.network.wrapping_sub(earlier.network),
            network_dropped: self.network_dropped.wrapping_sub(earlier.network_dropped),
            network_bytes: self.network_bytes.wrapping_sub(earlier.network_bytes),
        }
    }
}

impl std::ops::AddAssign for MessagesSent {
    fn add_assign(&mut self, other: MessagesSent) {
        self.local += other.local;
        self.network += other.network;
        self.network_dropped += other.network_dropped;
        self.network_bytes += other.network_bytes;
    }
}

impl ActionReport {
    /// A report of `primitive` with every timing and count zero.
    pub fn of(step: u64, robot: RobotId, primitive: Primitive) -> ActionReport {
        ActionReport {
            step,
            robot,
            primitive,
            safety: Rules::NONE,
            decision: Duration::ZERO,
            compute: Duration::ZERO,
            wait: Duration::ZERO,
            runnable: Duration::ZERO,
            weights_version: NO_VERSION,
            staged_version: NO_VERSION,
            rejected_version: NO_VERSION,
            neighbours: 0,
            missed: 0,
            first_contacts_missed: 0,
            sent: MessagesSent::default(),
        }
    }
}

/// `d` in microseconds with nanosecond resolution: the unit of every timing in records and
/// reports.
pub fn micros(d: Duration) -> f64 {
    d.as_nanos() as f64 / 1000.0
}
