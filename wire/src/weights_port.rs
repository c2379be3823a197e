//! Publishing a weights bundle on a run's weights service: what a coordinator's push and
//! world-sim's copy for late joiners both do.

use crate::convert::SliceMessage;
use crate::service::RunName;
use crate::slice_port::{SlicePublisher, send_parts};
use crate::topic::{TopicKind, with_limits};
use crate::{Ipc, WireError, WireWeightsHeader, iceoryx};
use iceoryx2::node::Node;
use iceoryx2::service::port_factory::publish_subscribe;
use tracking::rollout::PushedWeights;

/// The opened weights service: bundle bytes with a [`WireWeightsHeader`].
pub type WeightsService = publish_subscribe::PortFactory<Ipc, [u8], WireWeightsHeader>;

/// Opens (or creates) the run's weights service: a byte slice per bundle.
pub fn open_weights(node: &Node<Ipc>, run: &RunName) -> Result<WeightsService, WireError> {
    with_limits!(
        node.service_builder(&TopicKind::Weights.path(run)?)
            .publish_subscribe::<[u8]>()
            .user_header::<WireWeightsHeader>(),
        TopicKind::Weights.limits()
    )
    .open_or_create()
    .map_err(|e| iceoryx(format!("open the weights of run `{run}`"), e))
}

/// A publisher of weights bundles.
pub type WeightsPublisher = SlicePublisher<PushedWeights>;

/// Sends `bytes` under `header` on `service` from a new publisher, which is returned: while
/// it lives, subscribers that connect later receive the bundle from its history.
pub fn publish_weights(
    service: &WeightsService,
    header: WireWeightsHeader,
    bytes: &[u8],
) -> Result<WeightsPublisher, WireError> {
    let publisher = service
        .publisher_builder()
        .initial_max_slice_len(bytes.len().max(1))
        .create()
        .map_err(|e| iceoryx("create a weights publisher", e))?;
    send_parts(&publisher, header, bytes, PushedWeights::WHAT)?;
    Ok(publisher)
}
