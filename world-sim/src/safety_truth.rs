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
        let mut closest: Option<f64> = None;
        let mut too_close = 0;
        for (i, a) in paths.iter().enumerate() {
            for &b in &paths[i + 1..] {
                let d = a.closest(b);
                closest = Some(closest.map_or(d, |c| c.min(d)));
                too_close += u32::from(!a.clear_of(b, self.safety.min_separation));
            }
        }
        SafetyTruth {
            closest_robots: closest.map(|d| d as f32),
            too_close,
            outside,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::scenario::Scenario;
    use crate::world::World;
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
}
