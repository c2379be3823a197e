//! A robot's inbox of GNN messages: the one topic whose payload is a slice, so that the wire
//! carries whatever width the network sends.

use crate::error::{WireError, iceoryx};
use crate::payload::WireGnnHeader;
use crate::service::{Ipc, RunName};
use crate::topic::{TopicKind, if_created, with_limits};
use iceoryx2::node::Node;
use iceoryx2::service::port_factory::publish_subscribe;
use tracking::RobotId;

/// A robot's opened GNN inbox: vectors of any length, each under a [`WireGnnHeader`].
pub type GnnInbox = publish_subscribe::PortFactory<Ipc, [f32], WireGnnHeader>;

/// The builder of robot `robot`'s GNN inbox, with the topic's limits.
fn gnn_inbox_builder(
    node: &Node<Ipc>,
    run: &RunName,
    robot: RobotId,
) -> Result<
    iceoryx2::service::builder::publish_subscribe::Builder<[f32], WireGnnHeader, Ipc>,
    WireError,
> {
    let topic = TopicKind::Gnn(robot);
    Ok(with_limits!(
        node.service_builder(&topic.path(run)?)
            .publish_subscribe::<[f32]>()
            .user_header::<WireGnnHeader>(),
        topic.limits()
    ))
}

/// Opens (or creates) robot `robot`'s GNN inbox. A vector is a slice, so the wire carries
/// whatever width the network sends: a publisher is created with room for the widest
/// vector its robot has sent (at least [`GNN_INITIAL_VECTOR`]), and created again, wider,
/// when a pushed network sends a wider one.
pub fn open_gnn_inbox(
    node: &Node<Ipc>,
    run: &RunName,
    robot: RobotId,
) -> Result<GnnInbox, WireError> {
    gnn_inbox_builder(node, run, robot)?
        .open_or_create()
        .map_err(|e| {
            iceoryx(
                format!("open the gnn inbox of robot {robot} of run `{run}`"),
                e,
            )
        })
}

/// Opens robot `robot`'s GNN inbox if the robot has created it (see
/// [`open_existing_topic`]).
pub fn open_existing_gnn_inbox(
    node: &Node<Ipc>,
    run: &RunName,
    robot: RobotId,
) -> Result<Option<GnnInbox>, WireError> {
    if_created(gnn_inbox_builder(node, run, robot)?.open(), || {
        what(robot, run)
    })
}

/// Values a publisher on a GNN inbox has room for at first: the shipped networks' widest
/// message, a claims message (5 values and 2 per target its sender sees: 83 for the 39
/// targets seen at most over 4,000 readings of the `paper` preset), with room to spare. A
/// narrower start would open every link's publisher again, wider, at the first claims
/// message past it.
pub const GNN_INITIAL_VECTOR: usize = 128;

fn what(robot: RobotId, run: &RunName) -> String {
    format!("open the gnn inbox of robot {robot} of run `{run}`")
}
