//! A regression guard for the shipped weights: on instances a bundle was never trained on, it
//! must stay near the centralized greedy and at least two points above the decentralized
//! greedy, on its preset.

use coordinator::eval::{GnnPolicy, Messages};
use tracking::PolicyKind;
use world_sim::Scenario;
use world_sim::compare::{Classical, CompareSpec, Policy, compare};

/// A comparison seed no data set of the shipped bundles was drawn from.
const HELD_OUT_SEED: u64 = 4_200_017;

/// The bundle shipped for `preset` on 200 fresh instances at N = 20 and 50: at least `floor`
/// of greedy, and two points above decent.
fn check(preset: &str, floor: f64) {
    let scenario = Scenario::resolve(preset).unwrap();
    let bundle = models::shipped_bundle(&scenario.robot_config(1));
    assert!(bundle.manifest().training.trained_on(preset), "{preset}");
    assert_ne!(bundle.manifest().training.data_seed, Some(HELD_OUT_SEED));
    let spec = CompareSpec {
        scenario,
        scenario_name: preset.into(),
        robots: vec![20, 50],
        trials: 200,
        seed: HELD_OUT_SEED,
    };
    let mut gnn = GnnPolicy::new("gnn", &bundle, Messages::Exchanged);
    let mut greedy = Classical::new(PolicyKind::Greedy).unwrap();
    let mut decent = Classical::new(PolicyKind::Decent).unwrap();
    let mut policies: Vec<&mut dyn Policy> = vec![&mut greedy, &mut gnn, &mut decent];
    let report = compare(&spec, &mut policies, |_, _| {}).unwrap();
    for robots in [20, 50] {
        let ratio = |name: &str| {
            report
                .rows
                .iter()
                .find(|r| r.planner == name && r.robots == robots)
                .unwrap()
                .ratio_to_greedy
        };
        let (gnn, decent) = (ratio("gnn"), ratio("decent"));
        assert!(
            gnn >= floor,
            "{preset}, N = {robots}: gnn {gnn:.4} of greedy"
        );
        assert!(
            gnn >= decent + 0.02,
            "{preset}, N = {robots}: gnn {gnn:.4}, decent {decent:.4}"
        );
    }
}

#[test]
fn the_paper_bundle_stays_above_decent_and_near_greedy_on_fresh_instances() {
    check("paper", 0.945);
}

#[test]
fn the_paper_text_bundle_stays_above_decent_and_near_greedy_on_fresh_instances() {
    check("paper-text", 0.945);
}
