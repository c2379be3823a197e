//! The observation model: what each robot's sensors report of the world.
//!
//! Each robot is told its own cell (its pose); the range sensor returns every other robot
//! within `r_s` (co-located ones included), with its id and relative position, and the
//! proximity sensor those further out within `r_p`, for the safety layer; the camera,
//! every target that at least one primitive would sweep, with its id and relative position.
//! Which primitive covers which target is the robot's to compute
//! ([`tracking::Detections::perceive`]), as a robot with real sensors does.

use crate::world::World;
use nalgebra::Vector2;
use tracking::{CoverageTable, DetectedTarget, Detections, Observation, RobotId, SensedRobot};

impl World {
    /// Robot `robot`'s detections at `step`, given the world's coverage table.
    pub fn detect(&self, table: &CoverageTable, robot: usize, step: u64) -> Detections {
        let me = self.robots[robot];
        // The range sensor reports r_s for the policy; the proximity sensor the robots
        // beyond it that the safety layer must keep clear of.
        let range = self.robot.sensing_range.max(self.robot.proximity_range);
        let r2 = f64::from(range) * f64::from(range);
        let offset = |x: i32, y: i32| Vector2::new((x - me.x) as f32, (y - me.y) as f32);
        let robots = self
            .robots
            .iter()
            .enumerate()
            .filter(|&(j, &q)| j != robot && (me.distance_squared(q) as f64) <= r2)
            .map(|(j, &q)| SensedRobot {
                id: j as RobotId,
                offset: offset(q.x, q.y),
            })
            .collect();
        // The camera reaches the union of the five sweeps; every set is sorted by id.
        let mut ids: Vec<u32> = tracking::Primitive::ALL
            .iter()
            .flat_map(|&p| table.set(robot, p).members().iter().copied())
            .collect();
        ids.sort_unstable();
        ids.dedup();
        let targets = ids
            .into_iter()
            .map(|t| {
                let cell = self.targets[t as usize];
                DetectedTarget {
                    id: t,
                    offset: offset(cell.x, cell.y),
                }
            })
            .collect();
        Detections {
            step,
            robot: robot as RobotId,
            pose: Vector2::new(me.x as f32, me.y as f32),
            robots,
            targets,
        }
    }

    /// Every robot's detections at `step`.
    pub fn detections(&self, step: u64) -> Vec<Detections> {
        let table = self.coverage_table();
        (0..self.robots.len())
            .map(|r| self.detect(&table, r, step))
            .collect()
    }

    /// Every robot's observation at `step`: its detections as the robot perceives them.
    pub fn observations(&self, step: u64) -> Vec<Observation> {
        self.detections(step)
            .iter()
            .map(|d| d.perceive(&self.robot).0)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use crate::scenario::Scenario;
    use crate::world::World;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use tracking::{CoverageTable, Primitive};

    #[test]
    fn perceived_sets_equal_the_worlds_coverage_sets() {
        let s = Scenario::resolve("paper").unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..20 {
            let w = World::generate(&s, 20, &mut rng);
            let table = w.coverage_table();
            let observations = w.observations(0);
            let observed = CoverageTable::from_sets(observations.iter().map(|o| o.coverage_sets()));
            for (r, o) in observations.iter().enumerate() {
                // The robot's masks name exactly the world's sets, target by target.
                for p in Primitive::ALL {
                    let ids: Vec<u32> = o
                        .targets
                        .iter()
                        .filter(|t| t.covered_by(p))
                        .map(|t| t.id)
                        .collect();
                    assert_eq!(table.set(r, p).members(), &ids[..], "robot {r} {p}");
                }
            }
            // Same objective on every joint choice tried.
            for k in 0..5 {
                let actions: Vec<_> = (0..20).map(|r| Primitive::ALL[(r + k) % 5]).collect();
                assert_eq!(table.objective(&actions), observed.objective(&actions));
            }
        }
    }

    #[test]
    fn the_policy_sees_robots_within_sensing_range_and_safety_those_within_proximity() {
        let s = Scenario::resolve("paper").unwrap();
        let mut w = World::generate(&s, 4, &mut ChaCha8Rng::seed_from_u64(2));
        w.robots = vec![
            tracking::Cell::new(10, 10),
            tracking::Cell::new(22, 26),
            tracking::Cell::new(22, 27),
            tracking::Cell::new(10, 53),
        ];
        let o = w.detections(3);
        assert_eq!(o[0].step, 3);
        // (12, 16) is exactly r_s = 20 away; (12, 17) is not, but within r_p = 42; (0, 43)
        // is beyond both.
        assert_eq!(o[0].robots.iter().map(|r| r.id).collect::<Vec<_>>(), [1, 2]);
        assert_eq!(o[0].robots[0].offset.x, 12.0);
        let (obs, repairs) = o[0].perceive(&w.robot);
        assert!(repairs.is_empty(), "{repairs:?}");
        assert_eq!(obs.robots.iter().map(|r| r.id).collect::<Vec<_>>(), [1]);
        assert_eq!(obs.far.iter().map(|r| r.id).collect::<Vec<_>>(), [2]);
        assert_eq!(o[1].robots.len(), 3);
    }
}
