//! Slice messages on iceoryx2 ([`SliceMessage`]): a sample's user header over its slice, as
//! long as the message.

use crate::convert::SliceMessage;
use crate::error::{WireError, iceoryx};
use crate::service::Ipc;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::ZeroCopySend;
use std::fmt::Debug;

/// A publisher of messages `M`.
pub type SlicePublisher<M> =
    Publisher<Ipc, [<M as SliceMessage>::Value], <M as SliceMessage>::Header>;

/// Sends `header` over `values` (a [`SliceMessage`]'s parts, made once for every neighbour,
/// or a push held as it was received) on `publisher`, which must have room for them; `what`
/// names the message in an error ([`SliceMessage::WHAT`]).
pub fn send_parts<H, V>(
    publisher: &Publisher<Ipc, [V], H>,
    header: H,
    values: &[V],
    what: &str,
) -> Result<(), WireError>
where
    H: Default + Debug + ZeroCopySend + 'static,
    V: Debug + Copy + ZeroCopySend + 'static,
{
    let mut sample = publisher
        .loan_slice_uninit(values.len())
        .map_err(|e| iceoryx(format!("loan {what} of {} values", values.len()), e))?;
    *sample.user_header_mut() = header;
    sample
        .write_from_slice(values)
        .send()
        .map(drop)
        .map_err(|e| iceoryx(format!("send {what}"), e))
}
