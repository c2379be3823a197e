//! Imitation training: the GNN learns the expert's choices ([`crate::expert`]) with burn.
//!
//! Adam with cosine annealing of the learning rate over all steps, cross-entropy over every
//! robot of every team in a batch. After each epoch the network is scored on validation
//! instances by what matters, the targets its choices cover relative to the expert's, and
//! the best epoch by that ratio is kept (accuracy alone rewards copying easy robots).

use crate::coverage_loss::expected_coverage;
use crate::dataset::{Dataset, Example};
use crate::expert::Expert;
use crate::inputs::feature_config;
use crate::split::{Split, SplitOptions, score};
use burn::nn::loss::CrossEntropyLoss;
use burn::nn::loss::CrossEntropyLossConfig;
use burn::optim::lr_scheduler::cosine::CosineAnnealingLrSchedulerConfig;
use burn::optim::lr_scheduler::module_lr_scheduler::ModuleLrScheduler;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use gnn::Gnn;
use indicatif::{ProgressBar, ProgressStyle};
use models::{Bundle, FeatureSet, GnnConfig, GsoRule, Manifest, Training};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::time::Instant;

/// Weight of the provisional logits' loss beside the final logits' one, with the claims
/// round.
const PROVISIONAL_LOSS_WEIGHT: f32 = 0.5;

/// How to train.
#[derive(Clone, Debug, Serialize)]
pub struct TrainOptions {
    pub epochs: usize,
    /// Teams per batch.
    pub batch: usize,
    pub learning_rate: f64,
    pub min_learning_rate: f64,
    pub seed: u64,
    pub features: FeatureSet,
    pub gso: GsoRule,
    pub taps: usize,
    /// Widths of the per-robot MLP's layers (the paper's 32-16-8 when `None`).
    pub mlp: Option<Vec<usize>>,
    /// Output widths of the graph filters (the paper's 32 and 128 when `None`).
    pub filters: Option<Vec<usize>>,
    /// Use at most this many training instances (all when `None`).
    pub max_train: Option<usize>,
    /// Score at most this many validation instances per epoch.
    pub max_validation: usize,
    /// Learn towards soft labels at this temperature (above zero) instead of the expert's one
    /// label a robot ([`crate::soft_labels`]). The loss then bottoms out at the labels'
    /// entropy, not at zero.
    pub soft_labels: Option<f32>,
    /// Hidden width of the claims head: adds the claims round ([`models::claims`]).
    pub claims: Option<usize>,
    /// Whose labels the network learns ([`crate::expert`]).
    pub expert: Expert,
    /// Weight of the coverage term ([`crate::coverage_loss`]): the loss also counts the
    /// share of greedy's targets the team would miss drawing from its softmax.
    pub coverage_loss: Option<f32>,
}

impl TrainOptions {
    /// The network these options train: the paper's sizes unless `mlp` or `filters` say
    /// otherwise.
    pub fn architecture(&self) -> GnnConfig {
        let paper = GnnConfig::for_features(self.features);
        GnnConfig {
            taps: self.taps,
            gso: self.gso,
            mlp: self.mlp.clone().unwrap_or(paper.mlp),
            filters: self.filters.clone().unwrap_or(paper.filters),
            claims: self.claims,
            ..paper
        }
    }
}

/// One epoch's figures.
#[derive(Clone, Debug, Serialize)]
pub struct EpochReport {
    pub epoch: usize,
    pub loss: f64,
    pub train_accuracy: f64,
    pub validation_accuracy: f64,
    pub validation_ratio: f64,
    pub seconds: f64,
}

/// Training that could not start or finish.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error("the data set has no training instances")]
    NoTrainingInstances,
    #[error("the data set has no validation instances")]
    NoValidationInstances,
    #[error("soft labels need a temperature above zero, not {0}")]
    Temperature(f32),
    #[error("the coverage term needs a finite weight of zero or more, not {0}")]
    CoverageWeight(f32),
    #[error("learning-rate schedule: {0}")]
    Schedule(String),
    #[error(transparent)]
    Weights(#[from] models::WeightsError),
    #[error(transparent)]
    Bundle(#[from] models::BundleError),
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

/// Trains a GNN on `data` and returns the best epoch's bundle and every epoch's report.
pub fn train(
    data: &Dataset,
    options: &TrainOptions,
) -> Result<(Bundle, Vec<EpochReport>), TrainError> {
    let features = feature_config(&data.manifest.scenario, options.features);
    let architecture = options.architecture();
    let (train_split, validation_split, train_instances) = splits(data, options, &features)?;

    let device = Device::flex().autodiff();
    device.seed(options.seed);
    let eval_device = Device::flex();
    let mut gnn = Gnn::new(&architecture, &device)?;
    let steps_per_epoch = train_split.len().div_ceil(options.batch);
    let mut optimization = Optimization {
        optimizer: AdamConfig::new().init(),
        scheduler: CosineAnnealingLrSchedulerConfig::new(
            options.learning_rate,
            (steps_per_epoch * options.epochs).max(1),
        )
        .with_min_lr(options.min_learning_rate)
        .init()
        .map_err(TrainError::Schedule)?,
        loss: CrossEntropyLossConfig::new().init(&device),
        coverage_loss: options.coverage_loss,
    };
    let mut order: Vec<usize> = (0..train_split.len()).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let mut reports = Vec::new();
    let mut best: Option<(f64, models::Weights, usize)> = None;
    for epoch in 1..=options.epochs {
        let start = Instant::now();
        order.shuffle(&mut rng);
        let progress = epoch_progress(steps_per_epoch, epoch, options.epochs);
        let (next, loss_sum, correct, rows) = train_epoch(
            gnn,
            &mut optimization,
            &train_split,
            &order,
            options.batch,
            &device,
            &progress,
        );
        gnn = next;
        progress.finish_and_clear();
        let weights = gnn.to_weights();
        let (validation_accuracy, validation_ratio) = score(
            &Gnn::from_weights(&weights, &eval_device),
            &validation_split,
            &eval_device,
        );
        let report = EpochReport {
            epoch,
            loss: loss_sum / train_split.len() as f64,
            train_accuracy: correct as f64 / rows.max(1) as f64,
            validation_accuracy,
            validation_ratio,
            seconds: start.elapsed().as_secs_f64(),
        };
        let improved = best.as_ref().is_none_or(|(r, _, _)| validation_ratio > *r);
        log_epoch(&report, improved);
        if improved {
            best = Some((validation_ratio, weights, epoch));
        }
        reports.push(report);
    }
    let (ratio, weights, epoch) = best.expect("at least one epoch");
    let best = Best {
        ratio,
        epoch,
        report: &reports[epoch - 1],
        train_instances,
    };
    let bundle = best_bundle(data, options, architecture, features, weights, &best)?;
    Ok((bundle, reports))
}

/// What updates the network batch by batch: the optimizer, its learning-rate schedule and the
/// loss's terms.
struct Optimization {
    optimizer: ModuleOptimizer,
    scheduler: ModuleLrScheduler,
    loss: CrossEntropyLoss,
    /// The coverage term's weight, if any.
    coverage_loss: Option<f32>,
}

/// One pass over the training teams in `order`, `batch` teams at a time: the updated network,
/// the loss summed over teams, and the correct predictions out of all robots' rows.
fn train_epoch(
    mut gnn: Gnn,
    optimization: &mut Optimization,
    train_split: &Split,
    order: &[usize],
    batch: usize,
    device: &Device,
    progress: &ProgressBar,
) -> (Gnn, f64, usize, usize) {
    let (mut loss_sum, mut correct, mut rows) = (0.0f64, 0usize, 0usize);
    for ids in order.chunks(batch) {
        let batch = train_split.batch(ids, device);
        let rows_of = |t: Tensor<3>| t.reshape([ids.len() * train_split.robots, 5]);
        let (team_logits, provisional) =
            gnn.forward_rounds(batch.x, batch.s, batch.claims.as_ref());
        let logits = rows_of(team_logits.clone());
        let predicted = logits
            .clone()
            .argmax(1)
            .reshape([ids.len() * train_split.robots]);
        correct += predicted
            .equal(batch.y.clone())
            .int()
            .sum()
            .into_scalar::<i64>() as usize;
        rows += ids.len() * train_split.robots;
        let loss_of = |logits: Tensor<2>| match &batch.soft {
            // Cross-entropy against a distribution: the mean over robots of -sum q log p.
            Some(q) => (burn::tensor::activation::log_softmax(logits, 1) * q.clone())
                .sum_dim(1)
                .mean()
                .neg(),
            None => optimization.loss.forward(logits, batch.y.clone()),
        };
        let mut loss = loss_of(logits);
        if let (Some(weight), Some(incidence)) = (optimization.coverage_loss, &batch.incidence) {
            let ratio = expected_coverage(team_logits, &incidence.incidence)
                .div_scalar(incidence.greedy.max(1) as f32);
            loss = loss + ratio.neg().add_scalar(1.0).mul_scalar(weight);
        }
        if let Some(provisional) = provisional {
            // The provisional choice is what neighbours are told: it too learns the expert.
            loss = loss + loss_of(rows_of(provisional)) * PROVISIONAL_LOSS_WEIGHT;
        }
        loss_sum += f64::from(loss.clone().into_scalar::<f32>()) * ids.len() as f64;
        let grads = GradientsParams::from_grads(loss.backward(), &gnn);
        gnn = optimization
            .optimizer
            .step(optimization.scheduler.step(), gnn, grads);
        progress.inc(1);
    }
    (gnn, loss_sum, correct, rows)
}

/// The training and validation splits that `options` asks for, as network inputs, and how
/// many training instances there are.
fn splits(
    data: &Dataset,
    options: &TrainOptions,
    features: &models::FeatureConfig,
) -> Result<(Split, Split, usize), TrainError> {
    if let Some(t) = options.soft_labels.filter(|t| !(*t > 0.0 && t.is_finite())) {
        return Err(TrainError::Temperature(t));
    }
    if let Some(w) = options
        .coverage_loss
        .filter(|w| !(*w >= 0.0 && w.is_finite()))
    {
        return Err(TrainError::CoverageWeight(w));
    }
    let (train_set, validation_set, _) = data.splits();
    let train_set = &train_set[..options.max_train.unwrap_or(usize::MAX).min(train_set.len())];
    let with_extra: Vec<Example>;
    let train_set = if data.extra_training.is_empty() {
        train_set
    } else {
        with_extra = train_set
            .iter()
            .chain(&data.extra_training)
            .cloned()
            .collect();
        &with_extra
    };
    let validation_set = &validation_set[..options.max_validation.min(validation_set.len())];
    if train_set.is_empty() {
        return Err(TrainError::NoTrainingInstances);
    }
    if validation_set.is_empty() {
        return Err(TrainError::NoValidationInstances);
    }
    tracing::info!(
        train = train_set.len(),
        validation = validation_set.len(),
        features = features.set.name(),
        "computing features"
    );
    Ok((
        Split::new(
            train_set,
            features,
            options.gso,
            SplitOptions {
                tables: false,
                soft_labels: options.soft_labels,
                claims: options.claims.is_some(),
                incidence: options.coverage_loss.is_some(),
                expert: options.expert,
            },
        ),
        Split::new(
            validation_set,
            features,
            options.gso,
            SplitOptions {
                tables: true,
                soft_labels: None,
                claims: options.claims.is_some(),
                incidence: false,
                expert: options.expert,
            },
        ),
        train_set.len(),
    ))
}

/// The progress bar of epoch `epoch` of `epochs`, counting its `steps` batches.
fn epoch_progress(steps: usize, epoch: usize, epochs: usize) -> ProgressBar {
    let progress = ProgressBar::new(steps as u64).with_style(
        ProgressStyle::with_template("epoch {msg} [{bar:30}] {pos}/{len} batches, eta {eta}")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    progress.set_message(format!("{epoch}/{epochs}"));
    progress
}

/// One line per epoch on stderr; `*` marks a new best.
fn log_epoch(report: &EpochReport, improved: bool) {
    eprintln!(
        "epoch {:>4}: loss {:.4}  train acc {:.3}  val acc {:.3}  val ratio {:.4}{}  ({:.1} s)",
        report.epoch,
        report.loss,
        report.train_accuracy,
        report.validation_accuracy,
        report.validation_ratio,
        if improved { " *" } else { "" },
        report.seconds
    );
}

/// The kept epoch: the best validation ratio.
struct Best<'a> {
    ratio: f64,
    epoch: usize,
    report: &'a EpochReport,
    train_instances: usize,
}

/// The bundle of the best epoch's weights, with how it was trained and its metrics.
fn best_bundle(
    data: &Dataset,
    options: &TrainOptions,
    architecture: GnnConfig,
    features: models::FeatureConfig,
    weights: models::Weights,
    best: &Best<'_>,
) -> Result<Bundle, TrainError> {
    let mut training = Training {
        scenario: data.manifest.scenario.name.clone(),
        robots: Some(data.manifest.robots as u32),
        data_seed: Some(data.manifest.seed),
        train_seed: Some(options.seed),
        notes: Default::default(),
    };
    training
        .notes
        .insert("options".into(), serde_json::to_value(options)?);
    training
        .notes
        .insert("best_epoch".into(), best.epoch.into());
    training
        .notes
        .insert("train_instances".into(), best.train_instances.into());
    let mut bundle = Bundle::new(Manifest::new(architecture, features, training), weights)?;
    bundle
        .metrics_mut()
        .insert("validation_ratio".into(), best.ratio.into());
    bundle.metrics_mut().insert(
        "validation_accuracy".into(),
        best.report.validation_accuracy.into(),
    );
    bundle
        .metrics_mut()
        .insert("train_loss".into(), best.report.loss.into());
    Ok(bundle)
}
