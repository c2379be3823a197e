//! A robot's [`RobotConfig`] on its command line: parsed here, and formatted here for the
//! launcher that starts robots, so both directions are one code.

use tracking::{Geometry, Grid, RobotConfig};

/// The flags of a [`RobotConfig`]; the defaults are [`RobotConfig::PAPER`]. The launcher
/// always passes the scenario's values.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct RobotConfigArgs {
    /// Robots within this distance are neighbours (the paper's r_c).
    #[arg(long, default_value_t = RobotConfig::PAPER.communication_range, value_parser = positive)]
    pub communication_range: f32,
    /// How far the robot-detecting sensor reaches (r_s).
    #[arg(long, default_value_t = RobotConfig::PAPER.sensing_range, value_parser = positive)]
    pub sensing_range: f32,
    /// How far the robot knows other robots' positions for the safety layer (r_p).
    #[arg(long, default_value_t = RobotConfig::PAPER.proximity_range, value_parser = positive)]
    pub proximity_range: f32,
    /// Cells a moving primitive flies (d_m).
    #[arg(long, default_value_t = RobotConfig::PAPER.geometry.move_length)]
    pub move_length: u32,
    /// Cells the camera sees on each side of the flown segment.
    #[arg(long, default_value_t = RobotConfig::PAPER.geometry.half_width)]
    pub half_width: u32,
    /// The area's width in cells.
    #[arg(long, default_value_t = RobotConfig::PAPER.geometry.grid.width, value_parser = clap::value_parser!(u32).range(1..))]
    pub area_width: u32,
    /// The area's height in cells.
    #[arg(long, default_value_t = RobotConfig::PAPER.geometry.grid.height, value_parser = clap::value_parser!(u32).range(1..))]
    pub area_height: u32,
}

fn positive(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(v) => Err(format!("must be a positive number, got {v}")),
        Err(e) => Err(e.to_string()),
    }
}

impl RobotConfigArgs {
    pub fn config(&self) -> RobotConfig {
        RobotConfig {
            geometry: Geometry {
                grid: Grid::new(self.area_width, self.area_height),
                move_length: self.move_length,
                half_width: self.half_width,
            },
            sensing_range: self.sensing_range,
            communication_range: self.communication_range,
            proximity_range: self.proximity_range,
        }
    }

    /// The flags these arguments own, which nothing else may pass to a robot.
    pub const FLAGS: [&'static str; 7] = [
        "--communication-range",
        "--sensing-range",
        "--proximity-range",
        "--move-length",
        "--half-width",
        "--area-width",
        "--area-height",
    ];

    /// The flags that give a robot `config`.
    pub fn of(config: &RobotConfig) -> RobotConfigArgs {
        let g = &config.geometry;
        RobotConfigArgs {
            communication_range: config.communication_range,
            sensing_range: config.sensing_range,
            proximity_range: config.proximity_range,
            move_length: g.move_length,
            half_width: g.half_width,
            area_width: g.grid.width,
            area_height: g.grid.height,
        }
    }

    /// The command line of these flags, in the order of [`RobotConfigArgs::FLAGS`].
    pub fn to_args(&self) -> Vec<String> {
        let values = [
            self.communication_range.to_string(),
            self.sensing_range.to_string(),
            self.proximity_range.to_string(),
            self.move_length.to_string(),
            self.half_width.to_string(),
            self.area_width.to_string(),
            self.area_height.to_string(),
        ];
        Self::FLAGS
            .into_iter()
            .zip(values)
            .flat_map(|(flag, value)| [flag.to_owned(), value])
            .collect()
    }

    /// The command-line arguments that give a robot `config`.
    pub fn args_of(config: &RobotConfig) -> Vec<String> {
        RobotConfigArgs::of(config).to_args()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        robot: RobotConfigArgs,
    }

    #[test]
    fn a_config_survives_its_own_arguments() {
        let config = RobotConfig {
            sensing_range: 25.5,
            communication_range: 7.25,
            proximity_range: 48.5,
            ..RobotConfig::paper(Grid::new(223, 150))
        };
        let args = RobotConfigArgs::args_of(&config);
        let parsed = Cli::parse_from(std::iter::once("robot".to_owned()).chain(args));
        assert_eq!(parsed.robot.config(), config);
    }

    #[test]
    fn ranges_must_be_positive() {
        assert!(Cli::try_parse_from(["robot", "--communication-range", "0"]).is_err());
        assert!(Cli::try_parse_from(["robot", "--sensing-range", "NaN"]).is_err());
        let defaults = Cli::parse_from(["robot"]).robot.config();
        assert_eq!(defaults, RobotConfig::PAPER);
    }
}
