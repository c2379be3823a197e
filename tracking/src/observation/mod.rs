//! What one robot knows of the world at a step: the only input a robot's policy has.
//!
//! Sensors report [`Detections`]: the robot's pose, the ids and relative positions of the
//! robots within sensing range `r_s` and of the targets within the camera's reach. The robot
//! turns them into an [`Observation`]: each target once, with the set of primitives that
//! would cover it as a bit mask, so per-primitive sets are recovered exactly.
//!
//! Whatever the source, a robot admits a reading through [`validate`] before its policy
//! sees it.

pub mod detections;
pub mod validate;

pub use detections::{DetectedTarget, Detections, Reading};
pub use validate::{ObservationGuard, Rejected, Repair};

use crate::graph::in_range;
use crate::{Cell, Primitive, RobotId, TargetId};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// Another robot seen by the range sensor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensedRobot {
    pub id: RobotId,
    /// Its position relative to the observer, `(dx, dy)` in cells.
    #[serde(with = "position_serde")]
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

/// What robot `robot` knows at step `step`, its policy's input.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    pub step: u64,
    pub robot: RobotId,
    /// The robot's own cell (its pose, moved onto the area if it was off it): what the
    /// safety rules check moves from. The features use only relative positions.
    #[serde(default)]
    pub pose: Cell,
    /// Robots within sensing range, the observer excluded: the policy's view.
    pub robots: Vec<SensedRobot>,
    /// Robots beyond sensing range but within the proximity range: what the safety layer
    /// keeps clear of, never the policy's input.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub far: Vec<SensedRobot>,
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

/// Serde for an `[x, y]` offset or pose whose components may not be finite (a faulty
/// sensor's): JSON has no NaN or infinity, so those are written as the strings `"NaN"`,
/// `"inf"` and `"-inf"` (and `null` reads as NaN), so that a sensor log keeps what the
/// sensor said and its replay repairs it the same way.
pub mod position_serde {
    use nalgebra::Vector2;
    use serde::ser::SerializeTuple;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &Vector2<f32>, s: S) -> Result<S::Ok, S::Error> {
        let mut tuple = s.serialize_tuple(2)?;
        for c in [v.x, v.y] {
            match c {
                c if c.is_finite() => tuple.serialize_element(&c)?,
                c if c.is_nan() => tuple.serialize_element("NaN")?,
                c if c > 0.0 => tuple.serialize_element("inf")?,
                _ => tuple.serialize_element("-inf")?,
            }
        }
        tuple.end()
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Component {
        Number(Option<f32>),
        Text(String),
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vector2<f32>, D::Error> {
        let [x, y]: [Component; 2] = Deserialize::deserialize(d)?;
        let value = |c: Component| match c {
            Component::Number(n) => Ok(n.unwrap_or(f32::NAN)),
            Component::Text(t) => match t.as_str() {
                "NaN" => Ok(f32::NAN),
                "inf" => Ok(f32::INFINITY),
                "-inf" => Ok(f32::NEG_INFINITY),
                other => Err(serde::de::Error::custom(format!(
                    "`{other}` is not a number"
                ))),
            },
        };
        Ok(Vector2::new(value(x)?, value(y)?))
    }
}
