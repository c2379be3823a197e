//! The claims round's share of a robot's inference ([`crate::claims`]): the claims message
//! after the head, and the correction of the provisional logits by the neighbours' claims.

use super::{RobotInference, Stage, StagedError, Step, relu_into};
use crate::ACTIONS;
use crate::claims::{self, Claims};
use std::sync::Arc;
use tracking::GnnMessage;

impl RobotInference {
    /// After the head: sends the provisional choice and the robot's targets, tagged
    /// `(layer, hop 1)` with `layer` the number of filters.
    pub(super) fn send_claims(&mut self, layer: usize) -> Step {
        let mut vector = Vec::with_capacity(ACTIONS + 2 * self.targets.len());
        claims::encode(
            &claims::probabilities(&self.logits),
            &self.targets,
            &mut vector,
        );
        self.stage = Stage::Claims;
        Step::Send(self.message(layer, 1, vector))
    }

    /// The claims round's end: the neighbours' claims (and the robot's own targets) give the
    /// claims head's signals, whose output corrects the provisional logits.
    pub(super) fn absorb_claims(&mut self, neighbours: &[GnnMessage]) -> Result<Step, StagedError> {
        let model = Arc::clone(&self.model);
        let layer = model.config.filters.len();
        let mut heard = Vec::with_capacity(neighbours.len());
        for n in neighbours {
            self.check(n, layer, 1, None)?;
            let claims =
                Claims::decode(&n.vector).ok_or(StagedError::MalformedClaims { id: n.sender })?;
            heard.push((n.sender, claims));
        }
        self.sort_senders(neighbours)?;
        let signals = claims::signals(
            self.robot,
            &self.logits,
            &self.targets,
            self.order.iter().map(|&i| heard[i]),
        );
        let head = model
            .weights
            .claims
            .as_ref()
            .expect("a claims stage has a claims head");
        let width = model.config.head_input();
        self.z[..width].copy_from_slice(&self.x[..width]);
        self.z[width..width + signals.len()].copy_from_slice(&signals);
        let hidden = &mut self.acc[..head.hidden.output];
        head.hidden.apply(&self.z[..head.hidden.input], hidden);
        relu_into(
            &self.acc[..head.hidden.output],
            &mut self.mixed[..head.hidden.output],
        );
        let mut correction = [0.0; ACTIONS];
        head.out
            .apply(&self.mixed[..head.out.input], &mut correction);
        for (l, c) in self.logits.iter_mut().zip(correction) {
            *l += c;
        }
        Ok(self.done())
    }
}
