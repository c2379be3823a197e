//! [`Detections`] <-> [`WireDetections`].

use super::{Discarded, same_run};
use crate::payload::{
    MAX_SENSED_ROBOTS, MAX_SENSED_TARGETS, WireDetectedTarget, WireDetections, WireSensedRobot,
};
use nalgebra::Vector2;
use tracking::observation::Repair;
use tracking::{DetectedTarget, Detections, SensedRobot};

/// Writes `obs` into `out`, keeping the nearest entries when the payload cannot hold them all.
pub fn encode_detections(
    obs: &Detections,
    run: u64,
    stamp_ns: u64,
    weights_version: u32,
    out: &mut WireDetections,
) -> Vec<Repair> {
    let mut repairs = Vec::new();
    out.run = run;
    out.step = obs.step;
    out.stamp_ns = stamp_ns;
    out.robot = obs.robot;
    out.weights_version = weights_version;
    out.pose_x = obs.pose.x;
    out.pose_y = obs.pose.y;
    let robots = nearest(&obs.robots, MAX_SENSED_ROBOTS, |r| r.offset);
    if robots.len() < obs.robots.len() {
        repairs.push(Repair::TooManyRobots {
            found: obs.robots.len(),
            capacity: MAX_SENSED_ROBOTS,
        });
    }
    out.robot_count = robots.len() as u32;
    for (slot, r) in out.robots.iter_mut().zip(&robots) {
        *slot = WireSensedRobot {
            id: r.id,
            dx: r.offset.x,
            dy: r.offset.y,
        };
    }
    let targets = nearest(&obs.targets, MAX_SENSED_TARGETS, |t| t.offset);
    if targets.len() < obs.targets.len() {
        repairs.push(Repair::TooManyTargets {
            found: obs.targets.len(),
            capacity: MAX_SENSED_TARGETS,
        });
    }
    out.target_count = targets.len() as u32;
    for (slot, t) in out.targets.iter_mut().zip(&targets) {
        *slot = WireDetectedTarget {
            id: t.id,
            dx: t.offset.x,
            dy: t.offset.y,
        };
    }
    repairs
}

/// A robot's readings as decoded, with the weights version the team decides with at their
/// step.
#[derive(Clone, Debug, PartialEq)]
pub struct DecodedDetections {
    pub detections: Detections,
    pub weights_version: u32,
    /// Counts clipped to the payload's capacity.
    pub repairs: Vec<Repair>,
}

/// Reads the detections of run `run` from `wire`, clipping its counts to the capacity.
pub fn decode_detections(wire: &WireDetections, run: u64) -> Result<DecodedDetections, Discarded> {
    same_run(run, wire.run)?;
    let mut repairs = Vec::new();
    let robot_count = clip_count(wire.robot_count, MAX_SENSED_ROBOTS);
    if robot_count < wire.robot_count as usize {
        repairs.push(Repair::TooManyRobots {
            found: wire.robot_count as usize,
            capacity: MAX_SENSED_ROBOTS,
        });
    }
    let target_count = clip_count(wire.target_count, MAX_SENSED_TARGETS);
    if target_count < wire.target_count as usize {
        repairs.push(Repair::TooManyTargets {
            found: wire.target_count as usize,
            capacity: MAX_SENSED_TARGETS,
        });
    }
    let detections = Detections {
        step: wire.step,
        robot: wire.robot,
        pose: Vector2::new(wire.pose_x, wire.pose_y),
        robots: wire.robots[..robot_count]
            .iter()
            .map(|r| SensedRobot {
                id: r.id,
                offset: Vector2::new(r.dx, r.dy),
            })
            .collect(),
        targets: wire.targets[..target_count]
            .iter()
            .map(|t| DetectedTarget {
                id: t.id,
                offset: Vector2::new(t.dx, t.dy),
            })
            .collect(),
    };
    Ok(DecodedDetections {
        detections,
        weights_version: wire.weights_version,
        repairs,
    })
}

fn clip_count(count: u32, capacity: usize) -> usize {
    (count as usize).min(capacity)
}

/// The `capacity` entries nearest the observer, in their original order when all fit.
fn nearest<T: Copy>(items: &[T], capacity: usize, offset: impl Fn(&T) -> Vector2<f32>) -> Vec<T> {
    if items.len() <= capacity {
        return items.to_vec();
    }
    let mut sorted = items.to_vec();
    sorted.sort_by(|a, b| {
        offset(a)
            .norm_squared()
            .total_cmp(&offset(b).norm_squared())
    });
    sorted.truncate(capacity);
    sorted
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(robots: usize, targets: usize) -> Detections {
        Detections {
            step: 4,
            robot: 2,
            pose: Vector2::new(12.0, 30.5),
            robots: (0..robots)
                .map(|i| SensedRobot {
                    id: i as u32 + 10,
                    offset: Vector2::new(i as f32, 1.0),
                })
                .collect(),
            targets: (0..targets)
                .map(|i| DetectedTarget {
                    id: i as u32,
                    offset: Vector2::new(-(i as f32), 2.0),
                })
                .collect(),
        }
    }

    #[test]
    fn round_trips_within_capacity() {
        let o = obs(5, 40);
        let mut wire = WireDetections::empty(0, 0, 0);
        assert!(encode_detections(&o, 7, 99, 3, &mut wire).is_empty());
        assert_eq!((wire.run, wire.stamp_ns, wire.weights_version), (7, 99, 3));
        let back = decode_detections(&wire, 7).unwrap();
        assert!(back.repairs.is_empty());
        assert_eq!((back.detections, back.weights_version), (o, 3));
    }

    #[test]
    fn clips_to_the_nearest_entries_beyond_capacity() {
        let o = obs(MAX_SENSED_ROBOTS + 3, MAX_SENSED_TARGETS + 1);
        let mut wire = WireDetections::empty(0, 0, 0);
        let repairs = encode_detections(&o, 0, 0, 0, &mut wire);
        assert_eq!(repairs.len(), 2);
        assert_eq!(wire.robot_count as usize, MAX_SENSED_ROBOTS);
        assert_eq!(wire.target_count as usize, MAX_SENSED_TARGETS);
        let farthest = o.robots.last().unwrap().id;
        assert!(wire.robots.iter().all(|r| r.id != farthest));
    }

    #[test]
    fn corrupt_counts_are_clipped_and_other_runs_discarded() {
        let mut wire = WireDetections::empty(0, 1, 2);
        encode_detections(&obs(3, 3), 5, 0, 0, &mut wire);
        wire.robot_count = u32::MAX;
        let decoded = decode_detections(&wire, 5).unwrap();
        let (o, repairs) = (decoded.detections, decoded.repairs);
        assert!(repairs.contains(&Repair::TooManyRobots {
            found: u32::MAX as usize,
            capacity: MAX_SENSED_ROBOTS
        }));
        assert_eq!(o.robots.len(), MAX_SENSED_ROBOTS);
        assert_eq!(
            decode_detections(&wire, 6).unwrap_err(),
            Discarded::ForeignRun {
                expected: 6,
                found: 5
            }
        );
    }
}
