//! The payloads that cross process boundaries: fixed-size values, and the header of a GNN
//! vector.
//!
//! iceoryx2 shares memory, so a payload is a `#[repr(C)]` value with no pointers: lists are
//! capped arrays with a count ([`Capped`]), but for a GNN vector, which is a slice as long as
//! the network makes it. Each type carries a versioned `type_name` so that two binaries
//! built from different revisions refuse to connect instead of misreading each other. Each
//! is declared with [`payload!`](crate::fields), which derives its zenoh bytes from the same
//! fields.

use crate::fields::{Capped, Pad, payload};
use iceoryx2::prelude::ZeroCopySend;

/// Robots a run is sized for: every service's port and node limits admit this many robots.
/// What it costs is per service actually used (a port slot is a few hundred bytes of
/// shared memory), not per robot of this bound; see `docs/results.md`, "Scale".
pub const MAX_ROBOTS: usize = 512;
/// Sensed robots a robot's detections carry.
pub const MAX_SENSED_ROBOTS: usize = 128;
/// Sensed targets a robot's detections (and a coverage message) carry.
pub const MAX_SENSED_TARGETS: usize = 512;

/// [`WireControl::kind`]: the episode is over, exit.
pub const CONTROL_STOP: u32 = 1;

payload! {
    /// A robot seen by the range sensor.
    #[derive(Default, PartialEq)]
    #[type_name("tt::WireSensedRobot/1")]
    pub struct WireSensedRobot {
        pub id: u32,
        pub dx: f32,
        pub dy: f32,
    }
}

payload! {
    /// A target seen by the camera.
    #[derive(Default, PartialEq)]
    #[type_name("tt::WireDetectedTarget/1")]
    pub struct WireDetectedTarget {
        pub id: u32,
        pub dx: f32,
        pub dy: f32,
    }
}

payload! {
    /// Robot `robot`'s sensor readings at `step` (`tracking::Reading`), as world-sim
    /// publishes them.
    #[derive(Default)]
    #[type_name("tt::WireDetections/2")]
    pub struct WireDetections {
        /// Hash of the run name ([`crate::RunName::id`]).
        pub run: u64,
        pub step: u64,
        pub robot: u32,
        /// The weights version the team uses at this step (`tracking::rollout`).
        pub weights_version: u32,
        /// The robot's pose in the area, in cells.
        pub pose_x: f32,
        pub pose_y: f32,
        pub robots: Capped<WireSensedRobot, MAX_SENSED_ROBOTS>,
        pub targets: Capped<WireDetectedTarget, MAX_SENSED_TARGETS>,
    }
}

payload! {
    /// The header of one exchange of the GNN: the sender's vector at `(step, layer, hop)`
    /// follows as the sample's payload, a slice as long as the network's layer is wide (see
    /// [`crate::open_gnn_inbox`]).
    #[derive(Default)]
    #[type_name("tt::WireGnnHeader/2")]
    pub struct WireGnnHeader {
        pub run: u64,
        pub step: u64,
        pub layer: u16,
        pub hop: u16,
        pub sender: u32,
        /// The sender's degree, for the receivers' shift-operator weights.
        pub degree: u32,
    }
}

payload! {
    /// A target id and the primitives of the sender that cover it.
    #[derive(Default, PartialEq, Eq)]
    #[type_name("tt::WireCoverageEntry/1")]
    pub struct WireCoverageEntry {
        pub id: u32,
        pub primitives: u8,
        pub _pad: Pad<3>,
    }
}

payload! {
    /// The sender's five coverage sets at `step`, for the decentralized greedy.
    #[derive(Default)]
    #[type_name("tt::WireCoverage/2")]
    pub struct WireCoverage {
        pub run: u64,
        pub step: u64,
        pub sender: u32,
        pub targets: Capped<WireCoverageEntry, MAX_SENSED_TARGETS>,
    }
}

payload! {
    /// A robot's decision at `step` and what it cost.
    #[derive(Default, PartialEq, Eq)]
    #[type_name("tt::WireAction/8")]
    pub struct WireAction {
        pub run: u64,
        pub step: u64,
        pub robot: u32,
        /// [`tracking::Primitive::index`].
        pub primitive: u8,
        /// The safety rules that decided the primitive ([`tracking::Rules::bits`]).
        pub safety: u8,
        pub _pad: Pad<2>,
        /// Observation received -> action sent.
        pub decision_ns: u64,
        /// Computation only: features, planner or network.
        pub compute_ns: u64,
        /// Blocked waiting on neighbours.
        pub wait_ns: u64,
        /// Runnable but not running during the decision: queued for a CPU.
        pub runnable_ns: u64,
        pub weights_version: u32,
        /// Neighbours within communication range this step.
        pub neighbours: u32,
        /// Neighbour messages that missed their deadline this step.
        pub missed: u32,
        /// A validated weights version the robot holds for the next switch; 0 if none.
        pub staged_version: u32,
        /// The last weights version the robot rejected; 0 if none.
        pub rejected_version: u32,
        /// Neighbour messages sent this step over shared memory.
        pub sent_local: u32,
        /// Neighbour messages sent this step over the network, and of those, lost.
        pub sent_network: u32,
        pub dropped_network: u32,
        /// Bytes of the messages sent over the network this step.
        pub bytes_network: u32,
        /// First contacts that missed their deadline this step (see `tracking::ActionReport`).
        pub first_contacts_missed: u32,
    }
}

payload! {
    /// A command from world-sim (or the launcher) to every robot of the run.
    #[derive(Default, PartialEq, Eq)]
    #[type_name("tt::WireControl/1")]
    pub struct WireControl {
        pub run: u64,
        /// [`CONTROL_STOP`].
        pub kind: u32,
        pub _pad: Pad<4>,
        /// The last step of the episode.
        pub step: u64,
    }
}

payload! {
    /// The user header of a weights sample, whose payload is the bundle's bytes.
    #[derive(PartialEq, Eq)]
    #[type_name("tt::WireWeightsHeader/3")]
    pub struct WireWeightsHeader {
        pub run: u64,
        /// The bundle's version as its sender states it; the receiver validates the bundle.
        pub version: u32,
        /// 1 if `signature` holds the team key's signature of the bundle, else 0.
        pub signed: u32,
        pub len: u64,
        pub signature: [u8; 64],
        /// 1 if the push names the step the team switches at (`switch_step`), else 0.
        pub has_switch: u32,
        pub _pad: Pad<4>,
        pub switch_step: u64,
    }
}

impl Default for WireWeightsHeader {
    fn default() -> WireWeightsHeader {
        WireWeightsHeader {
            run: 0,
            version: 0,
            signed: 0,
            len: 0,
            signature: [0; 64],
            has_switch: 0,
            _pad: Pad::default(),
            switch_step: 0,
        }
    }
}
