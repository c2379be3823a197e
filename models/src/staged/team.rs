//! The staged path for a whole team in one process: the reference the robot processes are
//! tested against, and the run-time arithmetic without processes.

use super::{RobotInference, StagedError, StagedModel, Step};
use crate::ACTIONS;
use std::sync::Arc;
use tracking::graph::CommGraph;
use tracking::{GnnMessage, RobotId, SensedTarget};

/// Runs the staged path for a whole team in one process, passing messages along `graph` as
/// the robot processes would: the reference the runtime is tested against, and a way to
/// evaluate the exact run-time arithmetic without processes. `features` holds one row per
/// robot, `targets` each robot's observed targets.
pub fn simulate_team(
    model: &Arc<StagedModel>,
    features: &[f32],
    targets: &[&[SensedTarget]],
    graph: &CommGraph,
) -> Result<Vec<[f32; ACTIONS]>, StagedError> {
    let n = graph.len();
    let input = model.config.input;
    if features.len() != n * input {
        return Err(StagedError::FeatureLength {
            expected: n * input,
            found: features.len(),
        });
    }
    let mut robots: Vec<RobotInference> = (0..n)
        .map(|_| RobotInference::new(Arc::clone(model)))
        .collect();
    // One message per robot (None once a robot is done).
    let mut outbox: Vec<Option<GnnMessage>> = Vec::with_capacity(n);
    let mut logits = vec![[0.0; ACTIONS]; n];
    let record = |step: Step, i: usize, logits: &mut Vec<[f32; ACTIONS]>| match step {
        Step::Send(m) => Some(m),
        Step::Done { logits: l, .. } => {
            logits[i] = l;
            None
        }
    };
    for (i, robot) in robots.iter_mut().enumerate() {
        let degree = graph.neighbours(i).len() as u32;
        let step = robot.start(
            0,
            i as RobotId,
            &features[i * input..(i + 1) * input],
            degree,
            targets.get(i).copied().unwrap_or_default(),
        )?;
        outbox.push(record(step, i, &mut logits));
    }
    while outbox.iter().any(Option::is_some) {
        let mut next = Vec::with_capacity(n);
        for (i, robot) in robots.iter_mut().enumerate() {
            if outbox[i].is_none() {
                next.push(None);
                continue;
            }
            let inbox: Vec<GnnMessage> = graph
                .neighbours(i)
                .iter()
                .filter_map(|&j| outbox[j as usize].clone())
                .collect();
            let step = robot.absorb(&inbox)?;
            next.push(record(step, i, &mut logits));
        }
        outbox = next;
    }
    Ok(logits)
}
