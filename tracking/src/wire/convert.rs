//! Between an [`Observation`] and its [`WireObservation`], and the checks at that boundary.
//!
//! Data that crosses a process boundary may be wrong: more entries than the payload holds,
//! non-finite positions, masks naming primitives that do not exist, a count that was never
//! written. Each such defect is repaired (clipped or dropped) and reported as a [`Repair`], so
//! a robot keeps deciding; an observation that cannot be used at all (another run, another
//! robot, a step that does not move forward) is a [`Rejected`].

use super::payload::{
    MAX_SENSED_ROBOTS, MAX_SENSED_TARGETS, WireObservation, WireSensedRobot, WireSensedTarget,
};
use crate::{Observation, Primitive, RobotId, SensedRobot, SensedTarget};
use nalgebra::Vector2;

/// The bits of a primitive mask that name a primitive.
const PRIMITIVE_BITS: u8 = (1 << Primitive::COUNT) - 1;

/// A defect found in an observation and how it was repaired.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Repair {
    #[error("{found} sensed robots exceed the capacity {capacity}: kept the nearest {capacity}")]
    TooManyRobots { found: usize, capacity: usize },
    #[error("{found} sensed targets exceed the capacity {capacity}: kept the nearest {capacity}")]
    TooManyTargets { found: usize, capacity: usize },
    #[error("sensed robot {id} has a non-finite offset: dropped")]
    NonFiniteRobot { id: RobotId },
    #[error("sensed robot {id} is the observer itself or repeated: dropped")]
    DuplicateRobot { id: RobotId },
    #[error("target {id} has a non-finite offset: dropped")]
    NonFiniteTarget { id: u32 },
    #[error("target {id} has mask {mask:#04x} with bits beyond the five primitives: masked")]
    MaskOutOfRange { id: u32, mask: u8 },
    #[error("target {id} is covered by no primitive: dropped")]
    EmptyMask { id: u32 },
}

/// An observation a robot must not use.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Rejected {
    #[error("observation of run {found:#x}, this robot belongs to run {expected:#x}")]
    WrongRun { expected: u64, found: u64 },
    #[error("observation for robot {found}, this is robot {expected}")]
    WrongRobot { expected: RobotId, found: RobotId },
    #[error("step {step} does not follow step {last}")]
    StepNotIncreasing { last: u64, step: u64 },
}

/// Writes `obs` into `out`, keeping the nearest entries when the payload cannot hold them all.
pub fn encode_observation(
    obs: &Observation,
    run: u64,
    stamp_ns: u64,
    out: &mut WireObservation,
) -> Vec<Repair> {
    let mut repairs = Vec::new();
    out.run = run;
    out.step = obs.step;
    out.stamp_ns = stamp_ns;
    out.robot = obs.robot;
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
        *slot = WireSensedTarget {
            id: t.id,
            dx: t.offset.x,
            dy: t.offset.y,
            primitives: t.primitives,
            _pad: [0; 3],
        };
    }
    repairs
}

/// Reads an observation from `wire`, clipping counts to the capacity and repairing entries
/// (see [`sanitize_observation`]).
pub fn decode_observation(wire: &WireObservation) -> (Observation, Vec<Repair>) {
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
    let mut obs = Observation {
        step: wire.step,
        robot: wire.robot,
        robots: wire.robots[..robot_count]
            .iter()
            .map(|r| SensedRobot {
                id: r.id,
                offset: Vector2::new(r.dx, r.dy),
            })
            .collect(),
        targets: wire.targets[..target_count]
            .iter()
            .map(|t| SensedTarget {
                id: t.id,
                offset: Vector2::new(t.dx, t.dy),
                primitives: t.primitives,
            })
            .collect(),
    };
    repairs.extend(sanitize_observation(&mut obs));
    (obs, repairs)
}

/// Drops entries with non-finite offsets, the observer itself and repeated robots, and
/// targets no primitive covers; masks away bits that name no primitive.
pub fn sanitize_observation(obs: &mut Observation) -> Vec<Repair> {
    let mut repairs = Vec::new();
    let me = obs.robot;
    let mut seen = Vec::with_capacity(obs.robots.len());
    obs.robots.retain(|r| {
        if !(r.offset.x.is_finite() && r.offset.y.is_finite()) {
            repairs.push(Repair::NonFiniteRobot { id: r.id });
            return false;
        }
        if r.id == me || seen.contains(&r.id) {
            repairs.push(Repair::DuplicateRobot { id: r.id });
            return false;
        }
        seen.push(r.id);
        true
    });
    obs.targets.retain_mut(|t| {
        if !(t.offset.x.is_finite() && t.offset.y.is_finite()) {
            repairs.push(Repair::NonFiniteTarget { id: t.id });
            return false;
        }
        if t.primitives & !PRIMITIVE_BITS != 0 {
            repairs.push(Repair::MaskOutOfRange {
                id: t.id,
                mask: t.primitives,
            });
            t.primitives &= PRIMITIVE_BITS;
        }
        if t.primitives == 0 {
            repairs.push(Repair::EmptyMask { id: t.id });
            return false;
        }
        true
    });
    repairs
}

/// What a robot accepts: observations of its run, for itself, with increasing steps.
#[derive(Clone, Debug)]
pub struct ObservationGuard {
    run: u64,
    robot: RobotId,
    last_step: Option<u64>,
}

impl ObservationGuard {
    pub fn new(run: u64, robot: RobotId) -> ObservationGuard {
        ObservationGuard {
            run,
            robot,
            last_step: None,
        }
    }

    /// The last step accepted.
    pub fn last_step(&self) -> Option<u64> {
        self.last_step
    }

    /// Accepts an observation of `run` for `robot` at `step`, or says why not.
    pub fn admit(&mut self, run: u64, robot: RobotId, step: u64) -> Result<(), Rejected> {
        if run != self.run {
            return Err(Rejected::WrongRun {
                expected: self.run,
                found: run,
            });
        }
        if robot != self.robot {
            return Err(Rejected::WrongRobot {
                expected: self.robot,
                found: robot,
            });
        }
        if let Some(last) = self.last_step.filter(|&last| step <= last) {
            return Err(Rejected::StepNotIncreasing { last, step });
        }
        self.last_step = Some(step);
        Ok(())
    }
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

    fn obs(robots: usize, targets: usize) -> Observation {
        Observation {
            step: 4,
            robot: 2,
            robots: (0..robots)
                .map(|i| SensedRobot {
                    id: i as u32 + 10,
                    offset: Vector2::new(i as f32, 1.0),
                })
                .collect(),
            targets: (0..targets)
                .map(|i| SensedTarget {
                    id: i as u32,
                    offset: Vector2::new(-(i as f32), 2.0),
                    primitives: 1 + (i % 31) as u8,
                })
                .collect(),
        }
    }

    #[test]
    fn round_trips_within_capacity() {
        let o = obs(5, 40);
        let mut wire = WireObservation::empty(0, 0, 0);
        assert!(encode_observation(&o, 7, 99, &mut wire).is_empty());
        assert_eq!((wire.run, wire.stamp_ns), (7, 99));
        let (back, repairs) = decode_observation(&wire);
        assert!(repairs.is_empty());
        assert_eq!(back, o);
    }

    #[test]
    fn clips_to_the_nearest_entries_beyond_capacity() {
        let o = obs(MAX_SENSED_ROBOTS + 3, MAX_SENSED_TARGETS + 1);
        let mut wire = WireObservation::empty(0, 0, 0);
        let repairs = encode_observation(&o, 0, 0, &mut wire);
        assert_eq!(repairs.len(), 2);
        assert_eq!(wire.robot_count as usize, MAX_SENSED_ROBOTS);
        assert_eq!(wire.target_count as usize, MAX_SENSED_TARGETS);
        let farthest = o.robots.last().unwrap().id;
        assert!(wire.robots.iter().all(|r| r.id != farthest));
    }

    #[test]
    fn corrupt_counts_and_values_are_repaired() {
        let mut wire = WireObservation::empty(0, 1, 2);
        encode_observation(&obs(3, 3), 0, 0, &mut wire);
        wire.robot_count = u32::MAX;
        wire.target_count = 3;
        wire.robots[1].dx = f32::NAN;
        wire.robots[3].id = 2; // the observer itself, in a slot past the written ones
        wire.targets[0].dy = f32::INFINITY;
        wire.targets[1].primitives = 0xe1;
        wire.targets[2].primitives = 0xe0;
        let (o, repairs) = decode_observation(&wire);
        assert!(repairs.contains(&Repair::TooManyRobots {
            found: u32::MAX as usize,
            capacity: MAX_SENSED_ROBOTS
        }));
        assert!(repairs.contains(&Repair::NonFiniteRobot { id: 11 }));
        assert!(repairs.contains(&Repair::DuplicateRobot { id: 2 }));
        assert!(repairs.contains(&Repair::NonFiniteTarget { id: 0 }));
        assert!(repairs.contains(&Repair::EmptyMask { id: 2 }));
        assert_eq!(o.targets.len(), 1);
        assert_eq!(o.targets[0].primitives, 0x01);
        assert!(o.robots.iter().all(|r| r.offset.x.is_finite() && r.id != 2));
    }

    #[test]
    fn guard_rejects_other_runs_robots_and_old_steps() {
        let mut g = ObservationGuard::new(5, 3);
        assert!(g.admit(5, 3, 0).is_ok());
        assert!(g.admit(5, 3, 2).is_ok());
        assert_eq!(
            g.admit(5, 3, 2),
            Err(Rejected::StepNotIncreasing { last: 2, step: 2 })
        );
        assert_eq!(
            g.admit(5, 3, 1),
            Err(Rejected::StepNotIncreasing { last: 2, step: 1 })
        );
        assert!(matches!(g.admit(6, 3, 9), Err(Rejected::WrongRun { .. })));
        assert!(matches!(g.admit(5, 4, 9), Err(Rejected::WrongRobot { .. })));
        assert_eq!(g.last_step(), Some(2));
    }
}
