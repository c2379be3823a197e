//! What ROS 2 messages mean to a robot, converted once: a pose and detections in, the same
//! [`Detections`] every other sensor delivers out; an action out as a goal and diagnostics.
//!
//! Frames and units: the map frame (`map` unless configured) with one metre per cell of the
//! area's grid, cell centres at integer coordinates (`tracking`'s frame, `z` ignored). A
//! detection is one [`Detection3D`]: its first hypothesis's `class_id` says `robot` or
//! `target`, its `id` is the robot's or target's number, and `bbox.center` its position in
//! the map frame.

use super::message::{
    Detection3DArray, DiagnosticArray, DiagnosticStatus, Header, KeyValue, Point, Pose,
    PoseStamped, Time,
};
use nalgebra::Vector2;
use tracking::action::micros;
use tracking::{ActionReport, DetectedTarget, Detections, RobotId, SensedRobot};

/// The `class_id` of a detected robot.
pub const ROBOT_CLASS: &str = "robot";
/// The `class_id` of a detected target.
pub const TARGET_CLASS: &str = "target";

/// A message the robot cannot use as it is.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Unusable {
    #[error("frame `{found}`, not the map frame `{expected}`")]
    Frame { found: String, expected: String },
    #[error("position ({x}, {y}) is not finite")]
    NotFinite { x: f64, y: f64 },
    #[error("stamp {sec} s {nanosec} ns lies before the Unix epoch")]
    BeforeEpoch { sec: i32, nanosec: u32 },
}

impl Unusable {
    /// The kind of problem, to say once per topic.
    pub fn kind(&self) -> &'static str {
        match self {
            Unusable::Frame { .. } => "samples in another frame",
            Unusable::NotFinite { .. } => "positions that are not finite",
            Unusable::BeforeEpoch { .. } => "stamps before the Unix epoch",
        }
    }
}

/// A pose as the robot reads it: where, and when it was taken (Unix ns).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StampedPosition {
    pub position: Vector2<f64>,
    pub stamp_ns: u64,
}

/// What a detections message holds, positions in the map frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Detected {
    pub stamp_ns: u64,
    pub robots: Vec<(RobotId, Vector2<f64>)>,
    pub targets: Vec<(tracking::TargetId, Vector2<f64>)>,
    /// Detections left out: an unknown class, an id that is not a number, a position that
    /// is not finite.
    pub dropped: usize,
}

fn stamp_ns(header: &Header, frame: &str) -> Result<u64, Unusable> {
    if header.frame_id != frame {
        return Err(Unusable::Frame {
            found: header.frame_id.clone(),
            expected: frame.to_owned(),
        });
    }
    header.stamp.unix_ns().ok_or(Unusable::BeforeEpoch {
        sec: header.stamp.sec,
        nanosec: header.stamp.nanosec,
    })
}

/// The point's `x, y`, if finite as the robot keeps them (f32: 1e39 is finite in f64, not
/// there).
fn finite(point: &Point) -> Option<Vector2<f64>> {
    let fits = |v: f64| (v as f32).is_finite();
    (fits(point.x) && fits(point.y)).then(|| Vector2::new(point.x, point.y))
}

/// The robot's position in `pose`, which must be in `frame`.
pub fn position(pose: &PoseStamped, frame: &str) -> Result<StampedPosition, Unusable> {
    let stamp_ns = stamp_ns(&pose.header, frame)?;
    let p = &pose.pose.position;
    let position = finite(p).ok_or(Unusable::NotFinite { x: p.x, y: p.y })?;
    Ok(StampedPosition { position, stamp_ns })
}

/// The robots and targets in `detections`, which must be in `frame`. A robot's id must be
/// a team member's, below `team` (each would be a neighbour to link to); beyond the sensor
/// capacities of the wire ([`crate::MAX_SENSED_ROBOTS`], [`crate::MAX_SENSED_TARGETS`]),
/// detections are dropped.
pub fn detected(
    detections: &Detection3DArray,
    frame: &str,
    team: u32,
) -> Result<Detected, Unusable> {
    let mut out = Detected {
        stamp_ns: stamp_ns(&detections.header, frame)?,
        ..Detected::default()
    };
    for d in &detections.detections {
        let class = d.results.first().map(|r| r.hypothesis.class_id.as_str());
        let at = finite(&d.bbox.center.position);
        let robots_full = out.robots.len() >= crate::MAX_SENSED_ROBOTS;
        let targets_full = out.targets.len() >= crate::MAX_SENSED_TARGETS;
        match (class, d.id.parse::<u32>(), at) {
            (Some(ROBOT_CLASS), Ok(id), Some(at)) if id < team && !robots_full => {
                out.robots.push((id, at));
            }
            (Some(TARGET_CLASS), Ok(id), Some(at)) if !targets_full => out.targets.push((id, at)),
            _ => out.dropped += 1,
        }
    }
    Ok(out)
}

/// Robot `robot`'s detections of step `step`: its pose, and what it detected as offsets from
/// it (itself left out).
pub fn detections(robot: RobotId, step: u64, pose: Vector2<f64>, seen: &Detected) -> Detections {
    let offset = |at: &Vector2<f64>| (at - pose).cast::<f32>();
    Detections {
        step,
        robot,
        pose: pose.cast::<f32>(),
        robots: seen
            .robots
            .iter()
            .filter(|(id, _)| *id != robot)
            .map(|(id, at)| SensedRobot {
                id: *id,
                offset: offset(at),
            })
            .collect(),
        targets: seen
            .targets
            .iter()
            .map(|(id, at)| DetectedTarget {
                id: *id,
                offset: offset(at),
            })
            .collect(),
    }
}

/// The goal a flight stack flies to: `destination` in `frame`, level, stamped `stamp_ns`.
pub fn goal(destination: Vector2<f64>, frame: &str, stamp_ns: u64) -> PoseStamped {
    PoseStamped {
        header: Header {
            stamp: Time::from_unix_ns(stamp_ns),
            frame_id: frame.to_owned(),
        },
        pose: Pose {
            position: Point {
                x: destination.x,
                y: destination.y,
                z: 0.0,
            },
            ..Pose::default()
        },
    }
}

/// The robot's health after a decision, for `/diagnostics`: OK, or WARN when a safety rule
/// replaced the policy's choice; the decision's step, primitive and latencies as values.
pub fn diagnostics(node: &str, report: &ActionReport, stamp_ns: u64) -> DiagnosticArray {
    let rules: Vec<&str> = report.safety.iter().map(|r| r.name()).collect();
    let (level, message) = match rules.is_empty() {
        true => (DiagnosticStatus::OK, "deciding".to_owned()),
        false => (
            DiagnosticStatus::WARN,
            format!("safety: {}", rules.join(",")),
        ),
    };
    let value = |key: &str, value: String| KeyValue {
        key: key.to_owned(),
        value,
    };
    DiagnosticArray {
        header: Header {
            stamp: Time::from_unix_ns(stamp_ns),
            frame_id: String::new(),
        },
        status: vec![DiagnosticStatus {
            level,
            name: format!("{node}: decision"),
            message,
            hardware_id: format!("robot_{}", report.robot),
            values: vec![
                value("step", report.step.to_string()),
                value("primitive", report.primitive.index().to_string()),
                value("decision_us", micros(report.decision).to_string()),
                value("compute_us", micros(report.compute).to_string()),
                value("wait_us", micros(report.wait).to_string()),
                value("weights_version", report.weights_version.to_string()),
                value("neighbours", report.neighbours.to_string()),
                value("safety", rules.join(",")),
            ],
        }],
    }
}

#[cfg(test)]
mod tests {
    use super::super::message::*;
    use super::*;

    fn detection(class: &str, id: &str, x: f64, y: f64) -> Detection3D {
        Detection3D {
            results: vec![ObjectHypothesisWithPose {
                hypothesis: ObjectHypothesis {
                    class_id: class.to_owned(),
                    score: 1.0,
                },
                ..Default::default()
            }],
            bbox: BoundingBox3D {
                center: Pose {
                    position: Point { x, y, z: 0.0 },
                    ..Pose::default()
                },
                ..Default::default()
            },
            id: id.to_owned(),
            ..Default::default()
        }
    }

    fn header(frame: &str) -> Header {
        Header {
            stamp: Time {
                sec: 10,
                nanosec: 5,
            },
            frame_id: frame.to_owned(),
        }
    }

    #[test]
    fn detections_become_offsets_from_the_robot() {
        let array = Detection3DArray {
            header: header("map"),
            detections: vec![
                detection(ROBOT_CLASS, "4", 12.0, 20.0),
                detection(ROBOT_CLASS, "3", 10.0, 20.0),
                detection(TARGET_CLASS, "17", 9.0, 25.0),
                detection("tree", "1", 9.0, 25.0),
                detection(TARGET_CLASS, "x", 9.0, 25.0),
                detection(TARGET_CLASS, "2", f64::NAN, 25.0),
            ],
        };
        let seen = detected(&array, "map", 8).unwrap();
        assert_eq!((seen.stamp_ns, seen.dropped), (10_000_000_005, 3));
        // A robot id outside the team would be a neighbour to link to: dropped.
        assert_eq!(detected(&array, "map", 4).unwrap().dropped, 4);
        let d = detections(3, 8, Vector2::new(10.0, 20.0), &seen);
        assert_eq!(
            d.robots,
            vec![SensedRobot {
                id: 4,
                offset: Vector2::new(2.0, 0.0)
            }]
        );
        assert_eq!(
            d.targets,
            vec![DetectedTarget {
                id: 17,
                offset: Vector2::new(-1.0, 5.0)
            }]
        );
        assert_eq!((d.step, d.robot, d.pose), (8, 3, Vector2::new(10.0, 20.0)));
    }

    #[test]
    fn other_frames_and_bad_poses_are_unusable() {
        let mut pose = PoseStamped {
            header: header("odom"),
            ..Default::default()
        };
        assert!(matches!(
            position(&pose, "map"),
            Err(Unusable::Frame { .. })
        ));
        pose.header.frame_id = "map".to_owned();
        pose.pose.position.x = f64::NAN;
        assert!(matches!(
            position(&pose, "map"),
            Err(Unusable::NotFinite { .. })
        ));
        pose.pose.position.x = 1e39;
        assert!(matches!(
            position(&pose, "map"),
            Err(Unusable::NotFinite { .. })
        ));
        pose.pose.position.x = 1.0;
        pose.header.stamp.sec = -1;
        assert!(matches!(
            position(&pose, "map"),
            Err(Unusable::BeforeEpoch { .. })
        ));
    }
}
