//! The decision log: a JSON line per decision (step, primitive, weights version, logits, and
//! when the robot received its observation and decided, on its own clock), for checking a
//! policy offline and laying several robots' decisions side by side in time.

use crate::policy::Decision;
use serde::Serialize;
use std::io::Write;
use tracking::RobotId;

/// A sink of a robot's decisions, one JSON line each, flushed as written.
pub struct DecisionLog {
    out: Box<dyn Write>,
}

/// One line of the decision log. Its keys are in alphabetical order, as the log has always
/// had them.
#[derive(Serialize)]
struct DecisionLine {
    decided_unix_ns: u64,
    /// As `f64`, as the log has always written them.
    logits: Option<[f64; tracking::Primitive::COUNT]>,
    primitive: usize,
    received_unix_ns: u64,
    robot: RobotId,
    step: u64,
    weights_version: u32,
}

impl DecisionLog {
    /// A log written to `out`.
    pub fn new(out: impl Write + 'static) -> DecisionLog {
        DecisionLog { out: Box::new(out) }
    }

    /// Appends robot `robot`'s decision at `step`, decided at `decided_unix_ns`, `latency`
    /// after its observation arrived.
    pub fn write(
        &mut self,
        robot: RobotId,
        step: u64,
        decision: &Decision,
        decided_unix_ns: u64,
        latency: std::time::Duration,
    ) -> std::io::Result<()> {
        let latency = u64::try_from(latency.as_nanos()).unwrap_or(u64::MAX);
        let line = DecisionLine {
            decided_unix_ns,
            logits: decision.logits.map(|l| l.map(f64::from)),
            primitive: decision.primitive.index(),
            received_unix_ns: decided_unix_ns.saturating_sub(latency),
            robot,
            step,
            weights_version: decision.weights_version,
        };
        serde_json::to_writer(&mut self.out, &line)?;
        writeln!(self.out)?;
        self.out.flush()
    }
}
