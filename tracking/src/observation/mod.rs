//! What one robot's sensors report: the only input a robot's policy has.
//!
//! A range sensor gives the ids and relative positions of the robots within sensing range
//! `r_s`; the down-facing camera, for each primitive, the targets it would cover. A target
//! is reported once, with the set of primitives that cover it as a bit mask, so a report
//! stays small and per-primitive sets are recovered exactly.
//!
//! Whatever the source, a robot admits an observation through [`validate`] before its policy
//! sees it.

pub mod validate;

pub use validate::{ObservationGuard, Rejected, Repair};

use crate::graph::in_range;
use crate::{Primitive, RobotId, TargetId};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// Another robot seen by the range sensor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensedRobot {
    pub id: RobotId,
    /// Its position relative to the observer, `(dx, dy)` in cells.
    pub offset: Vector2<f32>,
}

/// A target seen by the camera.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensedTarget {
    pub id: TargetId,
    /// Its position relative to the observer, `(dx, dy)` in cells.
    pub offset: Vector2<f32>,
    /// Bit `p` set when primitive `p` covers the target.
    pub primitives: u8,
}

impl SensedTarget {
    /// Whether `primitive` covers this target.
    pub fn covered_by(&self, primitive: Primitive) -> bool {
        self.primitives >> primitive.index() & 1 == 1
    }
}

/// Robot `robot`'s sensor report at step `step`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    pub step: u64,
    pub robot: RobotId,
    /// Robots within sensing range, the observer excluded.
    pub robots: Vec<SensedRobot>,
    /// Targets that at least one primitive would cover.
    pub targets: Vec<SensedTarget>,
}

impl Observation {
    /// The ids of the targets each primitive would cover, in primitive order.
    pub fn coverage_sets(&self) -> [Vec<TargetId>; Primitive::COUNT] {
        sets_of_masks(self.targets.iter().map(|t| (t.id, t.primitives)))
    }

    /// The sensed robots within communication range `range`: this robot's neighbours.
    pub fn neighbours(&self, range: f32) -> impl Iterator<Item = &SensedRobot> {
        self.robots
            .iter()
            .filter(move |r| in_range(r.offset.x, r.offset.y, range))
    }
}

/// The ids of the targets each primitive covers, in primitive order, from `(target, mask)`
/// pairs (bit `p` of a mask set when primitive `p` covers the target).
pub fn sets_of_masks(
    targets: impl Iterator<Item = (TargetId, u8)> + Clone,
) -> [Vec<TargetId>; Primitive::COUNT] {
    Primitive::ALL.map(|p| {
        targets
            .clone()
            .filter(|&(_, mask)| mask >> p.index() & 1 == 1)
            .map(|(id, _)| id)
            .collect()
    })
}
