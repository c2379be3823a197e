//! What one frame shows, computed from a record step with the domain's own code: the sweep
//! rectangles from `Geometry::sweep`, the covered targets from the coverage table, the links
//! from the communication graph.

use super::RenderError;
use crate::StepRecord;
use tracking::{Cell, Grid, Rect};

/// One step, ready to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub step: u64,
    pub grid: Grid,
    pub communication_range: f32,
    pub robots: Vec<Cell>,
    pub targets: Vec<Cell>,
    /// Whether target `i` is covered by the executed actions.
    pub covered: Vec<bool>,
    /// Robot `i`'s sweep under its executed primitive.
    pub sweeps: Vec<Rect>,
    /// Linked robot pairs `(i, j)`, `i < j`.
    pub links: Vec<(usize, usize)>,
    pub covered_count: usize,
    pub greedy_covered: usize,
    /// `covered / greedy_covered` over the episode's steps up to and including this one.
    pub episode_ratio: Option<f64>,
}

impl Scene {
    /// The scene of `record`; `episode` is `(covered, greedy_covered)` summed over the record's
    /// steps up to and including this one.
    pub fn of(record: &StepRecord, episode: (u64, u64)) -> Result<Scene, RenderError> {
        let step = record.step;
        let world = record.world.as_ref().ok_or(RenderError::NoWorld { step })?;
        let actions = record
            .primitives()
            .map_err(|message| RenderError::Inconsistent { step, message })?;
        if actions.len() != world.robots.len() {
            return Err(RenderError::Inconsistent {
                step,
                message: format!(
                    "{} actions for {} robots",
                    actions.len(),
                    world.robots.len()
                ),
            });
        }
        let geometry = world.geometry();
        let robots = world.robot_cells();
        let covered_set = world.coverage_table().covered(&actions);
        let covered: Vec<bool> = (0..world.targets.len() as u32)
            .map(|t| covered_set.contains(t))
            .collect();
        if covered_set.count() != record.covered {
            tracing::warn!(
                step,
                recorded = record.covered,
                recomputed = covered_set.count(),
                "the record's coverage differs from its world's"
            );
        }
        let graph = world.graph();
        let links = (0..robots.len())
            .flat_map(|i| {
                graph
                    .neighbours(i)
                    .iter()
                    .map(move |&j| (i, j as usize))
                    .filter(|&(i, j)| i < j)
            })
            .collect();
        Ok(Scene {
            step,
            grid: geometry.grid,
            communication_range: world.communication_range,
            sweeps: robots
                .iter()
                .zip(&actions)
                .map(|(&r, &a)| geometry.sweep(r, a))
                .collect(),
            targets: world.target_cells(),
            robots,
            covered,
            links,
            covered_count: record.covered,
            greedy_covered: record.greedy_covered,
            episode_ratio: (episode.1 > 0).then(|| episode.0 as f64 / episode.1 as f64),
        })
    }

    /// `covered / greedy_covered` of this step.
    pub fn step_ratio(&self) -> Option<f64> {
        (self.greedy_covered > 0).then(|| self.covered_count as f64 / self.greedy_covered as f64)
    }
}
