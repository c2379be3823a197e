//! Feature extraction: one robot's [`Observation`] -> a fixed-length `f32` vector.
//!
//! The observation is all a robot has, so this is the network's whole view of the world. Two
//! feature sets exist; a bundle's manifest names the one its network was trained on.
//!
//! All offsets are `(dx, dy)` in cells, relative to the observing robot (x the column, y the
//! row). "Nearest" means smallest Euclidean distance, ties to the lowest id, so the vector is
//! a deterministic function of the observation and independent of the order in which the
//! sensor lists things.
//!
//! # `paper`: 60 values, the paper's features
//! - `[0, 40)`: the 20 nearest *coverable* targets, `(dx, dy) / (d_m + d_o)` (= `/ 26` with
//!   the paper's move length 20 and half width 6, so that the farthest coverable cell is at
//!   about 1). Coverable means inside the union of the four move rectangles minus the stay
//!   square: a target with a move bit and without the stay bit.
//! - `[40, 60)`: the 10 nearest robots within communication range `r_c` (not `r_s`),
//!   `(dx, dy) / r_c`, the observer excluded.
//! - Empty slots are `-1` in both coordinates, as in the paper's code (which makes an empty
//!   slot look like a real offset of `(-1, -1)`; the `rich` set avoids that).
//!
//! # `rich`: 116 values, keeping what `paper` throws away
//! The paper's features lose which primitive covers which target and whether another robot
//! could cover it too, which is what the greedy expert's marginal gains depend on. A robot
//! knows both: the camera reports coverage per primitive, and the range sensor gives the other
//! robots' offsets, whose reach (ignoring the field's border) follows from the geometry.
//! A target is *contested* when another sensed robot could cover it with some primitive.
//! - `[0, 5)`: number of targets primitive `p` covers, `/ 10`, in primitive order.
//! - `[5, 10)`: how many of those are contested, `/ 10`.
//! - `[10, 90)`: for each primitive `p` in order, its 4 nearest *own* targets: for `stay` the
//!   targets in the stay square, for a move the targets it covers and `stay` does not (its
//!   arm). Each slot is `[present, dx / 26, dy / 26, contested]`.
//! - `[90, 92)`: number of robots within `r_c`, `/ 5`; within `r_s`, `/ 10`.
//! - `[92, 116)`: the 6 nearest sensed robots, each `[present, dx / r_s, dy / r_s, within r_c]`.
//! - Empty slots are all zeros: the `present` flag tells them apart.
//!
//! # `contest`: 147 values, who else could take a target
//! A robot within `r_c` takes part in the exchange; one sensed beyond it (up to `r_s`) does
//! not, yet it may cover the same targets. `contest` is `rich` with that told apart:
//! - `[0, 15)`: per primitive, targets covered, contested by a robot within `r_c`, and
//!   contested by a robot beyond it, each `/ 10`.
//! - `[15, 115)`: the per-primitive nearest own targets as in `rich`, each slot
//!   `[present, dx / 26, dy / 26, contested within r_c, contested beyond r_c]`.
//! - `[115, 117)`: robot counts as in `rich`.
//! - `[117, 147)`: the 6 nearest sensed robots, each
//!   `[present, dx / r_s, dy / r_s, within r_c, targets of the observer it could cover / 10]`.
//!
//! Extraction allocates nothing and takes about a microsecond: it runs in every robot process
//! at every step and for every robot of every instance of the data set.

mod nearest;
mod paper;
mod rich;

use serde::{Deserialize, Serialize};
use thiserror::Error;
use tracking::{Observation, RobotConfig};

/// Which features a network reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeatureSet {
    /// The paper's 60 values.
    Paper,
    /// Per-primitive coverage, contested targets and sensed robots: 116 values.
    Rich,
    /// `rich` with contested split by `r_c` and the targets each sensed robot could take:
    /// 147 values.
    Contest,
}

impl FeatureSet {
    /// Every feature set, for command lines and tests.
    pub const ALL: [FeatureSet; 3] = [FeatureSet::Paper, FeatureSet::Rich, FeatureSet::Contest];

    /// Length of the feature vector.
    pub fn width(self) -> usize {
        match self {
            FeatureSet::Paper => paper::LEN,
            FeatureSet::Rich => rich::RICH.len(),
            FeatureSet::Contest => rich::CONTEST.len(),
        }
    }

    /// Lower-case name, as in manifests and on command lines.
    pub fn name(self) -> &'static str {
        match self {
            FeatureSet::Paper => "paper",
            FeatureSet::Rich => "rich",
            FeatureSet::Contest => "contest",
        }
    }

    /// The feature set called `name`.
    pub fn from_name(name: &str) -> Option<FeatureSet> {
        FeatureSet::ALL.into_iter().find(|s| s.name() == name)
    }
}

impl std::fmt::Display for FeatureSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What a feature vector is made of: the set, and the scenario's geometry it normalizes by.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureConfig {
    pub set: FeatureSet,
    /// `r_c`: which sensed robots are neighbours.
    pub communication_range: f32,
    /// `r_s`: the range sensor's reach (scale of robot offsets in `rich`).
    pub sensing_range: f32,
    /// `d_m`: how far a move goes.
    pub move_length: f32,
    /// Half width of the camera's footprint (the paper's `d_o = 6`).
    pub half_width: f32,
}

/// A feature configuration that cannot describe a sensor, or describes another robot.
#[derive(Debug, Error, PartialEq)]
pub enum FeatureConfigError {
    #[error("feature config: {name} must be finite and positive, got {value}")]
    NotPositive { name: &'static str, value: f32 },
    #[error(
        "the network's features were built for {name} = {built}, the robots have {name} = {robots}"
    )]
    OtherRobots {
        name: &'static str,
        built: f32,
        robots: f32,
    },
}

impl FeatureConfig {
    /// The paper's geometry (`r_c = 10`, `r_s = 20`, `d_m = 20`, half width 6) with `set`.
    pub fn paper(set: FeatureSet) -> FeatureConfig {
        FeatureConfig::for_robots(set, &RobotConfig::PAPER)
    }

    /// Features `set` for robots configured as `robot`.
    pub fn for_robots(set: FeatureSet, robot: &RobotConfig) -> FeatureConfig {
        FeatureConfig {
            set,
            communication_range: robot.communication_range,
            sensing_range: robot.sensing_range,
            move_length: robot.geometry.move_length as f32,
            half_width: robot.geometry.half_width as f32,
        }
    }

    /// Checks that these features were built for robots configured as `robot`: a network
    /// normalizes by these values and picks its neighbours by `r_c`, so a mismatch would be
    /// silently wrong decisions.
    pub fn check_robots(&self, robot: &RobotConfig) -> Result<(), FeatureConfigError> {
        let same = FeatureConfig::for_robots(self.set, robot);
        for (name, built, robots) in [
            (
                "communication_range",
                self.communication_range,
                same.communication_range,
            ),
            ("sensing_range", self.sensing_range, same.sensing_range),
            ("move_length", self.move_length, same.move_length),
            ("half_width", self.half_width, same.half_width),
        ] {
            if built != robots {
                return Err(FeatureConfigError::OtherRobots {
                    name,
                    built,
                    robots,
                });
            }
        }
        Ok(())
    }

    /// Length of the feature vector.
    pub fn width(&self) -> usize {
        self.set.width()
    }

    /// Checks that the ranges and lengths are usable as divisors.
    pub fn validate(&self) -> Result<(), FeatureConfigError> {
        for (name, value) in [
            ("communication_range", self.communication_range),
            ("sensing_range", self.sensing_range),
            ("move_length", self.move_length),
            ("half_width", self.half_width),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(FeatureConfigError::NotPositive { name, value });
            }
        }
        Ok(())
    }

    /// The feature vector of `obs`, freshly allocated.
    pub fn extract(&self, obs: &Observation) -> Vec<f32> {
        let mut out = vec![0.0; self.width()];
        self.extract_into(obs, &mut out);
        out
    }

    /// Writes the feature vector of `obs` into `out`, which must be exactly [`Self::width`]
    /// long (a data set writes straight into its row).
    ///
    /// # Panics
    /// If `out` has the wrong length: that is a bug in the caller, not bad data.
    pub fn extract_into(&self, obs: &Observation, out: &mut [f32]) {
        assert_eq!(
            out.len(),
            self.width(),
            "feature buffer for set {} has the wrong length",
            self.set
        );
        match self.set {
            FeatureSet::Paper => self.paper_features(obs, out),
            FeatureSet::Rich => self.rich_features(rich::RICH, obs, out),
            FeatureSet::Contest => self.rich_features(rich::CONTEST, obs, out),
        }
    }

    fn target_scale(&self) -> f32 {
        self.move_length + self.half_width
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;
    use tracking::{Primitive, SensedRobot, SensedTarget};

    fn bits(ps: &[Primitive]) -> u8 {
        ps.iter().fold(0, |b, p| b | 1 << p.index())
    }

    fn target(id: u32, x: f32, y: f32, ps: &[Primitive]) -> SensedTarget {
        SensedTarget {
            id,
            offset: Vector2::new(x, y),
            primitives: bits(ps),
        }
    }

    fn robot(id: u32, x: f32, y: f32) -> SensedRobot {
        SensedRobot {
            id,
            offset: Vector2::new(x, y),
        }
    }

    use Primitive::*;

    #[test]
    fn paper_keeps_move_only_targets_and_comm_range_robots_nearest_first() {
        let obs = Observation {
            step: 0,
            robot: 0,
            pose: Default::default(),
            far: Vec::new(),
            robots: vec![robot(5, 8.0, 0.0), robot(2, 0.0, 15.0), robot(7, -3.0, 4.0)],
            targets: vec![
                target(1, 0.0, 2.0, &[Stay, Up, Down, Left, Right]),
                target(2, 13.0, 0.0, &[Right]),
                target(3, 0.0, -10.0, &[Up]),
                target(4, 0.0, -10.0, &[Up]),
            ],
        };
        let f = FeatureConfig::paper(FeatureSet::Paper).extract(&obs);
        assert_eq!(f.len(), 60);
        // Targets 3 and 4 tie on distance: lower id first; the stay-covered target is left out.
        assert_eq!(&f[..6], &[0.0, -10.0 / 26.0, 0.0, -10.0 / 26.0, 0.5, 0.0]);
        assert!(f[6..40].iter().all(|&v| v == -1.0));
        // Robot 7 (distance 5) before robot 5 (8); robot 2 at 15 is beyond r_c.
        assert_eq!(&f[40..44], &[-0.3, 0.4, 0.8, 0.0]);
        assert!(f[44..].iter().all(|&v| v == -1.0));
    }

    #[test]
    fn paper_keeps_only_the_twenty_nearest() {
        let targets = (0..30)
            .map(|i| target(i, 0.0, -(7.0 + i as f32), &[Up]))
            .rev()
            .collect();
        let obs = Observation {
            targets,
            ..Default::default()
        };
        let f = FeatureConfig::paper(FeatureSet::Paper).extract(&obs);
        for slot in 0..20 {
            assert_eq!(f[2 * slot + 1], -(7.0 + slot as f32) / 26.0);
        }
    }

    #[test]
    fn rich_counts_contested_and_per_primitive_slots() {
        let obs = Observation {
            step: 3,
            robot: 1,
            pose: Default::default(),
            far: Vec::new(),
            // Robot 9 at (0, -16): its reach covers (0, -10) but not (13, 0).
            robots: vec![robot(9, 0.0, -16.0), robot(4, 30.0, 30.0)],
            targets: vec![
                target(1, 0.0, 2.0, &[Stay, Up, Down, Left, Right]),
                target(2, 13.0, 0.0, &[Right]),
                target(3, 0.0, -10.0, &[Up]),
            ],
        };
        let f = FeatureConfig::paper(FeatureSet::Rich).extract(&obs);
        assert_eq!(f.len(), 116);
        assert_eq!(&f[..5], &[0.1, 0.2, 0.1, 0.1, 0.2]);
        // Target 1 at (0, 2) is 18 from robot 9: reachable (|dx| <= 6, |dy| <= 26).
        assert_eq!(&f[5..10], &[0.1, 0.2, 0.1, 0.1, 0.1]);
        // Stay's first slot holds target 1; up's own targets exclude it and hold target 3.
        assert_eq!(&f[10..14], &[1.0, 0.0, 2.0 / 26.0, 1.0]);
        assert_eq!(&f[14..26], &[0.0; 12]);
        assert_eq!(&f[26..30], &[1.0, 0.0, -10.0 / 26.0, 1.0]);
        // Right's own target 2 is not contested.
        assert_eq!(&f[74..78], &[1.0, 0.5, 0.0, 0.0]);
        assert_eq!(&f[90..92], &[0.0, 0.2]);
        assert_eq!(&f[92..96], &[1.0, 0.0, -0.8, 0.0]);
        assert_eq!(&f[96..100], &[1.0, 1.5, 1.5, 0.0]);
        assert!(f[100..].iter().all(|&v| v == 0.0));
    }

    #[test]
    fn contest_tells_robots_within_and_beyond_comm_range_apart() {
        let obs = Observation {
            step: 3,
            robot: 1,
            pose: Default::default(),
            far: Vec::new(),
            // Robot 6 at (8, 0) is within r_c = 10 and reaches targets 1 and 2; robot 9 at
            // (0, -16) is beyond it and reaches targets 1 and 3.
            robots: vec![robot(9, 0.0, -16.0), robot(6, 8.0, 0.0)],
            targets: vec![
                target(1, 0.0, 2.0, &[Stay, Up, Down, Left, Right]),
                target(2, 13.0, 0.0, &[Right]),
                target(3, 0.0, -10.0, &[Up]),
            ],
        };
        let f = FeatureConfig::paper(FeatureSet::Contest).extract(&obs);
        assert_eq!(f.len(), 147);
        assert_eq!(&f[..5], &[0.1, 0.2, 0.1, 0.1, 0.2]);
        assert_eq!(&f[5..10], &[0.1, 0.1, 0.1, 0.1, 0.2]);
        assert_eq!(&f[10..15], &[0.1, 0.2, 0.1, 0.1, 0.1]);
        assert_eq!(&f[15..20], &[1.0, 0.0, 2.0 / 26.0, 1.0, 1.0]);
        assert_eq!(&f[35..40], &[1.0, 0.0, -10.0 / 26.0, 0.0, 1.0]);
        assert_eq!(&f[95..100], &[1.0, 0.5, 0.0, 1.0, 0.0]);
        assert_eq!(&f[115..117], &[0.2, 0.2]);
        assert_eq!(&f[117..122], &[1.0, 0.4, 0.0, 1.0, 0.2]);
        assert_eq!(&f[122..127], &[1.0, 0.0, -0.8, 0.0, 0.2]);
        assert!(f[127..].iter().all(|&v| v == 0.0));
        // The same observation in `rich`: one contested flag, no shared counts.
        let rich = FeatureConfig::paper(FeatureSet::Rich).extract(&obs);
        assert_eq!(&rich[5..10], &[0.1, 0.2, 0.1, 0.1, 0.2]);
        assert_eq!(&rich[92..96], &[1.0, 0.4, 0.0, 1.0]);
    }

    #[test]
    fn features_do_not_depend_on_report_order() {
        let mut obs = Observation {
            robots: (0..12)
                .map(|i| robot(i, (i % 5) as f32 - 2.0, (i / 5) as f32 * 3.0 - 3.0))
                .collect(),
            targets: (0..40)
                .map(|i| {
                    let ps = [[Up, Left], [Down, Right], [Stay, Up]][i as usize % 3];
                    target(
                        i,
                        (i % 7) as f32 * 3.0 - 9.0,
                        (i % 11) as f32 * 2.0 - 10.0,
                        &ps,
                    )
                })
                .collect(),
            ..Default::default()
        };
        for set in FeatureSet::ALL {
            let config = FeatureConfig::paper(set);
            let before = config.extract(&obs);
            obs.robots.reverse();
            obs.targets.reverse();
            assert_eq!(before, config.extract(&obs), "{set}");
        }
    }

    #[test]
    fn empty_observation_is_padding() {
        let obs = Observation::default();
        let paper = FeatureConfig::paper(FeatureSet::Paper).extract(&obs);
        assert!(paper.iter().all(|&v| v == -1.0));
        for set in [FeatureSet::Rich, FeatureSet::Contest] {
            let f = FeatureConfig::paper(set).extract(&obs);
            assert!(f.iter().all(|&v| v == 0.0), "{set}");
        }
    }

    #[test]
    fn config_rejects_zero_ranges() {
        let mut config = FeatureConfig::paper(FeatureSet::Paper);
        config.communication_range = 0.0;
        assert_eq!(
            config.validate(),
            Err(FeatureConfigError::NotPositive {
                name: "communication_range",
                value: 0.0
            })
        );
    }

    #[test]
    fn set_names_round_trip() {
        for set in FeatureSet::ALL {
            assert_eq!(FeatureSet::from_name(set.name()), Some(set));
            let json = serde_json::to_string(&set).unwrap();
            assert_eq!(json, format!("\"{}\"", set.name()));
        }
    }
}
