//! [`ActionReport`] <-> [`WireAction`].

use super::{Discarded, same_run};
use crate::payload::WireAction;
use std::time::Duration;
use tracking::{ActionReport, MessagesSent, Primitive};

/// The payload of `r` in run `run`.
pub fn encode_action(r: &ActionReport, run: u64) -> WireAction {
    WireAction {
        run,
        step: r.step,
        robot: r.robot,
        primitive: r.primitive as u8,
        decision_ns: nanos(r.decision),
        compute_ns: nanos(r.compute),
        wait_ns: nanos(r.wait),
        weights_version: r.weights_version,
        staged_version: r.staged_version,
        rejected_version: r.rejected_version,
        neighbours: r.neighbours,
        missed: r.missed,
        first_contacts_missed: r.first_contacts_missed,
        sent_local: r.sent.local,
        sent_network: r.sent.network,
        dropped_network: r.sent.network_dropped,
        bytes_network: r.sent.network_bytes,
        ..WireAction::default()
    }
}

/// Reads an action of run `run`. A primitive index that names no primitive is read as
/// staying in place, with a warning: the robot answered, its answer is unusable.
pub fn decode_action(wire: &WireAction, run: u64) -> Result<ActionReport, Discarded> {
    same_run(run, wire.run)?;
    let primitive = Primitive::from_index(wire.primitive as usize).unwrap_or_else(|| {
        tracing::warn!(
            robot = wire.robot,
            step = wire.step,
            index = wire.primitive,
            "action names no primitive: read as stay"
        );
        Primitive::Stay
    });
    Ok(ActionReport {
        step: wire.step,
        robot: wire.robot,
        primitive,
        decision: Duration::from_nanos(wire.decision_ns),
        compute: Duration::from_nanos(wire.compute_ns),
        wait: Duration::from_nanos(wire.wait_ns),
        weights_version: wire.weights_version,
        staged_version: wire.staged_version,
        rejected_version: wire.rejected_version,
        neighbours: wire.neighbours,
        missed: wire.missed,
        first_contacts_missed: wire.first_contacts_missed,
        sent: MessagesSent {
            local: wire.sent_local,
            network: wire.sent_network,
            network_dropped: wire.dropped_network,
            network_bytes: wire.bytes_network,
        },
    })
}

fn nanos(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actions_round_trip() {
        let report = ActionReport {
            decision: Duration::from_nanos(1500),
            compute: Duration::from_nanos(700),
            wait: Duration::from_nanos(600),
            weights_version: 2,
            staged_version: 3,
            neighbours: 4,
            missed: 1,
            first_contacts_missed: 2,
            sent: MessagesSent {
                local: 3,
                network: 2,
                network_dropped: 1,
                network_bytes: 640,
            },
            ..ActionReport::of(5, 6, Primitive::Left)
        };
        let wire = encode_action(&report, 11);
        assert_eq!(decode_action(&wire, 11).unwrap(), report);
        assert!(decode_action(&wire, 12).is_err());
    }
}
