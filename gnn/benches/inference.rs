//! Inference speed: feature extraction, one robot's staged compute, and the batched forward
//! of a team of 100 on burn's flex CPU backend. (Its ndarray backend, measured beside flex
//! in `docs/results.md`, is no longer built: it alone cost minutes of every cold build.)
//!
//! `cargo bench --workspace --bench inference`

#[path = "../tests/it/common/mod.rs"]
mod common;

use burn::prelude::*;
use criterion::{Criterion, criterion_group, criterion_main};
use gnn::{Gnn, feature_tensor, gso_tensor};
use models::{
    Bundle, FeatureConfig, FeatureSet, GnnConfig, Manifest, RobotInference, StagedModel, Step,
    Training,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::sync::Arc;

fn bundle(set: FeatureSet) -> Bundle {
    let device = Device::flex();
    device.seed(1);
    let config = GnnConfig::for_features(set);
    let gnn = Gnn::new(&config, &device).unwrap();
    gnn.to_bundle(Manifest::new(
        config,
        FeatureConfig::paper(set),
        Training::default(),
    ))
    .unwrap()
}

fn features(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let inst = common::instance(&mut rng, 20, 100, 2.0 / 99.0);
    for set in FeatureSet::ALL {
        let config = FeatureConfig::paper(set);
        let mut out = vec![0.0; config.width()];
        c.bench_function(&format!("features/{set} x20 robots"), |b| {
            b.iter(|| {
                for obs in &inst.observations {
                    config.extract_into(black_box(obs), &mut out);
                }
                black_box(&out);
            })
        });
    }
}

fn inbox(layer: u16, vectors: &[Vec<f32>]) -> Vec<tracking::GnnMessage> {
    vectors
        .iter()
        .enumerate()
        .map(|(i, v)| tracking::GnnMessage {
            step: 0,
            layer,
            hop: 1,
            sender: i as u32,
            degree: 2,
            vector: v.clone(),
        })
        .collect()
}

/// One robot's whole decision with three neighbours, compute only (messages are ready).
fn staged(c: &mut Criterion) {
    for set in FeatureSet::ALL {
        let model = Arc::new(StagedModel::new(&bundle(set)));
        let x = vec![0.2; model.config().input];
        let v8 = [vec![0.1f32; 8], vec![0.3; 8], vec![0.5; 8]];
        let v32 = [vec![0.1f32; 32], vec![0.3; 32], vec![0.5; 32]];
        let (in8, in32) = (inbox(0, &v8), inbox(1, &v32));
        let mut robot = RobotInference::new(Arc::clone(&model));
        c.bench_function(&format!("staged/{set} one robot, 3 neighbours"), |b| {
            b.iter(|| {
                robot.start(0, 3, black_box(&x), 3, &[]).unwrap();
                robot.absorb(&in8).unwrap();
                match robot.absorb(&in32).unwrap() {
                    Step::Done { action, .. } => black_box(action),
                    Step::Send(_) => unreachable!(),
                };
            })
        });
    }
}

fn batched(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let inst = common::instance(&mut rng, 100, 223, 2.0 / 99.0);
    let bundle = bundle(FeatureSet::Paper);
    let config = bundle.manifest().features;
    let rows: Vec<f32> = inst
        .observations
        .iter()
        .flat_map(|o| config.extract(o))
        .collect();
    let device = Device::flex();
    let gnn = Gnn::from_bundle(&bundle, &device);
    let gso = bundle.manifest().architecture.gso;
    c.bench_function("batched/flex N=100 forward", |b| {
        b.iter(|| {
            let logits = gnn.forward(
                feature_tensor(&rows, config.width(), &device),
                gso_tensor(gso, &inst.graph, &device),
                None,
            );
            black_box(logits.into_data())
        })
    });
}

criterion_group!(benches, features, staged, batched);
criterion_main!(benches);
