//! ROS 2 over zenoh: the codec by which a robot-node is a ROS 2 participant.
//!
//! A robot driven by a ROS 2 stack reads its pose and detections from ROS 2 topics and
//! publishes its goal and diagnostics, in rmw_zenoh's wire format (ROS 2 Jazzy with
//! `RMW_IMPLEMENTATION=rmw_zenoh_cpp`) over the zenoh session the team already uses. Only
//! the wire is copied, not a ROS install: the message types ([`message`], CDR by
//! `cdr-encoding`), the keys, liveliness tokens and attachments ([`graph`]), and the
//! participant that declares them ([`Participant`]). What the messages mean to the robot,
//! frames and units included, is converted once, in [`convert`]. `docs/ros2.md` is the
//! user's side of it.

mod cdr;
pub mod convert;
pub mod graph;
pub mod message;
mod participant;

pub use cdr::{CdrError, decode, encode};
pub use graph::{Attachment, NodeName};
pub use message::RosMessage;
pub use participant::{
    NO_TYPE_HASH, Participant, RosInputError, RosPublisher, RosSample, RosSubscription,
};
