//! [`Control`] <-> [`WireControl`].

use super::{Discarded, Message, same_run};
use crate::payload::{CONTROL_STOP, WireControl};
use tracking::Control;
use tracking::observation::Repair;

impl Message for Control {
    type Payload = WireControl;

    fn to_payload(&self, run: u64, out: &mut WireControl) -> Vec<Repair> {
        *out = match self {
            Control::Stop { last_step } => WireControl {
                run,
                kind: CONTROL_STOP,
                step: *last_step,
                ..WireControl::default()
            },
        };
        Vec::new()
    }

    /// A kind this build does not know is malformed (the crate's one rule for a bad field).
    fn from_payload(wire: &WireControl, run: u64) -> Result<Control, Discarded> {
        same_run(run, wire.run)?;
        match wire.kind {
            CONTROL_STOP => Ok(Control::Stop {
                last_step: wire.step,
            }),
            other => Err(Discarded::Malformed(format!(
                "unknown control kind {other}"
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stop_round_trips_and_unknown_kinds_are_malformed() {
        let stop = Control::Stop { last_step: 41 };
        let wire = stop.payload(5);
        assert_eq!(Control::from_payload(&wire, 5), Ok(stop));
        assert!(Control::from_payload(&wire, 6).is_err());
        let unknown = WireControl { kind: 99, ..wire };
        assert!(matches!(
            Control::from_payload(&unknown, 5),
            Err(Discarded::Malformed(_))
        ));
    }
}
