//! What a robot knows of itself and of the area it works in: one type, read from the
//! scenario, used by the robot's neighbour set, its features and its view of coverage.

use crate::{Geometry, Grid};

/// A robot's ranges, motion and camera, and the area's bounds.
///
/// world-sim derives it from the scenario ([`crate::Geometry`] of the map for the team
/// size, the `[robots]` ranges); a robot process receives it on its command line; a bundle's
/// features must have been built for the same values (checked before a robot starts).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotConfig {
    /// The area, the distance a move flies (`d_m`) and the camera's half width.
    pub geometry: Geometry,
    /// `r_s`: how far the robot-detecting sensor reaches.
    pub sensing_range: f32,
    /// `r_c`: how far the radio reaches; the robots within it are the neighbours.
    pub communication_range: f32,
    /// How far the robot knows other robots' positions for the safety layer (`r_p`, at
    /// least `r_s`): a proximity sensor, or the positions robots broadcast. The robots
    /// beyond `r_s` are kept apart from the policy's input ([`crate::Observation::far`]).
    pub proximity_range: f32,
}

impl RobotConfig {
    /// The paper's robots (`d_m = 20`, half width 6, `r_s = 20`, `r_c = 10`, `r_p = 42`) on the map of a
    /// team of 20 (100 x 100 cells): the one place these values are written.
    pub const PAPER: RobotConfig = RobotConfig {
        geometry: Geometry {
            grid: Grid::new(100, 100),
            move_length: 20,
            half_width: 6,
        },
        sensing_range: 20.0,
        communication_range: 10.0,
        // Two moves and the minimum separation: every robot that could meet this one.
        proximity_range: 42.0,
    };

    /// The paper's robots over `area`.
    pub fn paper(area: Grid) -> RobotConfig {
        RobotConfig {
            geometry: Geometry {
                grid: area,
                ..RobotConfig::PAPER.geometry
            },
            ..RobotConfig::PAPER
        }
    }
}
