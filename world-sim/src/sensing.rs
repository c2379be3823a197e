//! The observation model: what each robot's range sensor and camera report of the world.
//!
//! The range sensor returns every other robot within `r_s` (co-located ones included), with
//! its id and relative position; the camera, every target that at least one primitive would
//! sweep, with its id, relative position and the mask of primitives that cover it.

use crate::world::World;
use nalgebra::Vector2;
use tracking::{CoverageTable, Observation, Primitive, RobotId, SensedRobot, SensedTarget};

impl World {
    /// Robot `robot`'s observation at `step`, given the world's coverage table.
    pub fn observe(&self, table: &CoverageTable, robot: usize, step: u64) -> Observation {
        let me = self.robots[robot];
        let r2 = f64::from(self.sensing_range) * f64::from(self.sensing_range);
        let robots = self
            .robots
            .iter()
            .enumerate()
            .filter(|&(j, &q)| j != robot && (me.distance_squared(q) as f64) <= r2)
            .map(|(j, &q)| SensedRobot {
                id: j as RobotId,
                offset: Vector2::new((q.x - me.x) as f32, (q.y - me.y) as f32),
            })
            .collect();
        // Every set is sorted by id; merge the five into one list with a mask per target.
        let mut targets: Vec<SensedTarget> = Vec::new();
        for p in Primitive::ALL {
            for &t in table.set(robot, p).members() {
                let bit = 1u8 << p.index();
                match targets.binary_search_by_key(&t, |s| s.id) {
                    Ok(i) => targets[i].primitives |= bit,
                    Err(i) => {
                        let cell = self.targets[t as usize];
                        targets.insert(
                            i,
                            SensedTarget {
                                id: t,
                                offset: Vector2::new(
                                    (cell.x - me.x) as f32,
                                    (cell.y - me.y) as f32,
                                ),
                                primitives: bit,
                            },
                        );
                    }
                }
            }
        }
        Observation {
            step,
            robot: robot as RobotId,
            robots,
            targets,
        }
    }

    /// Every robot's observation at `step`.
    pub fn observations(&self, step: u64) -> Vec<Observation> {
        let table = self.coverage_table();
        (0..self.robots.len())
            .map(|r| self.observe(&table, r, step))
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
    fn observed_sets_equal_the_worlds_coverage_sets() {
        let s = Scenario::resolve("paper").unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..20 {
            let w = World::generate(&s, 20, &mut rng);
            let table = w.coverage_table();
            let observed =
                CoverageTable::from_sets(w.observations(0).iter().map(|o| o.coverage_sets()));
            for r in 0..20 {
                for p in Primitive::ALL {
                    assert_eq!(table.set(r, p).len(), observed.set(r, p).len());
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
    fn range_sensor_sees_robots_within_sensing_range_only() {
        let s = Scenario::resolve("paper").unwrap();
        let mut w = World::generate(&s, 3, &mut ChaCha8Rng::seed_from_u64(2));
        w.robots = vec![
            tracking::Cell::new(10, 10),
            tracking::Cell::new(22, 26),
            tracking::Cell::new(22, 27),
        ];
        let o = w.observations(3);
        // (12, 16) is exactly 20 away; (12, 17) is not.
        assert_eq!(o[0].robots.len(), 1);
        assert_eq!(o[0].robots[0].id, 1);
        assert_eq!(o[0].robots[0].offset.x, 12.0);
        assert_eq!(o[0].step, 3);
        assert_eq!(o[1].robots.len(), 2);
    }
}
