//! What a robot's hardware reports, and how the robot turns it into an [`Observation`].
//!
//! A localization system (GNSS, motion capture, SLAM) gives the robot's own pose in the area;
//! the range sensor, the robots within sensing range; the camera, the targets within its
//! reach, each with its id and its offset from the robot. None of them knows which primitive
//! would cover which target: the robot computes that from its pose and its configuration
//! (move length, camera half width, the area's bounds) with [`Geometry::sweep`], the function
//! the planners' coverage sets are built with, so a robot's masks are the world's exactly.

use super::validate::Repair;
use super::{Observation, SensedRobot, SensedTarget};
use crate::{Cell, Geometry, Primitive, RobotConfig, RobotId, TargetId};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// A target the camera detected: where it is, not yet which primitives cover it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DetectedTarget {
    pub id: TargetId,
    /// Its position relative to the robot, `(dx, dy)` in cells.
    #[serde(with = "super::position_serde")]
    pub offset: Vector2<f32>,
}

/// Robot `robot`'s sensor readings at step `step`, as hardware reports them.
///
/// Frame and units: cells of the area's grid, `x` the column and `y` the row, cell centres
/// at integer coordinates, so cell `(0, 0)` spans `[-0.5, 0.5)` on both axes. Offsets are
/// target (or robot) minus observer, in the same axes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Detections {
    pub step: u64,
    pub robot: RobotId,
    /// The robot's own position in the area.
    #[serde(with = "super::position_serde")]
    pub pose: Vector2<f32>,
    /// Robots within sensing range, the observer excluded.
    pub robots: Vec<SensedRobot>,
    /// Targets within the camera's reach.
    pub targets: Vec<DetectedTarget>,
}

/// A sensor's detections of one step and the weights version the team decides with at that
/// step, as every source delivers them: world-sim over either transport, a sensor log line.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Reading {
    #[serde(flatten)]
    pub detections: Detections,
    /// [`NO_VERSION`](crate::rollout::NO_VERSION) when the source announces none (the robot
    /// keeps its active weights); absent from a sensor log line then.
    #[serde(default, skip_serializing_if = "is_no_version")]
    pub weights_version: u32,
    /// The step the detections were acquired at, when the sensor says it differs from their
    /// step (a sensor that holds its last sample, a topic that stopped): what the safety
    /// layer's stale rule judges. `None`: acquired at their step (absent from a log line).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acquired_step: Option<u64>,
}

fn is_no_version(v: &u32) -> bool {
    *v == crate::rollout::NO_VERSION
}

impl Detections {
    /// The observation these detections make for a robot configured as `config`: the cell it
    /// is in, the robots within its sensing range, and each target some primitive covers
    /// with the mask of those primitives.
    ///
    /// Expects finite values ([`super::validate::sanitize`] drops the others). A pose off the
    /// area is moved to the nearest cell, and robots beyond sensing range and targets beyond
    /// any sweep are dropped, each with a [`Repair`]; a target within reach that no primitive
    /// covers (a sweep clipped at the area's edge) is not a defect and is left out silently.
    pub fn perceive(&self, config: &RobotConfig) -> (Observation, Vec<Repair>) {
        let mut repairs = Vec::new();
        let geometry = &config.geometry;
        let cell = pose_cell(self.pose, geometry);
        // Targets are placed from the pose as measured, or, when it is off the area, from
        // the cell it was moved to.
        let origin = if cell_contains(cell, self.pose) {
            self.pose
        } else {
            repairs.push(Repair::PoseOutsideArea {
                x: self.pose.x,
                y: self.pose.y,
            });
            Vector2::new(cell.x as f32, cell.y as f32)
        };
        let range2 = config.sensing_range * config.sensing_range;
        let far2 = config.proximity_range.max(config.sensing_range).powi(2);
        let (mut robots, mut far) = (Vec::new(), Vec::new());
        for r in &self.robots {
            match r.offset.norm_squared() {
                d2 if d2 <= range2 => robots.push(*r),
                d2 if d2 <= far2 => far.push(*r),
                _ => repairs.push(Repair::RobotOutOfRange { id: r.id }),
            }
        }
        let reach = reach(geometry);
        let sweeps = Primitive::ALL.map(|p| geometry.sweep(cell, p));
        let targets = self
            .targets
            .iter()
            .filter_map(|t| {
                if t.offset.x.abs() > reach || t.offset.y.abs() > reach {
                    repairs.push(Repair::TargetOutOfReach { id: t.id });
                    return None;
                }
                let place = origin + t.offset;
                let at = Cell::new(place.x.round() as i32, place.y.round() as i32);
                let primitives = Primitive::ALL
                    .iter()
                    .filter(|p| sweeps[p.index()].contains(at))
                    .fold(0u8, |mask, p| mask | 1 << p.index());
                (primitives != 0).then_some(SensedTarget {
                    id: t.id,
                    offset: t.offset,
                    primitives,
                })
            })
            .collect();
        let observation = Observation {
            step: self.step,
            robot: self.robot,
            pose: cell,
            robots,
            far,
            targets,
        };
        (observation, repairs)
    }
}

/// How far from the robot, along either axis, a sweep reaches: a move's length and the
/// camera's half width, and half a cell for rounding.
pub fn reach(geometry: &Geometry) -> f32 {
    geometry.move_length as f32 + geometry.half_width as f32 + 0.5
}

/// The area's cell nearest to `pose`.
pub fn pose_cell(pose: Vector2<f32>, geometry: &Geometry) -> Cell {
    let grid = geometry.grid;
    let clamp = |v: f32, cells: u32| v.round().clamp(0.0, (cells - 1) as f32) as i32;
    Cell::new(clamp(pose.x, grid.width), clamp(pose.y, grid.height))
}

/// Whether `pose` lies within `cell` (half a cell around its centre).
fn cell_contains(cell: Cell, pose: Vector2<f32>) -> bool {
    (pose.x - cell.x as f32).abs() <= 0.5 && (pose.y - cell.y as f32).abs() <= 0.5
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Grid;

    fn config() -> RobotConfig {
        RobotConfig::paper(Grid::new(100, 100))
    }

    fn target(id: TargetId, dx: f32, dy: f32) -> DetectedTarget {
        DetectedTarget {
            id,
            offset: Vector2::new(dx, dy),
        }
    }

    fn at(x: f32, y: f32, targets: Vec<DetectedTarget>) -> Detections {
        Detections {
            step: 1,
            robot: 0,
            pose: Vector2::new(x, y),
            robots: Vec::new(),
            targets,
        }
    }

    #[test]
    fn masks_follow_the_sweeps_of_the_robots_cell() {
        // At (50, 50): Stay is 44..=56 square; Up reaches y = 24; Right reaches x = 76.
        let d = at(
            50.2,
            49.7,
            vec![
                target(0, 0.0, 0.0),
                target(1, 0.0, -26.0),
                target(2, 26.0, 6.0),
            ],
        );
        let (obs, repairs) = d.perceive(&config());
        assert!(repairs.is_empty());
        let masks: Vec<(u32, u8)> = obs.targets.iter().map(|t| (t.id, t.primitives)).collect();
        let all = (1 << Primitive::COUNT) - 1;
        let up = 1 << Primitive::Up.index();
        let right = 1 << Primitive::Right.index();
        assert_eq!(masks, [(0, all), (1, up), (2, right)]);
    }

    #[test]
    fn the_areas_edge_clips_sweeps_the_robot_cannot_see() {
        // Near the top edge, Up is clipped to the Stay square: a target 7 rows up is off the
        // area and no primitive covers it, so it is left out without a repair.
        let d = at(50.0, 3.0, vec![target(0, 0.0, -7.0), target(1, 0.0, -3.0)]);
        let (obs, repairs) = d.perceive(&config());
        assert!(repairs.is_empty());
        assert_eq!(obs.targets.len(), 1);
        assert_eq!(obs.targets[0].id, 1);
    }

    #[test]
    fn non_finite_readings_survive_a_json_round_trip() {
        let mut d = at(
            f32::NAN,
            3.0,
            vec![target(1, f32::INFINITY, f32::NEG_INFINITY)],
        );
        d.robots.push(SensedRobot {
            id: 2,
            offset: Vector2::new(1.5, f32::NAN),
        });
        let text = serde_json::to_string(&d).unwrap();
        assert!(text.contains(r#""pose":["NaN",3.0]"#), "{text}");
        let back: Detections = serde_json::from_str(&text).unwrap();
        assert!(back.pose.x.is_nan() && back.robots[0].offset.y.is_nan());
        assert_eq!(back.targets[0].offset.x, f32::INFINITY);
        let old: Detections = serde_json::from_str(
            r#"{"step":0,"robot":0,"pose":[null,1],"robots":[],"targets":[]}"#,
        )
        .unwrap();
        assert!(old.pose.x.is_nan());
        assert!(
            serde_json::from_str::<Detections>(
                r#"{"step":0,"robot":0,"pose":["x",1],"robots":[],"targets":[]}"#
            )
            .is_err()
        );
    }

    #[test]
    fn out_of_range_readings_are_repaired() {
        let mut d = at(-3.0, 120.0, vec![target(4, 0.0, 0.0), target(5, 1e9, 0.0)]);
        d.robots = vec![
            SensedRobot {
                id: 1,
                offset: Vector2::new(3.0, 4.0),
            },
            SensedRobot {
                id: 2,
                offset: Vector2::new(50.0, 4.0),
            },
            SensedRobot {
                id: 3,
                offset: Vector2::new(30.0, 4.0),
            },
        ];
        let (obs, repairs) = d.perceive(&config());
        assert_eq!(
            repairs,
            [
                Repair::PoseOutsideArea { x: -3.0, y: 120.0 },
                Repair::RobotOutOfRange { id: 2 },
                Repair::TargetOutOfReach { id: 5 },
            ]
        );
        assert_eq!(obs.robots.len(), 1);
        // Beyond r_s but within the proximity range: the safety layer's, not the policy's.
        assert_eq!(obs.far.iter().map(|r| r.id).collect::<Vec<_>>(), [3]);
        assert_eq!(obs.targets.iter().map(|t| t.id).collect::<Vec<_>>(), [4]);
    }
}
