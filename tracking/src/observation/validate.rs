//! What every observation goes through before a policy sees it, whatever its source.
//!
//! Data from a sensor may be wrong: non-finite positions, the observer listed among the robots
//! it senses, masks naming primitives that do not exist. Each such defect is repaired
//! (dropped or masked) and reported as a [`Repair`], so a robot keeps deciding; an
//! observation that cannot be used at all (another robot's, a step that does not move
//! forward) is [`Rejected`].

use super::Observation;
use crate::{Primitive, RobotId, TargetId};

/// The bits of a primitive mask that name a primitive.
pub const PRIMITIVE_BITS: u8 = (1 << Primitive::COUNT) - 1;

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
    NonFiniteTarget { id: TargetId },
    #[error("target {id} has mask {mask:#04x} with bits beyond the five primitives: masked")]
    MaskOutOfRange { id: TargetId, mask: u8 },
    #[error("target {id} is covered by no primitive: dropped")]
    EmptyMask { id: TargetId },
}

/// An observation a robot must not use.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Rejected {
    #[error("observation for robot {found}, this is robot {expected}")]
    WrongRobot { expected: RobotId, found: RobotId },
    #[error("step {step} does not follow step {last}")]
    StepNotIncreasing { last: u64, step: u64 },
}

/// Drops entries with non-finite offsets, the observer itself and repeated robots, and
/// targets no primitive covers; masks away bits that name no primitive.
pub fn sanitize(obs: &mut Observation) -> Vec<Repair> {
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

/// What a robot accepts: observations for itself, with increasing steps.
#[derive(Clone, Debug)]
pub struct ObservationGuard {
    robot: RobotId,
    last_step: Option<u64>,
}

impl ObservationGuard {
    pub fn new(robot: RobotId) -> ObservationGuard {
        ObservationGuard {
            robot,
            last_step: None,
        }
    }

    /// The last step accepted.
    pub fn last_step(&self) -> Option<u64> {
        self.last_step
    }

    /// Accepts `obs` (and [`sanitize`]s it) or says why not; the repairs made are returned.
    pub fn admit(&mut self, obs: &mut Observation) -> Result<Vec<Repair>, Rejected> {
        if obs.robot != self.robot {
            return Err(Rejected::WrongRobot {
                expected: self.robot,
                found: obs.robot,
            });
        }
        if let Some(last) = self.last_step.filter(|&last| obs.step <= last) {
            return Err(Rejected::StepNotIncreasing {
                last,
                step: obs.step,
            });
        }
        self.last_step = Some(obs.step);
        Ok(sanitize(obs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{SensedRobot, SensedTarget};
    use nalgebra::Vector2;

    fn obs(robot: RobotId, step: u64) -> Observation {
        Observation {
            step,
            robot,
            robots: Vec::new(),
            targets: Vec::new(),
        }
    }

    #[test]
    fn defects_are_repaired() {
        let mut o = obs(2, 0);
        o.robots = vec![
            SensedRobot {
                id: 1,
                offset: Vector2::new(f32::NAN, 0.0),
            },
            SensedRobot {
                id: 2,
                offset: Vector2::new(1.0, 0.0),
            },
            SensedRobot {
                id: 3,
                offset: Vector2::new(1.0, 0.0),
            },
            SensedRobot {
                id: 3,
                offset: Vector2::new(2.0, 0.0),
            },
        ];
        o.targets = vec![
            SensedTarget {
                id: 0,
                offset: Vector2::new(0.0, f32::INFINITY),
                primitives: 1,
            },
            SensedTarget {
                id: 1,
                offset: Vector2::new(0.0, 1.0),
                primitives: 0xe1,
            },
            SensedTarget {
                id: 2,
                offset: Vector2::new(0.0, 1.0),
                primitives: 0xe0,
            },
        ];
        let repairs = sanitize(&mut o);
        assert!(repairs.contains(&Repair::NonFiniteRobot { id: 1 }));
        assert!(repairs.contains(&Repair::DuplicateRobot { id: 2 }));
        assert!(repairs.contains(&Repair::DuplicateRobot { id: 3 }));
        assert!(repairs.contains(&Repair::NonFiniteTarget { id: 0 }));
        assert!(repairs.contains(&Repair::EmptyMask { id: 2 }));
        assert_eq!(o.robots.iter().map(|r| r.id).collect::<Vec<_>>(), vec![3]);
        assert_eq!(o.targets.len(), 1);
        assert_eq!(o.targets[0].primitives, 0x01);
    }

    #[test]
    fn guard_rejects_other_robots_and_old_steps() {
        let mut g = ObservationGuard::new(3);
        assert!(g.admit(&mut obs(3, 0)).is_ok());
        assert!(g.admit(&mut obs(3, 2)).is_ok());
        assert_eq!(
            g.admit(&mut obs(3, 2)),
            Err(Rejected::StepNotIncreasing { last: 2, step: 2 })
        );
        assert_eq!(
            g.admit(&mut obs(3, 1)),
            Err(Rejected::StepNotIncreasing { last: 2, step: 1 })
        );
        assert!(matches!(
            g.admit(&mut obs(4, 9)),
            Err(Rejected::WrongRobot { .. })
        ));
        assert_eq!(g.last_step(), Some(2));
    }
}
