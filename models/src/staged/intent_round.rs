//! The intent round's share of a robot's inference ([`crate::intent`]): the intent message
//! after the head, and the correction of the provisional logits by the neighbours' intents.

use super::{RobotInference, Stage, StagedError, Step, relu_into};
use crate::ACTIONS;
use crate::intent::{self, Intent};
use std::sync::Arc;
use tracking::GnnMessage;

impl RobotInference {
    /// After the head: sends the provisional choice and the robot's targets, tagged
    /// `(layer, hop 1)` with `layer` the number of filters.
    pub(super) fn send_intent(&mut self, layer: usize) -> Step {
        let mut vector = Vec::with_capacity(ACTIONS + 2 * self.targets.len());
        intent::encode(
            &intent::probabilities(&self.logits),
            &self.targets,
            &mut vector,
        );
        self.stage = Stage::Intent;
        Step::Send(self.message(layer, 1, vector))
    }

    /// The intent round's end: the neighbours' intents (and the robot's own targets) give the
    /// intent head's signals, whose output corrects the provisional logits.
    pub(super) fn absorb_intents(
        &mut self,
        neighbours: &[GnnMessage],
    ) -> Result<Step, StagedError> {
        let model = Arc::clone(&self.model);
        let layer = model.config.filters.len();
        let mut intents = Vec::with_capacity(neighbours.len());
        for n in neighbours {
            self.check(n, layer, 1, None)?;
            let intent =
                Intent::decode(&n.vector).ok_or(StagedError::MalformedIntent { id: n.sender })?;
            intents.push((n.sender, intent));
        }
        self.sort_senders(neighbours)?;
        let signals = intent::signals(
            self.robot,
            &self.logits,
            &self.targets,
            self.order.iter().map(|&i| intents[i]),
        );
        let head = model
            .weights
            .intent
            .as_ref()
            .expect("an intent stage has an intent head");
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
