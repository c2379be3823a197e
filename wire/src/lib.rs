//! Everything that crosses a process boundary: payloads, service naming and limits, the
//! conversions between domain types and payloads, and cleanup of a dead run.
//!
//! Every process of a run (world-sim, the robots, the launcher, a coordinator pushing
//! weights) speaks through this crate, so the payload layouts, the service names, the port
//! limits and every encode/decode exist once. The domain types (`tracking`'s detections,
//! action report and neighbour messages) know nothing of it: they are converted here, at the
//! boundary, and nowhere else.
//!
//! Every fixed-size message is a [`Message`]: a domain type bound to its payload, whose
//! fields are also its bytes on zenoh, and opened on a [`Topic`] of that message only.
//!
//! The services of run `R` (`i` a robot id):
//!
//! | service | kind | from -> to |
//! |---|---|---|
//! | `tt/R/robot/i/observation` | [`WireDetections`] | world-sim -> robot i |
//! | `tt/R/robot/i/wake-sensor` | event | world-sim -> robot i, after an observation or stop |
//! | `tt/R/robot/i/coverage` | [`WireCoverage`] | neighbours -> robot i (decent) |
//! | `tt/R/robot/i/gnn` | `[f32]` + [`WireGnnHeader`] | neighbours -> robot i (gnn, and every policy's intents); the vector as wide as the network's layer |
//! | `tt/R/action` | [`WireAction`] | robots -> world-sim |
//! | `tt/R/wake-sim` | event | robots -> world-sim, after an action |
//! | `tt/R/control` | [`WireControl`] | world-sim -> robots (stop) |
//! | `tt/R/weights` | `[u8]` + [`WireWeightsHeader`] | coordinator -> robots; the team's bundle for late joiners ([`TeamBundle`]) |
//!
//! A neighbour wakes robot i after a message with a datagram to i's [`RadioWakes`] (a name in
//! the abstract socket namespace, not an iceoryx2 event), so that waking a new neighbour
//! costs no port.

// The runtime needs the patched iceoryx2 of `vendor/` (its README says why): this names
// something only that copy has, so that a version bump that silently builds the registry's
// copy instead fails here.
const _: &str = iceoryx2::VENDORED_BY_TRACKING;

mod cleanup;
mod clock;
mod convert;
mod discarded;
mod doorbells;
mod error;
mod fields;
mod gnn_inbox;
mod hosts;
mod ipc;
mod payload;
mod radio_wake;
pub mod ros2;
mod service;
mod slice_port;
mod team_bundle;
mod topic;
mod wake;
mod weights_port;
pub mod zenoh;

pub use cleanup::{
    CleanupReport, cleanup_run, leftover_files, live_nodes, remove_dead_nodes_of, run_is_active,
    services, tidy_domain,
};
pub use clock::monotonic_ns;
pub use convert::{Discarded, Message, SliceMessage, decode_vector, detections_payload};
pub use error::{WireError, iceoryx, zenoh as zenoh_error};
pub use fields::{Capped, Fields, Pad, Reader, Writer};
pub use gnn_inbox::{GNN_INITIAL_VECTOR, GnnInbox, open_existing_gnn_inbox, open_gnn_inbox};
pub use hosts::{Hosts, SIM_HOST};
pub use payload::*;
pub use radio_wake::{RadioWaker, RadioWakes};
pub use service::{
    COORDINATOR_NODE, Ipc, PubSub, RECORDER_NODE, RunName, SIM_NODE, quiet_iceoryx_log,
    robot_node_name,
};
pub use slice_port::{SlicePublisher, send_parts};
pub use team_bundle::TeamBundle;
pub use topic::{
    EventLimits, EventService, PubSubLimits, Topic, Wake, open_existing_topic, open_existing_wake,
    open_topic, open_wake,
};
pub use wake::{clear_wakes, listener_fd, termination_signal, wait_for_wake, wait_readable};
pub use weights_port::{WeightsPublisher, WeightsService, open_weights, publish_weights};
