//! The run's `safety` block: what the robots' safety layers replaced, by rule, and the
//! world's truth they are judged by (how close robots came, how many left the geofence).

use episode::StepRecord;
use serde::{Deserialize, Serialize};
use tracking::{Rules, SafetyCounts};

/// The safety layer over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SafetySummary {
    /// Robot-steps whose primitive a rule decided instead of the policy, by rule.
    pub overrides: SafetyCounts,
    /// The smallest distance between two robots during any step's moves, in cells.
    pub closest_robots: Option<f32>,
    /// Pairs of robots that came closer than the minimum separation, summed over steps.
    pub too_close_pairs: u64,
    /// Robot-steps whose move left the geofence.
    pub outside: u64,
}

impl SafetySummary {
    pub(super) fn add(&mut self, r: &StepRecord) {
        for robot in &r.robots {
            self.overrides
                .add(robot.safety.iter().copied().collect::<Rules>());
        }
        if let Some(d) = r.closest_robots {
            self.closest_robots = Some(self.closest_robots.map_or(d, |c| c.min(d)));
        }
        self.too_close_pairs += u64::from(r.too_close);
        self.outside += u64::from(r.outside);
    }

    /// One line for the text report.
    pub fn line(&self, off: Rules) -> String {
        let o = &self.overrides;
        let closest = self
            .closest_robots
            .map_or("-".to_owned(), |d| format!("{d:.1} cells"));
        format!(
            "safety          overrides geofence {}, separation {}, stale {}, lost-links {}, deadline {}; \
             closest robots {closest}, pairs too close {}, outside the geofence {}; rules off: {off}",
            o.geofence,
            o.separation,
            o.stale,
            o.lost_links,
            o.deadline,
            self.too_close_pairs,
            self.outside
        )
    }
}
