//! Instance files: one world state as plain JSON, so anyone can check a result by hand.
//!
//! `{"scenario": "paper", "width": W, "height": H, "robots": [[x, y], ...],
//! "targets": [[x, y], ...]}`, with `x` the column and `y` the row. Target `i` has id `i`.

use crate::scenario::{Scenario, ScenarioError};
use crate::world::World;
use serde::{Deserialize, Serialize};
use std::path::Path;
use tracking::{Cell, Grid};

/// The contents of an instance file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Instance {
    /// A preset name or a scenario file path: where ranges and camera geometry come from.
    pub scenario: String,
    pub width: u32,
    pub height: u32,
    pub robots: Vec<[i32; 2]>,
    pub targets: Vec<[i32; 2]>,
}

/// An instance file that could not be read, parsed or trusted.
#[derive(Debug, thiserror::Error)]
pub enum InstanceError {
    #[error("cannot read instance file {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("cannot write instance file {path}: {source}")]
    Write {
        path: String,
        source: std::io::Error,
    },
    #[error("instance file {path}: {message}")]
    Parse { path: String, message: String },
    #[error("instance file {path}: {problem}")]
    Invalid { path: String, problem: String },
    #[error("instance file {path}: {source}")]
    Scenario { path: String, source: ScenarioError },
}

impl Instance {
    /// The instance file of `world`, drawn from the scenario named `scenario`.
    pub fn from_world(scenario: &str, world: &World) -> Instance {
        let grid = world.robot.geometry.grid;
        Instance {
            scenario: scenario.to_owned(),
            width: grid.width,
            height: grid.height,
            robots: world.robots.iter().map(|c| [c.x, c.y]).collect(),
            targets: world.targets.iter().map(|c| [c.x, c.y]).collect(),
        }
    }

    /// Reads and validates an instance file, and resolves its scenario.
    pub fn load(path: &Path) -> Result<(Instance, Scenario), InstanceError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| InstanceError::Read {
            path: shown.clone(),
            source,
        })?;
        let instance = Instance::parse(&text, &shown)?;
        let scenario =
            Scenario::resolve(&instance.scenario).map_err(|source| InstanceError::Scenario {
                path: shown.clone(),
                source,
            })?;
        Ok((instance, scenario))
    }

    /// Parses and validates instance JSON; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Instance, InstanceError> {
        let instance: Instance = serde_json::from_str(text).map_err(|e| InstanceError::Parse {
            path: origin.to_owned(),
            message: e.to_string(),
        })?;
        instance.validate(origin)?;
        Ok(instance)
    }

    fn validate(&self, origin: &str) -> Result<(), InstanceError> {
        let invalid = |problem: String| InstanceError::Invalid {
            path: origin.to_owned(),
            problem,
        };
        if self.width == 0 || self.height == 0 {
            return Err(invalid(format!(
                "the map must be at least 1 x 1, got {} x {}",
                self.width, self.height
            )));
        }
        if self.robots.is_empty() {
            return Err(invalid(
                "`robots` is empty: an instance needs at least one robot".into(),
            ));
        }
        let grid = Grid::new(self.width, self.height);
        for (key, cells) in [("robots", &self.robots), ("targets", &self.targets)] {
            if let Some((i, c)) = cells
                .iter()
                .enumerate()
                .find(|(_, c)| !grid.contains(Cell::new(c[0], c[1])))
            {
                return Err(invalid(format!(
                    "{key}[{i}] = [{}, {}] is outside the {} x {} map (x in 0..{}, y in 0..{})",
                    c[0], c[1], self.width, self.height, self.width, self.height
                )));
            }
        }
        Ok(())
    }

    /// The world this instance describes under `scenario`.
    pub fn world(&self, scenario: &Scenario) -> World {
        let grid = Grid::new(self.width, self.height);
        let cells = |v: &[[i32; 2]]| v.iter().map(|c| Cell::new(c[0], c[1])).collect();
        World::from_positions(
            scenario,
            scenario.geometry_on(grid),
            cells(&self.robots),
            cells(&self.targets),
        )
    }

    /// Writes the instance as JSON, through a temporary file so a failure leaves any
    /// existing file intact.
    pub fn save(&self, path: &Path) -> Result<(), InstanceError> {
        let shown = path.display().to_string();
        let text = serde_json::to_string(self).expect("an instance serializes");
        support::write_atomically(path, text.as_bytes()).map_err(|e| InstanceError::Write {
            path: shown,
            source: e.into(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"{"scenario": "paper", "width": 44, "height": 44,
        "robots": [[1, 2], [43, 43]], "targets": [[0, 0], [10, 12]]}"#;

    #[test]
    fn parses_a_good_file() {
        let i = Instance::parse(GOOD, "a.json").unwrap();
        assert_eq!(i.robots, vec![[1, 2], [43, 43]]);
        let w = i.world(&Scenario::resolve("paper").unwrap());
        assert_eq!(w.robots[1], Cell::new(43, 43));
        assert_eq!(Instance::from_world("paper", &w), i);
    }

    #[test]
    fn robot_outside_the_map_is_named() {
        let text = GOOD.replace("[43, 43]", "[44, 3]");
        let err = Instance::parse(&text, "a.json").unwrap_err().to_string();
        assert!(err.contains("a.json") && err.contains("robots[1]"), "{err}");
    }

    #[test]
    fn wrong_field_types_are_reported_with_a_location() {
        let text = GOOD.replace("\"width\": 44", "\"width\": \"wide\"");
        let err = Instance::parse(&text, "a.json").unwrap_err().to_string();
        assert!(err.contains("a.json") && err.contains("line"), "{err}");
    }
}
