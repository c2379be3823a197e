//! Whether the wire carries a scenario's detections: a warning when a robot's average
//! detections come near the payload's capacities.

use crate::Scenario;

/// How far above a robot's average detections the wire's capacities must be before a
/// scenario is served without a warning: teams cluster, and a detection beyond capacity is
/// dropped (the nearest are kept).
const CAPACITY_MARGIN: f64 = 4.0;

/// Warns when the average robot's detections in `scenario` come within [`CAPACITY_MARGIN`]
/// of what the wire carries (`wire::MAX_SENSED_ROBOTS`, `wire::MAX_SENSED_TARGETS`).
pub(super) fn warn_if_tight(scenario: &Scenario, robots: usize) {
    let expected = scenario.expected_detections(robots);
    for (what, mean, capacity) in [
        (
            "robots in sensing range",
            expected.robots,
            wire::MAX_SENSED_ROBOTS,
        ),
        (
            "targets in reach",
            expected.targets,
            wire::MAX_SENSED_TARGETS,
        ),
    ] {
        if mean * CAPACITY_MARGIN > capacity as f64 {
            tracing::warn!(
                scenario = scenario.name,
                "a robot detects {mean:.0} {what} on average, and the wire carries {capacity}: \
                 in a crowd the farthest are dropped"
            );
        }
    }
}
