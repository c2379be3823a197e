//! One robot's share of a forward pass, driven exchange by exchange: the run-time path.
//!
//! A robot knows only its features and, per exchange, what its neighbours send. The forward
//! pass of the network splits along those exchanges:
//!
//! 1. [`RobotInference::start`]: the local MLP, then tap 0 of filter 0. Returns the first
//!    [`GnnMessage`] to broadcast, tagged `(step, layer 0, hop 1)`.
//! 2. [`RobotInference::absorb`] with the neighbours' messages of that tag: combines them with
//!    the shift-operator weights (own degree, and the degree each neighbour sends; or, with
//!    [`Attention`](crate::GsoRule::Attention), weights scored from the vectors of the
//!    filter's first hop and kept for its later hops), applies that hop's tap, and returns
//!    the next message, until the last filter is done.
//! 3. The last `absorb` applies the head and returns [`Step::Done`] with the logits and the
//!    action (argmax, ties to the lowest index); with the claims round
//!    ([`claims`](crate::claims)), it returns the claims message instead (tagged
//!    `(step, layer = number of filters, hop 1)`), and one more `absorb` corrects the logits.
//!
//! A filter with `K` taps takes `K - 1` exchanges; at hop `k` a robot sends `S^{k-1} x`
//! restricted to itself, which its neighbours combine into `S^k x`. Everything is plain `f32`
//! arithmetic on preallocated buffers: a step of the paper's network is a few microseconds.

mod claims_round;
mod team;

pub use team::simulate_team;

use crate::architecture::GnnConfig;
use crate::bundle::Bundle;
use crate::claims;
use crate::features::FeatureConfig;
use crate::gso::{ATTENTION_SLOPE, GsoRule};
use crate::weights::{Weights, accumulate, dot};
use crate::{ACTIONS, argmax};
use std::sync::Arc;
use thiserror::Error;
use tracking::{GnnMessage, Primitive, RobotId, SensedTarget, TargetId};

/// A call that does not fit the inference's current stage or shapes.
#[derive(Debug, Error, PartialEq, Eq)]
pub enum StagedError {
    #[error("features have length {found}, the network reads {expected}")]
    FeatureLength { expected: usize, found: usize },
    #[error("absorb called before start")]
    NotStarted,
    #[error("absorb called after the inference finished")]
    Finished,
    #[error(
        "messages tagged (layer {found_layer}, hop {found_hop}) while waiting for (layer {layer}, hop {hop})"
    )]
    WrongStage {
        layer: usize,
        hop: usize,
        found_layer: usize,
        found_hop: usize,
    },
    #[error("a message of step {found} while deciding step {step}")]
    WrongStep { step: u64, found: u64 },
    #[error("neighbour {id} sent a vector of length {found}, expected {expected}")]
    VectorLength {
        id: RobotId,
        expected: usize,
        found: usize,
    },
    #[error("neighbour {id} appears twice in one exchange")]
    DuplicateNeighbour { id: RobotId },
    #[error(
        "neighbour {id} sent a claims message that is not one (probabilities, then ascending (target, mask) pairs)"
    )]
    MalformedClaims { id: RobotId },
}

/// A bundle's network, ready for per-robot inference. Share it between steps (and swap it
/// when new weights arrive) through an `Arc`.
#[derive(Clone, Debug)]
pub struct StagedModel {
    config: GnnConfig,
    features: FeatureConfig,
    weights: Weights,
    width: usize,
}

impl StagedModel {
    pub fn new(bundle: &Bundle) -> StagedModel {
        let config = bundle.manifest().architecture.clone();
        let width = std::iter::once(config.input)
            .chain(config.mlp.iter().copied())
            .chain(config.filters.iter().copied())
            .chain([ACTIONS])
            .chain(config.claims.map(|_| config.head_input() + claims::SIGNALS))
            .chain(config.claims)
            .max()
            .unwrap_or(ACTIONS);
        StagedModel {
            config,
            features: bundle.manifest().features,
            weights: bundle.weights().clone(),
            width,
        }
    }

    pub fn config(&self) -> &GnnConfig {
        &self.config
    }

    /// The features this network reads: extract with `model.features().extract(&obs)`.
    pub fn features(&self) -> &FeatureConfig {
        &self.features
    }

    /// Number of exchanges with neighbours per decision (see [`GnnConfig::exchanges`]).
    pub fn exchanges(&self) -> usize {
        self.config.exchanges()
    }
}

/// What to do next.
#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    /// Broadcast this message, collect the neighbours' messages of the same tag, and pass
    /// them to [`RobotInference::absorb`].
    Send(GnnMessage),
    /// The decision.
    Done {
        logits: [f32; ACTIONS],
        action: Primitive,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    Idle,
    Waiting {
        layer: usize,
        hop: usize,
    },
    /// The claims message is out; the neighbours' claims correct the provisional logits.
    Claims,
    Done,
}

/// One robot's inference state; reuse it across steps (each [`start`](Self::start) resets
/// it), so buffers are allocated once.
#[derive(Clone, Debug)]
pub struct RobotInference {
    model: Arc<StagedModel>,
    step: u64,
    robot: RobotId,
    degree: u32,
    stage: Stage,
    /// Input of the current filter.
    x: Vec<f32>,
    /// The vector sent at the current hop.
    z: Vec<f32>,
    /// Combination of the neighbours' vectors.
    mixed: Vec<f32>,
    /// `b + sum_k (S^k x) H_k` so far.
    acc: Vec<f32>,
    order: Vec<usize>,
    /// The current filter's learned weight of each neighbour, ascending by id (attention).
    edges: Vec<(RobotId, f32)>,
    /// The robot's targets, `(id, primitive mask)` ascending by id (the claims round).
    targets: Vec<(TargetId, u8)>,
    logits: [f32; ACTIONS],
}

impl RobotInference {
    pub fn new(model: Arc<StagedModel>) -> RobotInference {
        let w = model.width;
        RobotInference {
            model,
            step: 0,
            robot: 0,
            degree: 0,
            stage: Stage::Idle,
            x: vec![0.0; w],
            z: vec![0.0; w],
            mixed: vec![0.0; w],
            acc: vec![0.0; w],
            order: Vec::new(),
            edges: Vec::new(),
            targets: Vec::new(),
            logits: [0.0; ACTIONS],
        }
    }

    pub fn model(&self) -> &Arc<StagedModel> {
        &self.model
    }

    /// Begins robot `robot`'s decision of `step` from its `features`, its `degree` (the
    /// number of neighbours within `r_c` it sees, which it also sends to them) and the
    /// `targets` it observes (read only by the claims round).
    pub fn start(
        &mut self,
        step: u64,
        robot: RobotId,
        features: &[f32],
        degree: u32,
        targets: &[SensedTarget],
    ) -> Result<Step, StagedError> {
        let model = Arc::clone(&self.model);
        let input = model.config.input;
        if features.len() != input {
            return Err(StagedError::FeatureLength {
                expected: input,
                found: features.len(),
            });
        }
        self.step = step;
        self.robot = robot;
        self.degree = degree;
        claims::sorted_targets(targets, &mut self.targets);
        let mut width = input;
        self.x[..width].copy_from_slice(features);
        for dense in &model.weights.mlp {
            let out = &mut self.acc[..dense.output];
            dense.apply(&self.x[..width], out);
            width = dense.output;
            relu_into(&self.acc[..width], &mut self.x[..width]);
        }
        Ok(self.begin_layer(&model, 0))
    }

    /// Absorbs the neighbours' messages of the exchange in progress (any order; a neighbour
    /// that missed its deadline is simply absent) and moves to the next exchange or the
    /// decision.
    pub fn absorb(&mut self, neighbours: &[GnnMessage]) -> Result<Step, StagedError> {
        let (layer, hop) = match self.stage {
            Stage::Idle => return Err(StagedError::NotStarted),
            Stage::Done => return Err(StagedError::Finished),
            Stage::Claims => return self.absorb_claims(neighbours),
            Stage::Waiting { layer, hop } => (layer, hop),
        };
        let model = Arc::clone(&self.model);
        let filter = &model.weights.filters[layer];
        let width = filter.input;
        for n in neighbours {
            self.check(n, layer, hop, Some(width))?;
        }
        self.sort_senders(neighbours)?;
        if hop == 1 {
            self.score_edges(&model, layer, neighbours);
        }
        let mixed = &mut self.mixed[..width];
        mixed.fill(0.0);
        for &i in &self.order {
            let n = &neighbours[i];
            let s = match model.config.gso {
                GsoRule::Attention => match self.edges.binary_search_by_key(&n.sender, |e| e.0) {
                    Ok(k) => self.edges[k].1,
                    // Absent at the filter's first hop: no weight to give it.
                    Err(_) => continue,
                },
                rule => rule.weight(self.degree, n.degree),
            };
            for (m, v) in mixed.iter_mut().zip(&n.vector) {
                *m += s * v;
            }
        }
        accumulate(
            &filter.taps[hop],
            filter.output,
            mixed,
            &mut self.acc[..filter.output],
        );
        if hop + 1 < model.config.taps {
            self.z[..width].copy_from_slice(mixed);
            self.stage = Stage::Waiting {
                layer,
                hop: hop + 1,
            };
            return Ok(self.send(layer, hop + 1, width));
        }
        relu_into(&self.acc[..filter.output], &mut self.x[..filter.output]);
        Ok(self.begin_layer(&model, layer + 1))
    }

    /// Orders `neighbours` by sender in `self.order`, so sums run in ascending id order, as
    /// the batched product's do, whatever the arrival order; refuses a sender heard twice.
    fn sort_senders(&mut self, neighbours: &[GnnMessage]) -> Result<(), StagedError> {
        self.order.clear();
        self.order.extend(0..neighbours.len());
        self.order.sort_unstable_by_key(|&i| neighbours[i].sender);
        match self
            .order
            .windows(2)
            .find(|w| neighbours[w[0]].sender == neighbours[w[1]].sender)
        {
            Some(w) => Err(StagedError::DuplicateNeighbour {
                id: neighbours[w[0]].sender,
            }),
            None => Ok(()),
        }
    }

    /// With a learned operator, weighs the neighbours of filter `layer` from the vectors of
    /// its first hop (each neighbour's filter input, and `self.z`, the robot's own):
    /// a softmax of the scores over the neighbours present, in ascending id order.
    fn score_edges(&mut self, model: &StagedModel, layer: usize, neighbours: &[GnnMessage]) {
        self.edges.clear();
        let Some(attention) = &model.weights.filters[layer].attention else {
            return;
        };
        let width = model.weights.filters[layer].input;
        let own = dot(&attention.own, &self.z[..width]);
        let mut max = f32::NEG_INFINITY;
        for &i in &self.order {
            let n = &neighbours[i];
            let score = own + dot(&attention.neighbour, &n.vector);
            let score = if score < 0.0 {
                score * ATTENTION_SLOPE
            } else {
                score
            };
            max = max.max(score);
            self.edges.push((n.sender, score));
        }
        let mut total = 0.0;
        for (_, e) in &mut self.edges {
            *e = (*e - max).exp();
            total += *e;
        }
        for (_, e) in &mut self.edges {
            *e /= total;
        }
    }

    /// Whether `m` belongs to the exchange `(layer, hop)` in progress and has its width.
    fn check(
        &self,
        m: &GnnMessage,
        layer: usize,
        hop: usize,
        width: Option<usize>,
    ) -> Result<(), StagedError> {
        if m.step != self.step {
            return Err(StagedError::WrongStep {
                step: self.step,
                found: m.step,
            });
        }
        if (usize::from(m.layer), usize::from(m.hop)) != (layer, hop) {
            return Err(StagedError::WrongStage {
                layer,
                hop,
                found_layer: m.layer.into(),
                found_hop: m.hop.into(),
            });
        }
        if width.is_some_and(|w| m.vector.len() != w) {
            return Err(StagedError::VectorLength {
                id: m.sender,
                expected: width.unwrap_or_default(),
                found: m.vector.len(),
            });
        }
        Ok(())
    }

    /// The logits once [`Step::Done`] was returned.
    pub fn logits(&self) -> Option<[f32; ACTIONS]> {
        (self.stage == Stage::Done).then_some(self.logits)
    }

    /// Starts filter `layer` (its tap 0), skipping filters with no exchange, or applies the
    /// head after the last one. `self.x` holds the filter's input.
    fn begin_layer(&mut self, model: &StagedModel, mut layer: usize) -> Step {
        while let Some(filter) = model.weights.filters.get(layer) {
            let acc = &mut self.acc[..filter.output];
            acc.copy_from_slice(&filter.bias);
            accumulate(&filter.taps[0], filter.output, &self.x[..filter.input], acc);
            if model.config.taps > 1 {
                self.z[..filter.input].copy_from_slice(&self.x[..filter.input]);
                self.stage = Stage::Waiting { layer, hop: 1 };
                return self.send(layer, 1, filter.input);
            }
            relu_into(&self.acc[..filter.output], &mut self.x[..filter.output]);
            layer += 1;
        }
        let head = &model.weights.head;
        head.apply(&self.x[..head.input], &mut self.logits);
        if model.weights.claims.is_some() {
            return self.send_claims(layer);
        }
        self.done()
    }

    fn done(&mut self) -> Step {
        self.stage = Stage::Done;
        Step::Done {
            logits: self.logits,
            action: argmax(&self.logits),
        }
    }

    fn send(&self, layer: usize, hop: usize, width: usize) -> Step {
        Step::Send(self.message(layer, hop, self.z[..width].to_vec()))
    }

    fn message(&self, layer: usize, hop: usize, vector: Vec<f32>) -> GnnMessage {
        GnnMessage {
            step: self.step,
            layer: layer as u16,
            hop: hop as u16,
            sender: self.robot,
            degree: self.degree,
            vector,
        }
    }
}

fn relu_into(from: &[f32], to: &mut [f32]) {
    for (t, f) in to.iter_mut().zip(from) {
        *t = f.max(0.0);
    }
}
