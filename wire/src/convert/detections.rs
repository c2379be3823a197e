//! [`Reading`] <-> [`WireDetections`].

use super::{Discarded, Message, same_run};
use crate::fields::Capped;
use crate::payload::{
    MAX_SENSED_ROBOTS, MAX_SENSED_TARGETS, WireDetectedTarget, WireDetections, WireSensedRobot,
};
use iceoryx2::prelude::ZeroCopySend;
use nalgebra::Vector2;
use tracking::observation::Repair;
use tracking::{DetectedTarget, Detections, Reading, SensedRobot};

impl Message for Reading {
    type Payload = WireDetections;

    /// Keeps the nearest entries when the payload cannot hold them all.
    fn to_payload(&self, run: u64, out: &mut WireDetections) -> Vec<Repair> {
        detections_payload(&self.detections, self.weights_version, run, out)
    }

    fn from_payload(wire: &WireDetections, run: u64) -> Result<Reading, Discarded> {
        same_run(run, wire.run)?;
        warn_clipped(wire, &wire.robots, |found| Repair::TooManyRobots {
            found,
            capacity: MAX_SENSED_ROBOTS,
        });
        warn_clipped(wire, &wire.targets, |found| Repair::TooManyTargets {
            found,
            capacity: MAX_SENSED_TARGETS,
        });
        let detections = Detections {
            step: wire.step,
            robot: wire.robot,
            pose: Vector2::new(wire.pose_x, wire.pose_y),
            robots: wire
                .robots
                .as_slice()
                .iter()
                .map(|r| SensedRobot {
                    id: r.id,
                    offset: Vector2::new(r.dx, r.dy),
                })
                .collect(),
            targets: wire
                .targets
                .as_slice()
                .iter()
                .map(|t| DetectedTarget {
                    id: t.id,
                    offset: Vector2::new(t.dx, t.dy),
                })
                .collect(),
        };
        // world-sim, the one sender of readings, senses at the step it numbers.
        Ok(Reading {
            detections,
            weights_version: wire.weights_version,
            acquired_step: None,
        })
    }
}

/// [`Reading::to_payload`] of `obs` announced with `weights_version`, for a sender that holds
/// the detections of the whole team and would otherwise copy each robot's.
pub fn detections_payload(
    obs: &Detections,
    weights_version: u32,
    run: u64,
    out: &mut WireDetections,
) -> Vec<Repair> {
    out.run = run;
    out.step = obs.step;
    out.robot = obs.robot;
    out.weights_version = weights_version;
    out.pose_x = obs.pose.x;
    out.pose_y = obs.pose.y;
    let robots = fill_nearest(
        &mut out.robots,
        &obs.robots,
        |r| (r.id, r.offset),
        |id, dx, dy| WireSensedRobot { id, dx, dy },
    );
    let targets = fill_nearest(
        &mut out.targets,
        &obs.targets,
        |t| (t.id, t.offset),
        |id, dx, dy| WireDetectedTarget { id, dx, dy },
    );
    let capacity = (MAX_SENSED_ROBOTS, MAX_SENSED_TARGETS);
    let robots = robots.map(|found| Repair::TooManyRobots {
        found,
        capacity: capacity.0,
    });
    let targets = targets.map(|found| Repair::TooManyTargets {
        found,
        capacity: capacity.1,
    });
    robots.into_iter().chain(targets).collect()
}

/// Fills `list` with the entries of `items` nearest the observer (`entry` makes each of
/// an id and an offset); how many there were if some had to be left out.
fn fill_nearest<T: Copy, W: ZeroCopySend + Copy + Default, const N: usize>(
    list: &mut Capped<W, N>,
    items: &[T],
    parts: impl Fn(&T) -> (u32, Vector2<f32>),
    entry: impl Fn(u32, f32, f32) -> W,
) -> Option<usize> {
    let kept = nearest(items, N, |item| parts(item).1);
    list.fill(kept.iter().map(|item| {
        let (id, offset) = parts(item);
        entry(id, offset.x, offset.y)
    }));
    (kept.len() < items.len()).then_some(items.len())
}

/// Says that `list` of `wire` names more entries than it holds, and that they were clipped.
fn warn_clipped<T: ZeroCopySend, const N: usize>(
    wire: &WireDetections,
    list: &Capped<T, N>,
    repair: impl FnOnce(usize) -> Repair,
) {
    if list.overflows() {
        let repair = repair(list.count as usize);
        tracing::warn!(
            robot = wire.robot,
            step = wire.step,
            "detections repaired: {repair}"
        );
    }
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

    fn reading(robots: usize, targets: usize) -> Reading {
        Reading {
            detections: Detections {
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
            },
            weights_version: 3,
            acquired_step: None,
        }
    }

    #[test]
    fn round_trips_within_capacity() {
        let r = reading(5, 40);
        let mut wire = Box::<WireDetections>::default();
        assert!(r.to_payload(7, &mut wire).is_empty());
        assert_eq!((wire.run, wire.weights_version), (7, 3));
        assert_eq!(Reading::from_payload(&wire, 7).unwrap(), r);
    }

    #[test]
    fn clips_to_the_nearest_entries_beyond_capacity() {
        let r = reading(MAX_SENSED_ROBOTS + 3, MAX_SENSED_TARGETS + 1);
        let mut wire = Box::<WireDetections>::default();
        let repairs = r.to_payload(0, &mut wire);
        assert_eq!(repairs.len(), 2);
        assert_eq!(wire.robots.count as usize, MAX_SENSED_ROBOTS);
        assert_eq!(wire.targets.count as usize, MAX_SENSED_TARGETS);
        let farthest = r.detections.robots.last().unwrap().id;
        assert!(wire.robots.as_slice().iter().all(|r| r.id != farthest));
    }

    #[test]
    fn corrupt_counts_are_clipped_and_other_runs_discarded() {
        let mut wire = Box::<WireDetections>::default();
        reading(3, 3).to_payload(5, &mut wire);
        wire.robots.count = u32::MAX;
        let decoded = Reading::from_payload(&wire, 5).unwrap();
        assert_eq!(decoded.detections.robots.len(), MAX_SENSED_ROBOTS);
        assert_eq!(
            Reading::from_payload(&wire, 6).unwrap_err(),
            Discarded::ForeignRun {
                expected: 6,
                found: 5
            }
        );
    }
}
