//! The module trains with burn's autodiff: a few Adam steps with cosine annealing reduce the
//! cross-entropy on a toy batch. (The real trainer lives in the coordinator.)

use burn::nn::loss::CrossEntropyLossConfig;
use burn::optim::lr_scheduler::cosine::CosineAnnealingLrSchedulerConfig;
use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;
use gnn::Gnn;
use models::{GnnConfig, GsoRule};

#[test]
fn adam_steps_reduce_the_loss() {
    // Held to the end: the parameters are drawn at the first forward.
    let _seeded = crate::seeded::lock();
    let device = Device::flex().autodiff();
    device.seed(42);
    let config = GnnConfig {
        input: 6,
        mlp: vec![16, 8],
        filters: vec![16],
        taps: 2,
        gso: GsoRule::Symmetric,
        claims: None,
    };
    let mut gnn = Gnn::new(&config, &device).unwrap();

    // Two teams of four robots; the label is the feature with the largest value among the
    // first five, which the network can learn from its own features.
    let (b, n) = (2, 4);
    let mut x = Vec::new();
    let mut labels = Vec::new();
    for r in 0..b * n {
        let row: Vec<f32> = (0..6)
            .map(|k| ((r * 7 + k * 3) % 11) as f32 / 11.0)
            .collect();
        let best = (0..5).max_by(|&i, &j| row[i].total_cmp(&row[j])).unwrap();
        labels.push(best as i64);
        x.extend(row);
    }
    let x = Tensor::<3>::from_data(TensorData::new(x, [b, n, 6]), &device);
    let ring = |i: usize, j: usize| {
        if (i + 1) % n == j || (j + 1) % n == i {
            0.5
        } else {
            0.0
        }
    };
    let s: Vec<f32> = (0..b)
        .flat_map(|_| (0..n * n).map(move |k| ring(k / n, k % n)))
        .collect();
    let s = Tensor::<3>::from_data(TensorData::new(s, [b, n, n]), &device);
    let targets = Tensor::<1, Int>::from_data(TensorData::new(labels, [b * n]), &device);

    let loss_fn = CrossEntropyLossConfig::new().init(&device);
    let mut optimizer = AdamConfig::new().init();
    let mut scheduler = CosineAnnealingLrSchedulerConfig::new(5e-3, 60)
        .with_min_lr(1e-6)
        .init()
        .unwrap();
    let loss_of = |gnn: &Gnn| {
        let logits = gnn
            .forward_batch(x.clone(), s.clone(), None)
            .reshape([b * n, 5]);
        loss_fn.forward(logits, targets.clone())
    };
    let initial = loss_of(&gnn).into_scalar::<f32>();
    for _ in 0..60 {
        let loss = loss_of(&gnn);
        let grads = GradientsParams::from_grads(loss.backward(), &gnn);
        gnn = optimizer.step(scheduler.step(), gnn, grads);
    }
    let last = loss_of(&gnn).into_scalar::<f32>();
    assert!(initial.is_finite() && last.is_finite());
    assert!(last < 0.7 * initial, "loss went from {initial} to {last}");
}
