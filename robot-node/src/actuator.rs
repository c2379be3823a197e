//! Where a robot's chosen primitive goes, with what the decision cost.

use std::io::Write;
use tracking::ActionReport;
use tracking::action::micros;

/// An actuator that can no longer take actions.
#[derive(Debug, thiserror::Error)]
pub enum ActuatorError {
    #[error("writing actions: {0}")]
    Io(#[from] std::io::Error),
    #[error("actuator transport: {0}")]
    Transport(#[from] wire::WireError),
}

/// A sink for a robot's actions: world-sim ([`crate::ipc::IpcActuator`]), motors, a file.
pub trait Actuator {
    fn act(&mut self, report: &ActionReport) -> Result<(), ActuatorError>;
}

impl<A: Actuator + ?Sized> Actuator for Box<A> {
    fn act(&mut self, report: &ActionReport) -> Result<(), ActuatorError> {
        (**self).act(report)
    }
}

/// Both actuators, in order: a decision to the team's record and to the robot's motors.
impl<A: Actuator, B: Actuator> Actuator for (A, B) {
    fn act(&mut self, report: &ActionReport) -> Result<(), ActuatorError> {
        self.0.act(report)?;
        self.1.act(report)
    }
}

/// Recording actuator: keeps every report.
impl Actuator for Vec<ActionReport> {
    fn act(&mut self, report: &ActionReport) -> Result<(), ActuatorError> {
        self.push(*report);
        Ok(())
    }
}

/// Writes one JSON line per action, with the safety rules that chose it if any did.
pub struct JsonLinesActuator<W>(pub W);

impl<W: Write> Actuator for JsonLinesActuator<W> {
    fn act(&mut self, r: &ActionReport) -> Result<(), ActuatorError> {
        let mut line = serde_json::json!({
            "step": r.step,
            "robot": r.robot,
            "primitive": r.primitive.index(),
            "decision_us": micros(r.decision),
            "compute_us": micros(r.compute),
            "wait_us": micros(r.wait),
            "runnable_us": micros(r.runnable),
            "weights_version": r.weights_version,
        });
        if !r.safety.is_empty() {
            let rules: Vec<&str> = r.safety.iter().map(|rule| rule.name()).collect();
            line["safety"] = rules.into();
        }
        writeln!(self.0, "{line}")?;
        self.0.flush()?;
        Ok(())
    }
}
