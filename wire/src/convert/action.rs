//! [`ActionReport`] <-> [`WireAction`].

use super::{Discarded, Message, same_run};
use crate::payload::WireAction;
use std::time::Duration;
use tracking::observation::Repair;
use tracking::{ActionReport, MessagesSent, Primitive, Rules};

impl Message for ActionReport {
    type Payload = WireAction;

    fn to_payload(&self, run: u64, out: &mut WireAction) -> Vec<Repair> {
        *out = WireAction {
            run,
            step: self.step,
            robot: self.robot,
            primitive: self.primitive as u8,
            safety: self.safety.bits(),
            decision_ns: nanos(self.decision),
            compute_ns: nanos(self.compute),
            wait_ns: nanos(self.wait),
            runnable_ns: nanos(self.runnable),
            weights_version: self.weights_version,
            staged_version: self.staged_version,
            rejected_version: self.rejected_version,
            neighbours: self.neighbours,
            missed: self.missed,
            first_contacts_missed: self.first_contacts_missed,
            sent_local: self.sent.local,
            sent_network: self.sent.network,
            dropped_network: self.sent.network_dropped,
            bytes_network: self.sent.network_bytes,
            ..WireAction::default()
        };
        Vec::new()
    }

    /// A primitive index that names no primitive, or a safety bit that names no rule, is
    /// malformed: the robot answered, but
    /// nothing in its answer says how it moves (the crate's one rule for a bad field).
    fn from_payload(wire: &WireAction, run: u64) -> Result<ActionReport, Discarded> {
        same_run(run, wire.run)?;
        let primitive = Primitive::from_index(wire.primitive as usize).ok_or_else(|| {
            Discarded::Malformed(format!(
                "robot {}'s action at step {} names primitive {}",
                wire.robot, wire.step, wire.primitive
            ))
        })?;
        let safety = Rules::from_bits(wire.safety).ok_or_else(|| {
            Discarded::Malformed(format!(
                "robot {}'s action at step {} names safety rules {:#04x}",
                wire.robot, wire.step, wire.safety
            ))
        })?;
        Ok(ActionReport {
            step: wire.step,
            robot: wire.robot,
            primitive,
            safety,
            decision: Duration::from_nanos(wire.decision_ns),
            compute: Duration::from_nanos(wire.compute_ns),
            wait: Duration::from_nanos(wire.wait_ns),
            runnable: Duration::from_nanos(wire.runnable_ns),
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
            runnable: Duration::from_nanos(200),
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
            safety: "geofence,separation".parse().unwrap(),
            ..ActionReport::of(5, 6, Primitive::Left)
        };
        let mut wire = report.payload(11);
        assert_eq!(ActionReport::from_payload(&wire, 11).unwrap(), report);
        assert!(ActionReport::from_payload(&wire, 12).is_err());
        wire.safety = 0x80;
        assert!(ActionReport::from_payload(&wire, 11).is_err());
    }
}
