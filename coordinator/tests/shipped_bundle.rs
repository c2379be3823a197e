//! A regression guard for the shipped weights: on instances the bundle was never trained on,
//! it must stay at least 0.92 of the centralized greedy and above the decentralized greedy.

use coordinator::eval::{GnnPolicy, Messages};
use tracking::PolicyKind;
use world_sim::Scenario;
use world_sim::compare::{Classical, CompareSpec, Policy, compare};

/// A comparison seed no data set of the shipped bundle was drawn from.
const HELD_OUT_SEED: u64 = 4_200_017;

#[test]
fn the_shipped_bundle_stays_above_decent_and_near_greedy_on_fresh_instances() {
    let bundle = models::default_bundle();
    assert_ne!(bundle.manifest().training.data_seed, Some(HELD_OUT_SEED));
    let spec = CompareSpec {
        scenario: Scenario::resolve("paper").unwrap(),
        scenario_name: "paper".into(),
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
        assert!(gnn >= 0.92, "N = {robots}: gnn {gnn:.4} of greedy");
        assert!(
            gnn > decent,
            "N = {robots}: gnn {gnn:.4}, decent {decent:.4}"
        );
    }
}
