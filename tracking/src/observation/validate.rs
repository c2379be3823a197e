//! What every reading goes through before a policy sees it, whatever its source.
//!
//! Data from a sensor may be wrong: non-finite positions, the observer listed among the robots
//! it senses, a pose off the area, detections beyond any sensor's reach. Each such defect is
//! repaired (dropped or moved) and reported as a [`Repair`], so a robot keeps deciding; a
//! reading that cannot be used at all (another robot's, a step that does not move forward,
//! a pose that is not a number) is [`Rejected`].

use super::{Detections, Observation};
use crate::{Primitive, RobotConfig, RobotId, TargetId};

/// The bits of a primitive mask that name a primitive.
pub const PRIMITIVE_BITS: u8 = (1 << Primitive::COUNT) - 1;

/// A defect found in a reading and how it was repaired.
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
    #[error("sensed robot {id} is beyond the proximity range: dropped")]
    RobotOutOfRange { id: RobotId },
    #[error("target {id} has a non-finite offset: dropped")]
    NonFiniteTarget { id: TargetId },
    #[error("target {id} is beyond the reach of every primitive: dropped")]
    TargetOutOfReach { id: TargetId },
    #[error("pose ({x}, {y}) is off the area: moved to the nearest cell")]
    PoseOutsideArea { x: f32, y: f32 },
}

/// A reading a robot must not use.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Rejected {
    #[error("reading for robot {found}, this is robot {expected}")]
    WrongRobot { expected: RobotId, found: RobotId },
    #[error("step {step} does not follow step {last}")]
    StepNotIncreasing { last: u64, step: u64 },
    #[error("the pose is not a number")]
    NonFinitePose,
}

/// Drops detections with non-finite offsets, the observer itself and repeated robots.
pub fn sanitize(detections: &mut Detections) -> Vec<Repair> {
    let mut repairs = Vec::new();
    let me = detections.robot;
    let mut seen = Vec::with_capacity(detections.robots.len());
    detections.robots.retain(|r| {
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
    detections.targets.retain(|t| {
        let finite = t.offset.x.is_finite() && t.offset.y.is_finite();
        if !finite {
            repairs.push(Repair::NonFiniteTarget { id: t.id });
        }
        finite
    });
    repairs
}

/// What a robot accepts: readings for itself, with increasing steps and a pose.
#[derive(Clone, Debug)]
pub struct ObservationGuard {
    robot: RobotId,
    config: RobotConfig,
    last_step: Option<u64>,
}

impl ObservationGuard {
    /// A guard for robot `robot`, which perceives as `config` says.
    pub fn new(robot: RobotId, config: RobotConfig) -> ObservationGuard {
        ObservationGuard {
            robot,
            config,
            last_step: None,
        }
    }

    /// The last step accepted.
    pub fn last_step(&self) -> Option<u64> {
        self.last_step
    }

    /// The observation `detections` make once [`sanitize`]d and
    /// [`perceived`](Detections::perceive), with the repairs made; or why they cannot be used.
    pub fn admit(
        &mut self,
        mut detections: Detections,
    ) -> Result<(Observation, Vec<Repair>), Rejected> {
        if detections.robot != self.robot {
            return Err(Rejected::WrongRobot {
                expected: self.robot,
                found: detections.robot,
            });
        }
        if let Some(last) = self.last_step.filter(|&last| detections.step <= last) {
            return Err(Rejected::StepNotIncreasing {
                last,
                step: detections.step,
            });
        }
        if !(detections.pose.x.is_finite() && detections.pose.y.is_finite()) {
            return Err(Rejected::NonFinitePose);
        }
        self.last_step = Some(detections.step);
        let mut repairs = sanitize(&mut detections);
        let (observation, more) = detections.perceive(&self.config);
        repairs.extend(more);
        Ok((observation, repairs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observation::DetectedTarget;
    use crate::{Grid, SensedRobot};
    use nalgebra::Vector2;

    fn reading(robot: RobotId, step: u64) -> Detections {
        Detections {
            step,
            robot,
            pose: Vector2::new(50.0, 50.0),
            robots: Vec::new(),
            targets: Vec::new(),
        }
    }

    fn guard(robot: RobotId) -> ObservationGuard {
        ObservationGuard::new(robot, RobotConfig::paper(Grid::new(100, 100)))
    }

    #[test]
    fn defects_are_repaired() {
        let mut d = reading(2, 0);
        let robot = |id, x| SensedRobot {
            id,
            offset: Vector2::new(x, 0.0),
        };
        d.robots = vec![
            robot(1, f32::NAN),
            robot(2, 1.0),
            robot(3, 1.0),
            robot(3, 2.0),
        ];
        d.targets = vec![
            DetectedTarget {
                id: 0,
                offset: Vector2::new(0.0, f32::INFINITY),
            },
            DetectedTarget {
                id: 1,
                offset: Vector2::new(0.0, 1.0),
            },
        ];
        let (o, repairs) = guard(2).admit(d).unwrap();
        assert!(repairs.contains(&Repair::NonFiniteRobot { id: 1 }));
        assert!(repairs.contains(&Repair::DuplicateRobot { id: 2 }));
        assert!(repairs.contains(&Repair::DuplicateRobot { id: 3 }));
        assert!(repairs.contains(&Repair::NonFiniteTarget { id: 0 }));
        assert_eq!(o.robots.iter().map(|r| r.id).collect::<Vec<_>>(), vec![3]);
        assert_eq!(o.targets.len(), 1);
        assert_eq!(o.targets[0].primitives, PRIMITIVE_BITS);
    }

    #[test]
    fn guard_rejects_other_robots_old_steps_and_no_pose() {
        let mut g = guard(3);
        assert!(g.admit(reading(3, 0)).is_ok());
        assert!(g.admit(reading(3, 2)).is_ok());
        assert_eq!(
            g.admit(reading(3, 2)),
            Err(Rejected::StepNotIncreasing { last: 2, step: 2 })
        );
        assert_eq!(
            g.admit(reading(3, 1)),
            Err(Rejected::StepNotIncreasing { last: 2, step: 1 })
        );
        assert!(matches!(
            g.admit(reading(4, 9)),
            Err(Rejected::WrongRobot { .. })
        ));
        let mut lost = reading(3, 5);
        lost.pose.x = f32::NAN;
        assert_eq!(g.admit(lost), Err(Rejected::NonFinitePose));
        assert_eq!(g.last_step(), Some(2));
    }
}
