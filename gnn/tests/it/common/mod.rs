//! A tiny world generator for the tests: random robots and targets on a grid, and each
//! robot's observation built with the tracking crate's geometry, as the simulator reports it.

#![allow(dead_code)]

use nalgebra::Vector2;
use rand::{Rng, RngExt};
use tracking::graph::{CommGraph, in_range};
use tracking::{Cell, Geometry, Grid, Observation, Primitive, SensedRobot, SensedTarget};

pub const SENSING_RANGE: f32 = 20.0;
pub const COMMUNICATION_RANGE: f32 = 10.0;

pub struct Instance {
    pub robots: Vec<Cell>,
    pub observations: Vec<Observation>,
    pub graph: CommGraph,
}

/// `n` robots on a `side x side` map with target density `density`.
pub fn instance(rng: &mut impl Rng, n: usize, side: u32, density: f64) -> Instance {
    let geometry = Geometry {
        grid: Grid::new(side, side),
        move_length: 20,
        half_width: 6,
    };
    let s = side as i32;
    let robots: Vec<Cell> = (0..n)
        .map(|_| Cell::new(rng.random_range(0..s), rng.random_range(0..s)))
        .collect();
    let mut targets = Vec::new();
    for y in 0..s {
        for x in 0..s {
            let cell = Cell::new(x, y);
            if rng.random_bool(density) && !robots.contains(&cell) {
                targets.push(cell);
            }
        }
    }
    let observations = robots
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let sensed = robots
                .iter()
                .enumerate()
                .filter(|&(j, q)| {
                    j != i && q.distance_squared(p) as f32 <= SENSING_RANGE * SENSING_RANGE
                })
                .map(|(j, q)| SensedRobot {
                    id: j as u32,
                    offset: Vector2::new((q.x - p.x) as f32, (q.y - p.y) as f32),
                })
                .collect();
            let rects = Primitive::ALL.map(|prim| geometry.sweep(p, prim));
            let seen = targets
                .iter()
                .enumerate()
                .filter_map(|(t, &c)| {
                    let bits = rects
                        .iter()
                        .enumerate()
                        .filter(|(_, r)| r.contains(c))
                        .fold(0u8, |b, (k, _)| b | 1 << k);
                    (bits != 0).then(|| SensedTarget {
                        id: t as u32,
                        offset: Vector2::new((c.x - p.x) as f32, (c.y - p.y) as f32),
                        primitives: bits,
                    })
                })
                .collect();
            Observation {
                step: 0,
                robot: i as u32,
                pose: tracking::Cell::default(),
                far: Vec::new(),
                robots: sensed,
                targets: seen,
            }
        })
        .collect();
    let graph = CommGraph::new(&robots, COMMUNICATION_RANGE);
    Instance {
        robots,
        observations,
        graph,
    }
}

/// Each robot's degree as it counts it from its own observation.
pub fn observed_degrees(instance: &Instance) -> Vec<u32> {
    instance
        .observations
        .iter()
        .map(|o| {
            o.robots
                .iter()
                .filter(|r| in_range(r.offset.x, r.offset.y, COMMUNICATION_RANGE))
                .count() as u32
        })
        .collect()
}
