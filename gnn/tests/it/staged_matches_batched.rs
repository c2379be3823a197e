//! The central invariant of the runtime: one robot's staged inference, fed its neighbours'
//! messages, gives the same logits (to 1e-4) and the same action as one batched burn forward
//! of the same bundle on the same features and graph.

use crate::common;

use burn::prelude::*;
use gnn::{ClaimsTensors, Gnn, feature_tensor, gso_tensor};
use models::claims::TeamClaims;
use models::staged::simulate_team;
use models::{
    Bundle, FeatureConfig, FeatureSet, GnnConfig, GsoRule, Manifest, StagedModel, argmax,
    bundle::Training,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

fn bundle(set: FeatureSet, gso: GsoRule, taps: usize, seed: u64) -> Bundle {
    bundle_with(set, gso, taps, None, seed)
}

fn bundle_with(
    set: FeatureSet,
    gso: GsoRule,
    taps: usize,
    claims: Option<usize>,
    seed: u64,
) -> Bundle {
    // Until `to_bundle` has read (and so drawn) every parameter.
    let _seeded = crate::seeded::lock();
    let device = Device::flex();
    device.seed(seed);
    let mut config = GnnConfig::for_features(set);
    config.gso = gso;
    config.taps = taps;
    config.claims = claims;
    let gnn = Gnn::new(&config, &device).unwrap();
    let manifest = Manifest::new(config, FeatureConfig::paper(set), Training::default());
    gnn.to_bundle(manifest).unwrap()
}

#[test]
fn staged_equals_batched_on_random_instances() {
    let device = Device::flex();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut robots_checked = 0;
    let mut linked = 0;
    for set in FeatureSet::ALL {
        for gso in GsoRule::ALL {
            for taps in [1, 2, 3] {
                let bundle = bundle(set, gso, taps, robots_checked as u64);
                let gnn = Gnn::from_bundle(&bundle, &device);
                let staged = Arc::new(StagedModel::new(&bundle));
                let features = bundle.manifest().features;
                for (n, side) in [(1, 30), (6, 25), (20, 45), (40, 60)] {
                    let inst = common::instance(&mut rng, n, side, 2.0 / 99.0);
                    assert_eq!(
                        common::observed_degrees(&inst),
                        (0..n)
                            .map(|i| inst.graph.neighbours(i).len() as u32)
                            .collect::<Vec<_>>(),
                        "a robot counts the same neighbours the team graph has"
                    );
                    let rows: Vec<f32> = inst
                        .observations
                        .iter()
                        .flat_map(|o| features.extract(o))
                        .collect();
                    let batched = gnn
                        .forward(
                            feature_tensor(&rows, features.width(), &device),
                            gso_tensor(gso, &inst.graph, &device),
                            None,
                        )
                        .into_data()
                        .try_into_vec_as::<f32>()
                        .unwrap();
                    let local = simulate_team(&staged, &rows, &[], &inst.graph).unwrap();
                    for (i, logits) in local.iter().enumerate() {
                        let reference = &batched[i * 5..(i + 1) * 5];
                        for (a, b) in logits.iter().zip(reference) {
                            assert!(
                                (a - b).abs() <= 1e-4,
                                "{set}/{gso}/K={taps} robot {i}: {logits:?} vs {reference:?}"
                            );
                        }
                        assert_eq!(
                            argmax(logits),
                            argmax(reference),
                            "{set}/{gso}/K={taps} robot {i}: {logits:?} vs {reference:?}"
                        );
                        robots_checked += 1;
                    }
                    linked += inst.graph.edge_count();
                }
            }
        }
    }
    assert_eq!(
        robots_checked,
        FeatureSet::ALL.len() * GsoRule::ALL.len() * 3 * 67
    );
    assert!(linked > 200, "the instances exercise the exchanges");
}

#[test]
fn the_claims_round_staged_equals_batched() {
    let device = Device::flex();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let (mut robots_checked, mut shared, mut corrected) = (0, 0, 0);
    for set in FeatureSet::ALL {
        for (gso, taps) in [
            (GsoRule::Symmetric, 1),
            (GsoRule::Symmetric, 2),
            (GsoRule::Attention, 2),
        ] {
            let bundle = bundle_with(set, gso, taps, Some(16), 100 + robots_checked as u64);
            let gnn = Gnn::from_bundle(&bundle, &device);
            let staged = Arc::new(StagedModel::new(&bundle));
            assert_eq!(staged.exchanges(), 2 * (taps - 1) + 1);
            let features = bundle.manifest().features;
            for (n, side) in [(6, 25), (20, 45), (40, 60)] {
                let inst = common::instance(&mut rng, n, side, 4.0 / 99.0);
                let rows: Vec<f32> = inst
                    .observations
                    .iter()
                    .flat_map(|o| features.extract(o))
                    .collect();
                let team = TeamClaims::of(&inst.observations, &inst.graph);
                shared += team
                    .edges
                    .iter()
                    .filter(|e| e.2.iter().flatten().any(|&c| c > 0))
                    .count();
                let batched = |graph: &tracking::graph::CommGraph| {
                    let team = TeamClaims::of(&inst.observations, graph);
                    gnn.forward(
                        feature_tensor(&rows, features.width(), &device),
                        gso_tensor(gso, graph, &device),
                        Some(&ClaimsTensors::of(&[&team], n, &device)),
                    )
                    .into_data()
                    .try_into_vec_as::<f32>()
                    .unwrap()
                };
                let reference = batched(&inst.graph);
                let targets: Vec<&[tracking::SensedTarget]> =
                    inst.observations.iter().map(|o| &o.targets[..]).collect();
                let local = simulate_team(&staged, &rows, &targets, &inst.graph).unwrap();
                // With every message cut, the claims are gone too: the round must matter.
                let cut = tracking::graph::CommGraph::from_neighbours(vec![Vec::new(); n]);
                let alone = batched(&cut);
                for (i, logits) in local.iter().enumerate() {
                    let want = &reference[i * 5..(i + 1) * 5];
                    for (a, b) in logits.iter().zip(want) {
                        assert!(
                            (a - b).abs() <= 1e-4,
                            "{set}/{gso}/K={taps} robot {i}: {logits:?} vs {want:?}"
                        );
                    }
                    assert_eq!(argmax(logits), argmax(want));
                    if inst.graph.neighbours(i).is_empty() {
                        continue;
                    }
                    corrected += usize::from(
                        want.iter()
                            .zip(&alone[i * 5..(i + 1) * 5])
                            .any(|(a, b)| (a - b).abs() > 1e-4),
                    );
                    robots_checked += 1;
                }
            }
        }
    }
    assert!(
        robots_checked > 100,
        "{robots_checked} linked robots checked"
    );
    assert!(shared > 50, "only {shared} linked pairs share a target");
    assert!(
        corrected > 50,
        "only {corrected} robots' logits depend on their neighbours"
    );
}

/// Robot `sender`'s message of step 0 at `(layer, hop)`.
fn message(sender: u32, degree: u32, layer: u16, vector: &[f32]) -> tracking::GnnMessage {
    tracking::GnnMessage {
        step: 0,
        layer,
        hop: 1,
        sender,
        degree,
        vector: vector.to_vec(),
    }
}

#[test]
fn messages_arrive_in_any_order() {
    use models::{RobotInference, Step};
    let bundle = bundle(FeatureSet::Rich, GsoRule::Symmetric, 2, 3);
    let model = Arc::new(StagedModel::new(&bundle));
    let features = vec![0.3; model.config().input];
    let vectors: Vec<Vec<f32>> = (0..4).map(|i| vec![i as f32 * 0.25; 8]).collect();
    let run = |order: &[usize]| {
        let mut robot = RobotInference::new(Arc::clone(&model));
        let Step::Send(m) = robot.start(0, 7, &features, 4, &[]).unwrap() else {
            panic!("K = 2 exchanges")
        };
        assert_eq!(
            (m.step, m.sender, m.layer, m.hop, m.degree, m.vector.len()),
            (0, 7, 0, 1, 4, 8)
        );
        let inbox: Vec<_> = order
            .iter()
            .map(|&j| message(j as u32 + 10, j as u32 + 1, 0, &vectors[j]))
            .collect();
        let Step::Send(m) = robot.absorb(&inbox).unwrap() else {
            panic!("second filter")
        };
        assert_eq!((m.layer, m.hop, m.vector.len()), (1, 1, 32));
        match robot.absorb(&[message(10, 1, 1, &[0.1; 32])]).unwrap() {
            Step::Done { logits, action } => {
                assert_eq!(action, argmax(&logits));
                assert_eq!(robot.logits(), Some(logits));
                logits
            }
            Step::Send(_) => panic!("two filters, one hop each"),
        }
    };
    let forward = run(&[0, 1, 2, 3]);
    assert_eq!(forward, run(&[3, 1, 0, 2]));
}

#[test]
fn out_of_turn_and_malformed_messages_are_rejected() {
    use models::{RobotInference, StagedError};
    let bundle = bundle(FeatureSet::Paper, GsoRule::Mean, 2, 4);
    let model = Arc::new(StagedModel::new(&bundle));
    assert_eq!(model.exchanges(), 2);
    let mut robot = RobotInference::new(Arc::clone(&model));
    assert_eq!(robot.absorb(&[]), Err(StagedError::NotStarted));
    assert_eq!(
        robot.start(0, 1, &[0.0; 59], 1, &[]).err(),
        Some(StagedError::FeatureLength {
            expected: 60,
            found: 59
        })
    );
    robot.start(0, 1, &[0.5; 60], 1, &[]).unwrap();
    let ok = [0.0; 8];
    assert!(matches!(
        robot.absorb(&[message(2, 1, 1, &ok)]),
        Err(StagedError::WrongStage {
            layer: 0,
            hop: 1,
            ..
        })
    ));
    let mut later = message(2, 1, 0, &ok);
    later.step = 1;
    assert_eq!(
        robot.absorb(&[later]),
        Err(StagedError::WrongStep { step: 0, found: 1 })
    );
    assert_eq!(
        robot.absorb(&[message(2, 1, 0, &[0.0; 7])]),
        Err(StagedError::VectorLength {
            id: 2,
            expected: 8,
            found: 7
        })
    );
    assert_eq!(
        robot.absorb(&[message(2, 1, 0, &ok), message(2, 1, 0, &ok)]),
        Err(StagedError::DuplicateNeighbour { id: 2 })
    );
    robot.absorb(&[message(2, 1, 0, &ok)]).unwrap();
    robot.absorb(&[]).unwrap();
    assert_eq!(robot.absorb(&[]), Err(StagedError::Finished));
    assert!(robot.logits().is_some());
}
