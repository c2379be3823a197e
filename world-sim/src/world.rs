//! The world's truth: where robots and targets are, how instances are drawn, and how a step
//! moves everything.
//!
//! Instance generation follows the paper's code: each cell independently holds a target
//! with probability `density` (drawn by geometric skips, so the cost is per target, not per
//! cell), robots take uniform random cells, targets under a robot are removed, and with
//! `require_link` a draw whose communication graph has no edge is redrawn. Unlike the
//! paper's code, where two robots may share a cell, a robot's cell is redrawn while it lies
//! closer than the scenario's minimum separation to an earlier robot's: the safety layer
//! keeps robots apart from a start that is.

use crate::scenario::{Scenario, TargetMotion};
use episode::WorldSnapshot;
use rand::{Rng, RngExt};
use tracking::coverage::TargetIndex;
use tracking::graph::CommGraph;
use tracking::{Cell, CoverageTable, Geometry, Primitive, RobotConfig, SafetyConfig};

/// Draws give up after this many graphs without an edge (`require_link`), or this many
/// cells too close to the robots placed before.
const MAX_REDRAWS: usize = 10_000;

/// One state of the world: the scenario's robots on a concrete map, robots and targets.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    /// What every robot is configured with: the map's geometry and the ranges.
    pub robot: RobotConfig,
    /// The safety layer's parameters, against which the world measures its truth
    /// ([`World::safety_truth`]).
    pub safety: SafetyConfig,
    pub target_motion: TargetMotion,
    /// Largest target move per step along each axis, in cells.
    pub target_speed: u32,
    pub robots: Vec<Cell>,
    /// Target `i` has id `i` for the whole episode.
    pub targets: Vec<Cell>,
}

impl World {
    /// A random instance of `scenario` with `robots` robots.
    ///
    /// # Panics
    /// If `require_link` is set and `MAX_REDRAWS` draws in a row have no edge (a map far too
    /// big for its communication range), or a robot finds no cell apart from the others in
    /// as many draws (a map too small for its team); check with [`World::try_generate`].
    pub fn generate(scenario: &Scenario, robots: usize, rng: &mut impl Rng) -> World {
        World::try_generate(scenario, robots, rng)
            .expect("a linked instance with its robots apart within the redraw limit")
    }

    /// A random instance, or `None` if `require_link` or the separation cannot be met within
    /// the redraw limit.
    pub fn try_generate(scenario: &Scenario, robots: usize, rng: &mut impl Rng) -> Option<World> {
        let robot = scenario.robot_config(robots);
        let grid = robot.geometry.grid;
        let range = robot.communication_range;
        let min2 = i64::from(scenario.safety.min_separation).pow(2);
        let mut positions: Vec<Cell> = Vec::with_capacity(robots);
        let mut drawn = 0;
        loop {
            positions.clear();
            for _ in 0..robots {
                let cell = (0..MAX_REDRAWS)
                    .map(|_| Cell {
                        x: rng.random_range(0..grid.width) as i32,
                        y: rng.random_range(0..grid.height) as i32,
                    })
                    .find(|c| {
                        positions.iter().all(|p| p.distance_squared(*c) >= min2)
                            && !scenario.safety.no_fly.iter().any(|zone| zone.contains(*c))
                    })?;
                positions.push(cell);
            }
            if !scenario.robots.require_link || robots < 2 || has_edge(&positions, range) {
                break;
            }
            drawn += 1;
            if drawn == MAX_REDRAWS {
                return None;
            }
        }
        let mut targets = Vec::new();
        bernoulli_cells(grid.area(), scenario.targets.density, rng, |cell| {
            let c = Cell {
                x: (cell % u64::from(grid.width)) as i32,
                y: (cell / u64::from(grid.width)) as i32,
            };
            if !positions.contains(&c) {
                targets.push(c);
            }
        });
        Some(World {
            robot,
            safety: scenario.safety.clone(),
            target_motion: scenario.targets.motion,
            target_speed: scenario.targets.speed,
            robots: positions,
            targets,
        })
    }

    /// A world from explicit positions on `geometry`'s map.
    pub fn from_positions(
        scenario: &Scenario,
        geometry: Geometry,
        robots: Vec<Cell>,
        targets: Vec<Cell>,
    ) -> World {
        World {
            robot: scenario.robot_config_on(geometry),
            safety: scenario.safety.clone(),
            target_motion: scenario.targets.motion,
            target_speed: scenario.targets.speed,
            robots,
            targets,
        }
    }

    /// The world as a record keeps it: the map and ranges, robots' and targets' cells.
    pub fn snapshot(&self) -> WorldSnapshot {
        WorldSnapshot::new(&self.robot, &self.robots, &self.targets)
    }

    /// Spatial index of the targets, for coverage queries.
    pub fn target_index(&self) -> TargetIndex {
        TargetIndex::new(&self.targets, self.robot.geometry.grid.height)
    }

    /// Every robot's five coverage sets.
    pub fn coverage_table(&self) -> CoverageTable {
        CoverageTable::build(
            &self.robot.geometry,
            &self.robots,
            &self.target_index(),
            self.targets.len(),
        )
    }

    /// The communication graph.
    pub fn graph(&self) -> CommGraph {
        CommGraph::new(&self.robots, self.robot.communication_range)
    }

    /// Moves robot `i` by `actions[i]` and every target by the scenario's motion.
    pub fn advance(&mut self, actions: &[Primitive], rng: &mut impl Rng) {
        for (robot, &action) in self.robots.iter_mut().zip(actions) {
            *robot = self.robot.geometry.destination(*robot, action);
        }
        if self.target_motion == TargetMotion::RandomWalk && self.target_speed > 0 {
            let s = self.target_speed as i32;
            for target in &mut self.targets {
                let moved = Cell {
                    x: target.x + rng.random_range(-s..=s),
                    y: target.y + rng.random_range(-s..=s),
                };
                *target = self.robot.geometry.grid.clip(moved);
            }
        }
    }
}

fn has_edge(positions: &[Cell], range: f32) -> bool {
    positions.iter().enumerate().any(|(i, &p)| {
        positions[i + 1..]
            .iter()
            .any(|&q| tracking::graph::in_range((q.x - p.x) as f32, (q.y - p.y) as f32, range))
    })
}

/// Calls `chosen` with each index in `0..cells` that an independent coin of probability `p`
/// selects, in ascending order, skipping ahead by geometric gaps.
fn bernoulli_cells(cells: u64, p: f64, rng: &mut impl Rng, mut chosen: impl FnMut(u64)) {
    if p <= 0.0 {
        return;
    }
    if p >= 1.0 {
        (0..cells).for_each(chosen);
        return;
    }
    let log_q = (1.0 - p).ln();
    let mut next: u64 = 0;
    loop {
        // P(gap = k) = (1 - p)^k p: the number of failures before the next success.
        let u: f64 = 1.0 - rng.random::<f64>(); // in (0, 1]
        let gap = (u.ln() / log_q).floor();
        if gap.is_nan() || gap >= (cells - next) as f64 {
            return;
        }
        next += gap as u64;
        chosen(next);
        next += 1;
        if next >= cells {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn generation_is_reproducible_from_the_seed() {
        let s = Scenario::resolve("paper").unwrap();
        let a = World::generate(&s, 20, &mut ChaCha8Rng::seed_from_u64(7));
        let b = World::generate(&s, 20, &mut ChaCha8Rng::seed_from_u64(7));
        let c = World::generate(&s, 20, &mut ChaCha8Rng::seed_from_u64(8));
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn target_density_matches_the_scenario() {
        let s = Scenario::resolve("paper").unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let (mut targets, mut cells) = (0usize, 0u64);
        for _ in 0..200 {
            let w = World::generate(&s, 20, &mut rng);
            targets += w.targets.len();
            cells += w.robot.geometry.grid.area();
            assert!(w.targets.iter().all(|&t| w.robot.geometry.grid.contains(t)));
            assert!(w.targets.iter().all(|t| !w.robots.contains(t)));
        }
        let density = targets as f64 / cells as f64;
        assert!((density - 2.0 / 99.0).abs() < 0.0005, "density {density}");
    }

    #[test]
    fn linked_instances_have_an_edge() {
        let s = Scenario::resolve("paper").unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..100 {
            let w = World::generate(&s, 4, &mut rng);
            assert!(w.graph().edge_count() > 0);
        }
    }

    #[test]
    fn robots_move_with_clipping_and_targets_stay_on_the_map() {
        let s = Scenario::resolve("paper").unwrap();
        let mut w = World::generate(&s, 4, &mut ChaCha8Rng::seed_from_u64(5));
        w.robots = vec![
            Cell::new(3, 3),
            Cell::new(40, 40),
            Cell::new(10, 30),
            Cell::new(20, 20),
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for _ in 0..50 {
            w.advance(
                &[
                    Primitive::Left,
                    Primitive::Down,
                    Primitive::Up,
                    Primitive::Stay,
                ],
                &mut rng,
            );
        }
        assert_eq!(
            w.robots,
            vec![
                Cell::new(0, 3),
                Cell::new(40, 43),
                Cell::new(10, 0),
                Cell::new(20, 20)
            ]
        );
        assert!(w.targets.iter().all(|&t| w.robot.geometry.grid.contains(t)));
    }
}
