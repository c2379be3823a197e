//! What the safety layer is judged by: the world's truth over a step's moves, as no robot
//! can see it (the smallest distance between two robots while they fly, the pairs that come
//! closer than the minimum separation, the robots whose move left the geofence). Moves are
//! flown together, each straight at constant speed (`tracking::safety::separation::Path`).

use crate::world::World;
use tracking::Primitive;
use tracking::safety::keeps_to_geofence;
use tracking::safety::separation::Path;

/// The world's safety truth after one step's moves.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SafetyTruth {
    /// The smallest distance between two robots during the moves, in cells (`None`: fewer
    /// than two).
    pub closest_robots: Option<f32>,
    /// Pairs of robots that came closer than the minimum separation.
    pub too_close: u32,
    /// Robots whose move left the geofence.
    pub outside: u32,
}

impl World {
    /// The truth after the robots fly `actions` from where they are now.
    pub fn safety_truth(&self, actions: &[Primitive]) -> SafetyTruth {
        let geometry = &self.robot.geometry;
        let outside = self
            .robots
            .iter()
            .zip(actions)
            .filter(|&(&at, &p)| !keeps_to_geofence(geometry, &self.safety, at, p))
            .count() as u32;
        let paths: Vec<Path> = self
            .robots
            .iter()
            .zip(actions)
            .map(|(&from, &p)| Path {
                from,
                to: geometry.destination(from, p),
            })
            .collect();
        let (closest, too_close) = closest_and_too_close(&paths, self.safety.min_separation);
        SafetyTruth {
            closest_robots: closest.map(|d| d as f32),
            too_close,
            outside,
        }
    }
}

/// The smallest distance between two of `paths` flown together, and how many pairs come
/// closer than `min_separation`: every pair's answer, without looking at every pair. Two
/// paths are at least as far apart as the gap between their x extents, so a sweep over
/// the paths by their leftmost x stops at the first one too far right to beat the closest
/// pair so far or to come within the separation (a team spread over its area meets O(N)
/// pairs a step instead of N²/2).
fn closest_and_too_close(paths: &[Path], min_separation: u32) -> (Option<f64>, u32) {
    // Each path with its x extent, `(left, right, path)`.
    let mut order: Vec<(i32, i32, Path)> = paths
        .iter()
        .map(|p| (p.from.x.min(p.to.x), p.from.x.max(p.to.x), *p))
        .collect();
    order.sort_unstable_by_key(|&(left, ..)| left);
    let mut closest: Option<f64> = None;
    let mut too_close = 0;
    for (i, &(_, right, a)) in order.iter().enumerate() {
        for &(left, _, b) in &order[i + 1..] {
            let gap = f64::from(left - right);
            let reach = closest.map_or(f64::INFINITY, |c| c.max(f64::from(min_separation)));
            if gap > reach {
                break;
            }
            let d = a.closest(b);
            closest = Some(closest.map_or(d, |c| c.min(d)));
            too_close += u32::from(!a.clear_of(b, min_separation));
        }
    }
    (closest, too_close)
}

#[cfg(test)]
mod tests {
    use super::closest_and_too_close;
    use crate::scenario::Scenario;
    use crate::world::World;
    use tracking::safety::separation::Path;
    use tracking::{Cell, Geometry, Grid, Primitive};

    #[test]
    fn truth_counts_close_pairs_and_moves_out_of_the_fence() {
        let scenario = Scenario::resolve("paper").unwrap();
        let geometry = Geometry {
            grid: Grid::new(100, 100),
            ..scenario.robot_config(20).geometry
        };
        let robots = vec![Cell::new(10, 10), Cell::new(30, 10), Cell::new(95, 50)];
        let world = World::from_positions(&scenario, geometry, robots, Vec::new());
        // Robot 0 flies right onto robot 1's cell, robot 1 stays, and robot 2 flies out of
        // the area's right edge.
        let actions = [Primitive::Right, Primitive::Stay, Primitive::Right];
        let truth = world.safety_truth(&actions);
        assert_eq!(truth.too_close, 1);
        assert_eq!(truth.closest_robots, Some(0.0));
        assert_eq!(truth.outside, 1);
        let apart = world.safety_truth(&[Primitive::Stay; 3]);
        assert_eq!((apart.too_close, apart.outside), (0, 0));
        assert_eq!(apart.closest_robots, Some(20.0));
        // Paths that cross mid-step count, their ends 14 cells apart.
        let crossing = vec![Cell::new(30, 50), Cell::new(40, 40)];
        let world = World::from_positions(&scenario, geometry, crossing, Vec::new());
        let truth = world.safety_truth(&[Primitive::Right, Primitive::Down]);
        assert_eq!((truth.too_close, truth.closest_robots), (1, Some(0.0)));
    }

    #[test]
    fn the_sweep_gives_what_every_pair_gives() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for trial in 0..300 {
            let n = rng.random_range(0..40);
            let side = rng.random_range(5..200);
            let paths: Vec<Path> = (0..n)
                .map(|_| {
                    let from = Cell::new(rng.random_range(0..side), rng.random_range(0..side));
                    let (dx, dy) =
                        [(0, 0), (20, 0), (-20, 0), (0, 20), (0, -20)][rng.random_range(0..5)];
                    Path {
                        from,
                        to: Cell::new(from.x + dx, from.y + dy),
                    }
                })
                .collect();
            let separation = rng.random_range(0..6);
            let mut closest: Option<f64> = None;
            let mut too_close = 0;
            for (i, a) in paths.iter().enumerate() {
                for &b in &paths[i + 1..] {
                    let d = a.closest(b);
                    closest = Some(closest.map_or(d, |c| c.min(d)));
                    too_close += u32::from(!a.clear_of(b, separation));
                }
            }
            assert_eq!(
                closest_and_too_close(&paths, separation),
                (closest, too_close),
                "trial {trial}"
            );
        }
    }
}
