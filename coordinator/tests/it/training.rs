//! A tiny training run end to end: data set -> train -> the bundle beats myopic and random on
//! held-out instances, evaluated through the same comparison as every planner. A few seconds;
//! the full training is a documented command, never part of the tests.

use coordinator::dataset::{Dataset, generate};
use coordinator::eval::GnnPolicy;
use coordinator::expert::Expert;
use coordinator::train::{TrainOptions, train};
use models::{FeatureSet, GsoRule};
use tracking::PolicyKind;
use world_sim::Scenario;
use world_sim::compare::{Classical, CompareSpec, Policy, compare};

/// A short schedule: `epochs` epochs, `max_validation` instances scored per epoch.
fn tiny(epochs: usize, max_validation: usize) -> TrainOptions {
    TrainOptions {
        epochs,
        batch: 32,
        learning_rate: 5e-3,
        min_learning_rate: 1e-5,
        seed: 1,
        features: FeatureSet::Rich,
        gso: GsoRule::Symmetric,
        taps: 2,
        mlp: None,
        filters: None,
        max_train: None,
        max_validation,
        soft_labels: None,
        claims: None,
        expert: Expert::Greedy,
        coverage_loss: None,
    }
}

#[test]
fn a_few_seconds_of_training_beat_myopic_and_random_on_held_out_instances() {
    let dir = std::env::temp_dir().join(format!("coordinator-train-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scenario = Scenario::resolve("paper").unwrap();
    generate(&scenario, 10, 5000, 7, &dir, 2).unwrap();
    let data = Dataset::load(&dir).unwrap();
    let options = tiny(10, 200);
    let (bundle, reports) = train(&data, &options).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(reports.len(), 10);
    assert!(reports.iter().all(|r| r.loss.is_finite()));
    assert!(reports.last().unwrap().loss < reports[0].loss * 1.05);
    let manifest = bundle.manifest();
    assert_eq!(manifest.training.data_seed, Some(7));
    assert_eq!(manifest.training.robots, Some(10));

    // Held out: a comparison seed the data set never used.
    let spec = CompareSpec {
        scenario,
        scenario_name: "paper".into(),
        robots: vec![10],
        trials: 150,
        seed: 1_000_003,
    };
    let mut gnn = GnnPolicy::new("gnn", &bundle, coordinator::eval::Messages::Exchanged);
    let mut random = Classical::new(PolicyKind::Random).unwrap();
    let mut myopic = Classical::new(PolicyKind::Myopic).unwrap();
    let mut greedy = Classical::new(PolicyKind::Greedy).unwrap();
    let mut policies: Vec<&mut dyn Policy> = vec![&mut greedy, &mut gnn, &mut myopic, &mut random];
    let report = compare(&spec, &mut policies, |_, _| {}).unwrap();
    let mean = |name: &str| {
        report
            .rows
            .iter()
            .find(|r| r.planner == name)
            .unwrap()
            .mean_covered
    };
    // Measured: gnn 62.5, myopic 59.2, random 50.0, greedy 67.9.
    assert!(
        mean("gnn") > mean("myopic") * 1.02 && mean("gnn") > mean("random") * 1.1,
        "gnn {} vs myopic {} and random {} (greedy {})",
        mean("gnn"),
        mean("myopic"),
        mean("random"),
        mean("greedy")
    );
}

#[test]
fn a_dagger_round_adds_the_states_the_network_visited_and_records_them() {
    use coordinator::dagger::{DaggerOptions, dagger};
    let dir = std::env::temp_dir().join(format!("coordinator-dagger-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scenario = Scenario::resolve("paper").unwrap();
    generate(&scenario, 6, 600, 3, &dir, 2).unwrap();
    let data = Dataset::load(&dir).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    // Towards marginal targets, as the shipped bundles are trained, around the polished
    // expert's choices, with the coverage term over the added states too.
    let options = TrainOptions {
        soft_labels: Some(0.3),
        expert: Expert::Polished,
        coverage_loss: Some(16.0),
        ..tiny(1, 100)
    };
    let rounds = DaggerOptions {
        rounds: 2,
        episodes: 3,
        steps: 10,
        seed: 9,
    };
    let (bundle, reports) = dagger(&data, &options, &rounds).unwrap();
    let base = data.splits().0.len();
    assert_eq!(reports.len(), 2);
    for (i, r) in reports.iter().enumerate() {
        assert_eq!(r.added, 30);
        assert_eq!(r.training_instances, base + 30 * (i + 1));
        assert!(r.episode_ratio > 0.0 && r.episode_ratio <= 1.0, "{r:?}");
        assert!(r.validation_ratio.is_finite());
    }
    let record = &bundle.manifest().training.notes["dagger"];
    assert_eq!(record["options"]["rounds"], 2);
    assert_eq!(record["rounds"].as_array().unwrap().len(), 2);
    assert_eq!(
        bundle.manifest().training.notes["train_instances"],
        base + 60,
        "the last training saw every added state"
    );
    let soft = &bundle.manifest().training.notes["options"]["soft_labels"];
    assert!((soft.as_f64().unwrap() - 0.3).abs() < 1e-6, "{soft}");
    assert_eq!(
        bundle.manifest().training.notes["options"]["expert"],
        "polished"
    );
    assert_eq!(
        bundle.manifest().training.notes["options"]["coverage_loss"],
        16.0
    );
}
