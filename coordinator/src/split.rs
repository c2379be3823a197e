//! A split of a data set as the network's inputs: features, shift operators, the expert's
//! labels and, for scoring, each team's coverage table (for the coverage term, its incidence).

use crate::coverage_loss::{IncidenceTensor, TeamIncidence};
use crate::dataset::Example;
use crate::expert::Expert;
use crate::inputs::TeamInputs;
use crate::soft_labels::soft_labels;
use burn::prelude::*;
use gnn::{ClaimsTensors, Gnn};
use models::claims::TeamClaims;
use models::{GsoRule, argmax};
use tracking::{CoverageTable, Primitive};

/// What a split holds besides the features and labels.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SplitOptions {
    /// Keep each team's coverage table and the expert's coverage, to score on the split.
    pub tables: bool,
    /// Compute soft labels at this temperature ([`crate::soft_labels`]).
    pub soft_labels: Option<f32>,
    /// Keep each team's claims inputs, for a network with the claims round.
    pub claims: bool,
    /// Keep each team's incidence, for the coverage term of the loss.
    pub incidence: bool,
    /// The labels learned from; the expert's coverage kept for scores stays greedy's.
    pub expert: Expert,
}

/// The teams of one split as network inputs, with the expert's labels.
pub(crate) struct Split {
    pub robots: usize,
    width: usize,
    features: Vec<f32>,
    gso: Vec<f32>,
    labels: Vec<i64>,
    /// Soft labels, `Primitive::COUNT` a robot, if asked for.
    soft: Vec<f32>,
    tables: Vec<CoverageTable>,
    expert_covered: Vec<usize>,
    claims: Vec<TeamClaims>,
    incidence: Vec<TeamIncidence>,
}

/// One batch of teams: features `[B, N, F]`, operator `[B, N, N]`, labels `[B N]` and, if the
/// split has them, soft labels `[B N, 5]`.
pub(crate) struct Batch {
    pub x: Tensor<3>,
    pub s: Tensor<3>,
    pub y: Tensor<1, Int>,
    pub soft: Option<Tensor<2>>,
    pub claims: Option<ClaimsTensors>,
    pub incidence: Option<IncidenceTensor>,
}

/// One part of a split, as a thread computes it.
#[derive(Default)]
struct Part {
    labels: Vec<i64>,
    features: Vec<f32>,
    gso: Vec<f32>,
    soft: Vec<f32>,
    tables: Vec<CoverageTable>,
    expert: Vec<usize>,
    claims: Vec<TeamClaims>,
    incidence: Vec<TeamIncidence>,
}

impl Split {
    pub fn new(
        examples: &[Example],
        set: &models::FeatureConfig,
        rule: GsoRule,
        options: SplitOptions,
    ) -> Split {
        let robots = examples.first().map_or(0, |e| e.labels.len());
        let width = set.width();
        let threads = support::cores();
        let chunk = examples.len().div_ceil(threads).max(1);
        let parts: Vec<Part> = std::thread::scope(|s| {
            let handles: Vec<_> = examples
                .chunks(chunk)
                .map(|examples| s.spawn(move || part(examples, set, rule, options)))
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("feature thread"))
                .collect()
        });
        let mut split = Split {
            robots,
            width,
            features: Vec::new(),
            gso: Vec::new(),
            labels: Vec::new(),
            soft: Vec::new(),
            tables: Vec::new(),
            expert_covered: Vec::new(),
            claims: Vec::new(),
            incidence: Vec::new(),
        };
        for p in parts {
            split.labels.extend(p.labels);
            split.features.extend(p.features);
            split.gso.extend(p.gso);
            split.soft.extend(p.soft);
            split.tables.extend(p.tables);
            split.expert_covered.extend(p.expert);
            split.claims.extend(p.claims);
            split.incidence.extend(p.incidence);
        }
        split
    }

    pub fn len(&self) -> usize {
        self.labels.len() / self.robots.max(1)
    }

    /// The teams `ids` as tensors.
    pub fn batch(&self, ids: &[usize], device: &Device) -> Batch {
        let (n, f) = (self.robots, self.width);
        let mut x = Vec::with_capacity(ids.len() * n * f);
        let mut s = Vec::with_capacity(ids.len() * n * n);
        let mut y = Vec::with_capacity(ids.len() * n);
        let mut soft = Vec::new();
        let k = Primitive::COUNT;
        for &i in ids {
            x.extend_from_slice(&self.features[i * n * f..(i + 1) * n * f]);
            s.extend_from_slice(&self.gso[i * n * n..(i + 1) * n * n]);
            y.extend_from_slice(&self.labels[i * n..(i + 1) * n]);
            if !self.soft.is_empty() {
                soft.extend_from_slice(&self.soft[i * n * k..(i + 1) * n * k]);
            }
        }
        let b = ids.len();
        let claims = (!self.claims.is_empty()).then(|| {
            let teams: Vec<&TeamClaims> = ids.iter().map(|&i| &self.claims[i]).collect();
            ClaimsTensors::of(&teams, n, device)
        });
        let incidence = (!self.incidence.is_empty()).then(|| {
            let teams: Vec<&TeamIncidence> = ids.iter().map(|&i| &self.incidence[i]).collect();
            IncidenceTensor::of(&teams, n, device)
        });
        Batch {
            x: Tensor::from_data(TensorData::new(x, [b, n, f]), device),
            s: Tensor::from_data(TensorData::new(s, [b, n, n]), device),
            y: Tensor::from_data(TensorData::new(y, [b * n]), device),
            soft: (!soft.is_empty())
                .then(|| Tensor::from_data(TensorData::new(soft, [b * n, k]), device)),
            claims,
            incidence,
        }
    }
}

/// The inputs of `examples`.
fn part(
    examples: &[Example],
    set: &models::FeatureConfig,
    rule: GsoRule,
    options: SplitOptions,
) -> Part {
    let mut part = Part::default();
    for ex in examples {
        let observations = ex.world.observations(0);
        let team = TeamInputs::from_observations(&observations, ex.world.graph(), set);
        part.features.extend_from_slice(&team.features);
        part.gso.extend_from_slice(&team.gso(rule));
        if options.claims {
            part.claims.push(TeamClaims::of(&observations, &team.graph));
        }
        let needs_table = options.tables
            || options.incidence
            || options.soft_labels.is_some()
            || options.expert != Expert::Greedy;
        let table = needs_table.then(|| ex.world.coverage_table());
        let labels = match &table {
            Some(table) => options.expert.labels(table, &ex.labels),
            None => ex.labels.clone(),
        };
        part.labels.extend(labels.iter().map(|&p| p as i64));
        if let Some(table) = table {
            if let Some(temperature) = options.soft_labels {
                part.soft.extend(soft_labels(&table, &labels, temperature));
            }
            if options.incidence {
                let greedy = table.objective(&ex.labels);
                part.incidence
                    .push(TeamIncidence::of(&observations, greedy));
            }
            if options.tables {
                part.expert.push(table.objective(&ex.labels));
                part.tables.push(table);
            }
        }
    }
    part
}

/// Accuracy against the labels learned and coverage ratio to greedy's of `gnn` on `split`
/// (which must hold its tables).
pub(crate) fn score(gnn: &Gnn, split: &Split, device: &Device) -> (f64, f64) {
    let ids: Vec<usize> = (0..split.len()).collect();
    let (mut correct, mut covered, mut expert) = (0usize, 0usize, 0usize);
    for chunk in ids.chunks(256) {
        let batch = split.batch(chunk, device);
        let logits: Vec<f32> = gnn
            .forward_batch(batch.x, batch.s, batch.claims.as_ref())
            .into_data()
            .try_into_vec_as::<f32>()
            .expect("f32 logits");
        for (k, &i) in chunk.iter().enumerate() {
            let n = split.robots;
            let actions: Vec<_> = (0..n)
                .map(|r| argmax(&logits[(k * n + r) * 5..(k * n + r + 1) * 5]))
                .collect();
            correct += actions
                .iter()
                .zip(&split.labels[i * n..(i + 1) * n])
                .filter(|(a, l)| **a as i64 == **l)
                .count();
            covered += split.tables[i].objective(&actions);
            expert += split.expert_covered[i];
        }
    }
    let rows = (split.len() * split.robots).max(1);
    (
        correct as f64 / rows as f64,
        covered as f64 / expert.max(1) as f64,
    )
}
