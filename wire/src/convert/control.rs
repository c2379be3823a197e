//! [`Control`] <-> [`WireControl`].

use super::{Discarded, same_run};
use crate::payload::{CONTROL_STOP, WireControl};
use tracking::Control;

/// The payload of `control` in run `run`.
pub fn encode_control(control: Control, run: u64) -> WireControl {
    match control {
        Control::Stop { last_step } => WireControl {
            run,
            kind: CONTROL_STOP,
            step: last_step,
            ..WireControl::default()
        },
    }
}

/// The command of run `run` a payload carries; `None` for a kind this build does not know.
pub fn decode_control(wire: &WireControl, run: u64) -> Result<Option<Control>, Discarded> {
    same_run(run, wire.run)?;
    Ok((wire.kind == CONTROL_STOP).then_some(Control::Stop {
        last_step: wire.step,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stop_round_trips() {
        let stop = Control::Stop { last_step: 41 };
        let wire = encode_control(stop, 5);
        assert_eq!(decode_control(&wire, 5), Ok(Some(stop)));
        assert!(decode_control(&wire, 6).is_err());
        let unknown = WireControl { kind: 99, ..wire };
        assert_eq!(decode_control(&unknown, 5), Ok(None));
    }
}
