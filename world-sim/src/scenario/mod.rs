//! Scenarios: the geometry, density, ranges and motion of a tracking problem, as data.
//!
//! A scenario is a TOML file; the presets in `world-sim/scenarios/` are compiled in and
//! selected by name (`paper`, `paper-text`), any other path is read from disk. Unknown keys
//! and out-of-range values are errors naming the file and the key.

use serde::{Deserialize, Serialize};
use std::path::Path;
use tracking::{Geometry, Grid, RobotConfig, SafetyConfig};

/// The shipped presets: `(name, TOML text)`.
pub const PRESETS: [(&str, &str); 2] = [
    ("paper", include_str!("../../scenarios/paper.toml")),
    (
        "paper-text",
        include_str!("../../scenarios/paper-text.toml"),
    ),
];

/// A tracking problem, without a team size: the map grows with the team.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub map: MapRule,
    pub targets: TargetSpec,
    pub robots: RobotSpec,
    /// The safety layer's parameters (absent: the paper's, `tracking::SafetyConfig::PAPER`).
    #[serde(default)]
    pub safety: SafetyConfig,
}

/// How the map's size follows from the number of robots.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "rule", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MapRule {
    /// A square of side `floor(sqrt(area_per_robot * N))`: constant density as N grows.
    AreaPerRobot { area_per_robot: f64 },
    /// A fixed `width` x `height` map for any N.
    Fixed { width: u32, height: u32 },
}

/// Where targets are and how they move.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Probability that a cell holds a target.
    pub density: f64,
    pub motion: TargetMotion,
    /// Largest move per step along each axis, in cells.
    #[serde(default)]
    pub speed: u32,
}

/// How targets move between the steps of an episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TargetMotion {
    /// Targets never move.
    Static,
    /// Each step, each axis moves by a uniform integer in `-speed..=speed`, clipped.
    RandomWalk,
}

/// The robots' motion, camera and radios.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Cells flown by a moving primitive (`d_m`).
    pub move_length: u32,
    /// Cells the camera sees on each side of the flown segment.
    pub half_width: u32,
    /// Range of the robot-detecting sensor (`r_s`).
    pub sensing_range: f32,
    /// Range of the radio (`r_c`).
    pub communication_range: f32,
    /// How far a robot knows other robots' positions for the safety layer (`r_p`; absent:
    /// two moves and the minimum separation, every robot that could meet it, and at least
    /// `r_s`).
    #[serde(default)]
    pub proximity_range: Option<f32>,
    /// Redraw instances whose communication graph has no edge (as the paper's code does).
    #[serde(default)]
    pub require_link: bool,
}

/// A robot's average detections in a scenario ([`Scenario::expected_detections`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExpectedDetections {
    pub robots: f64,
    pub targets: f64,
}

/// A scenario that could not be read or is not valid.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("unknown scenario `{0}`: not a preset ({presets}) nor an existing .toml file", presets = preset_names())]
    Unknown(String),
    #[error("cannot read scenario file {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("scenario file {path}: {message}")]
    Parse { path: String, message: String },
    #[error("scenario file {path}: key `{key}` {problem}")]
    Invalid {
        path: String,
        key: &'static str,
        problem: String,
    },
}

fn preset_names() -> String {
    PRESETS.map(|(n, _)| n).join(", ")
}

impl Scenario {
    /// A preset by name, or a scenario file by path.
    pub fn resolve(name_or_path: &str) -> Result<Scenario, ScenarioError> {
        if let Some((name, text)) = PRESETS.iter().find(|(n, _)| *n == name_or_path) {
            return Scenario::parse(text, &format!("<preset {name}>"));
        }
        let path = Path::new(name_or_path);
        if path.extension().is_some_and(|e| e == "toml") || path.exists() {
            return Scenario::load(path);
        }
        Err(ScenarioError::Unknown(name_or_path.to_owned()))
    }

    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            path: shown.clone(),
            source,
        })?;
        Scenario::parse(&text, &shown)
    }

    /// Parses and validates scenario TOML; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        if text.lines().any(|l| l.trim() == "[features]") {
            return Err(ScenarioError::Invalid {
                path: origin.to_owned(),
                key: "features",
                problem: "is no longer read: how many robots and targets the features keep is \
                          defined by the bundle's feature set"
                    .to_owned(),
            });
        }
        let scenario: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            path: origin.to_owned(),
            message: e.to_string().trim_end().replace('\n', " "),
        })?;
        scenario.validate(origin)?;
        Ok(scenario)
    }

    fn validate(&self, origin: &str) -> Result<(), ScenarioError> {
        let invalid = |key: &'static str, problem: String| ScenarioError::Invalid {
            path: origin.to_owned(),
            key,
            problem,
        };
        self.validate_map().map_err(|(k, p)| invalid(k, p))?;
        self.validate_targets().map_err(|(k, p)| invalid(k, p))?;
        self.validate_robots().map_err(|(k, p)| invalid(k, p))?;
        self.validate_safety().map_err(|(k, p)| invalid(k, p))
    }

    /// The key and the problem of an invalid `[safety]`: the separation rule holds only if
    /// a robot knows every robot that could meet it this step.
    fn validate_safety(&self) -> Result<(), (&'static str, String)> {
        let s = &self.safety;
        if s.lost_link_steps == 0 {
            return Err((
                "safety.lost_link_steps",
                "must be at least 1, got 0".to_owned(),
            ));
        }
        let r = &self.robots;
        let meeting = 2.0 * r.move_length as f32 + s.min_separation as f32;
        match r.proximity_range {
            Some(p) if s.min_separation > 0 && p < meeting => Err((
                "robots.proximity_range",
                format!(
                    "must be at least two moves and the minimum separation ({meeting}) for the \
                     separation rule to hold, got {p} (safety.min_separation = 0 turns the rule off)"
                ),
            )),
            _ => Ok(()),
        }
    }

    /// The key and the problem of an invalid `[map]`.
    fn validate_map(&self) -> Result<(), (&'static str, String)> {
        match self.map {
            MapRule::AreaPerRobot { area_per_robot } => {
                if !(area_per_robot.is_finite() && area_per_robot >= 1.0) {
                    return Err((
                        "map.area_per_robot",
                        format!("must be a number >= 1, got {area_per_robot}"),
                    ));
                }
            }
            MapRule::Fixed { width, height } => {
                if !(1..=65_536).contains(&width) {
                    return Err(("map.width", format!("must be in 1..=65536, got {width}")));
                }
                if !(1..=65_536).contains(&height) {
                    return Err(("map.height", format!("must be in 1..=65536, got {height}")));
                }
            }
        }
        Ok(())
    }

    /// The key and the problem of an invalid `[targets]`.
    fn validate_targets(&self) -> Result<(), (&'static str, String)> {
        let density = self.targets.density;
        if !(density.is_finite() && (0.0..=1.0).contains(&density)) {
            return Err((
                "targets.density",
                format!("must be in [0, 1], got {density}"),
            ));
        }
        if self.targets.speed > 1000 {
            return Err((
                "targets.speed",
                format!(
                    "must be at most 1000 cells per step, got {}",
                    self.targets.speed
                ),
            ));
        }
        Ok(())
    }

    /// The key and the problem of an invalid `[robots]`.
    fn validate_robots(&self) -> Result<(), (&'static str, String)> {
        let r = &self.robots;
        if !(1..=10_000).contains(&r.move_length) {
            return Err((
                "robots.move_length",
                format!("must be in 1..=10000, got {}", r.move_length),
            ));
        }
        if r.half_width > 10_000 {
            return Err((
                "robots.half_width",
                format!("must be at most 10000, got {}", r.half_width),
            ));
        }
        for (key, value) in [
            ("robots.sensing_range", r.sensing_range),
            ("robots.communication_range", r.communication_range),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err((key, format!("must be a positive number, got {value}")));
            }
        }
        if r.communication_range > r.sensing_range {
            return Err((
                "robots.communication_range",
                format!(
                    "must not exceed robots.sensing_range ({}): a robot must sense every robot it talks to, got {}",
                    r.sensing_range, r.communication_range
                ),
            ));
        }
        if let Some(p) = r.proximity_range
            && !(p.is_finite() && p >= r.sensing_range)
        {
            return Err((
                "robots.proximity_range",
                format!(
                    "must be a number of at least robots.sensing_range ({}), got {p}",
                    r.sensing_range
                ),
            ));
        }
        Ok(())
    }

    /// The map for a team of `robots`.
    pub fn grid(&self, robots: usize) -> Grid {
        match self.map {
            MapRule::AreaPerRobot { area_per_robot } => {
                let side = ((area_per_robot * robots as f64).sqrt().floor() as u32).max(1);
                Grid::new(side, side)
            }
            MapRule::Fixed { width, height } => Grid::new(width, height),
        }
    }

    /// Motion and camera geometry on the map for a team of `robots`.
    pub fn geometry(&self, robots: usize) -> Geometry {
        self.geometry_on(self.grid(robots))
    }

    /// What each robot of a team of `robots` is configured with.
    pub fn robot_config(&self, robots: usize) -> RobotConfig {
        self.robot_config_on(self.geometry(robots))
    }

    /// The scenario's robots with `geometry` (a map of another size, say).
    pub fn robot_config_on(&self, geometry: Geometry) -> RobotConfig {
        RobotConfig {
            geometry,
            sensing_range: self.robots.sensing_range,
            communication_range: self.robots.communication_range,
            proximity_range: self.robots.proximity_range.unwrap_or_else(|| {
                let meeting = tracking::safety::separation::meeting_range(
                    &geometry,
                    self.safety.min_separation,
                );
                meeting.max(self.robots.sensing_range)
            }),
        }
    }

    /// What a robot of a team of `robots` detects on average, robots placed uniformly: the
    /// teammates within `r_s` (or the proximity range `r_p`, if further) and the targets within the union of its five sweeps (a plus
    /// of arms `d_m + h` long, `2h + 1` wide). A team that clusters detects more; the
    /// wire's capacities are checked against a margin over this (`serve`).
    pub fn expected_detections(&self, robots: usize) -> ExpectedDetections {
        let grid = self.grid(robots);
        let area = f64::from(grid.width) * f64::from(grid.height);
        let (d, h) = (
            f64::from(self.robots.move_length),
            f64::from(self.robots.half_width),
        );
        let plus = 2.0 * (2.0 * h + 1.0) * (2.0 * (d + h) + 1.0) - (2.0 * h + 1.0).powi(2);
        let r_s = f64::from(
            self.robot_config(robots)
                .proximity_range
                .max(self.robots.sensing_range),
        );
        ExpectedDetections {
            robots: robots.saturating_sub(1) as f64 / area * std::f64::consts::PI * r_s * r_s,
            targets: self.targets.density * plus.min(area),
        }
    }

    /// Motion and camera geometry on a given map.
    pub fn geometry_on(&self, grid: Grid) -> Geometry {
        Geometry {
            grid,
            move_length: self.robots.move_length,
            half_width: self.robots.half_width,
        }
    }
}

#[cfg(test)]
mod tests;
