//! The safety layer's flags: which rules a robot applies and their parameters. The defaults
//! are the paper scenario's ([`SafetyConfig::PAPER`], every rule on); the launcher passes a
//! scenario's `[safety]` table.

use crate::safety::{DEFAULT_DECISION_DEADLINE, SafetyStage};
use support::CommandLine;
use tracking::safety::NoFlyZone;
use tracking::{RobotConfig, Rules, SafetyConfig};

#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct SafetyArgs {
    /// The safety rules to apply: on (all), off (none), or a comma-separated list of
    /// geofence, separation, stale, lost-links, deadline (see docs/safety.md).
    #[arg(long, value_name = "RULES", default_value_t = Rules::ALL)]
    pub safety: Rules,
    /// Cells the geofence keeps from the area's edge.
    #[arg(long, value_name = "CELLS", default_value_t = SafetyConfig::PAPER.geofence_margin)]
    pub geofence_margin: u32,
    /// A polygon inside the area that no move may enter: its corners `x,y` in cells, in
    /// order, separated by colons (e.g. 40,40:60,40:60,60); once per zone.
    #[arg(long = "no-fly", value_name = "CORNERS")]
    pub no_fly: Vec<NoFlyZone>,
    /// No two robots closer than this many cells during their moves.
    #[arg(long, value_name = "CELLS", default_value_t = SafetyConfig::PAPER.min_separation)]
    pub min_separation: u32,
    /// A reading acquired more than this many steps before its step is stale: hover.
    #[arg(long, value_name = "STEPS", default_value_t = SafetyConfig::PAPER.stale_steps)]
    pub stale_steps: u64,
    /// Steps with neighbours in range and none heard, after which the robot decides alone.
    #[arg(long, value_name = "STEPS", default_value_t = SafetyConfig::PAPER.lost_link_steps, value_parser = clap::value_parser!(u32).range(1..))]
    pub lost_link_steps: u32,
    /// A decision later than this after its reading is not flown: hover.
    #[arg(long, value_name = "MS", default_value_t = DEFAULT_DECISION_DEADLINE.as_millis() as u64)]
    pub decision_deadline_ms: u64,
}

impl SafetyArgs {
    /// The flags the team shares: what one robot may not set apart from the others.
    pub const FLAGS: [&'static str; 6] = [
        "--safety",
        "--geofence-margin",
        "--no-fly",
        "--min-separation",
        "--stale-steps",
        "--lost-link-steps",
    ];

    /// The parameters the flags give.
    pub fn config(&self) -> SafetyConfig {
        SafetyConfig {
            geofence_margin: self.geofence_margin,
            no_fly: self.no_fly.clone(),
            min_separation: self.min_separation,
            stale_steps: self.stale_steps,
            lost_link_steps: self.lost_link_steps,
        }
    }

    /// The flags of `rules` with `config`'s parameters, at the default deadline.
    pub fn of(rules: Rules, config: &SafetyConfig) -> SafetyArgs {
        SafetyArgs {
            safety: rules,
            geofence_margin: config.geofence_margin,
            no_fly: config.no_fly.clone(),
            min_separation: config.min_separation,
            stale_steps: config.stale_steps,
            lost_link_steps: config.lost_link_steps,
            decision_deadline_ms: DEFAULT_DECISION_DEADLINE.as_millis() as u64,
        }
    }

    /// The stage these flags describe, for a robot configured as `robot`.
    pub fn stage(&self, robot: RobotConfig) -> SafetyStage {
        SafetyStage::new(
            self.safety,
            self.config(),
            robot,
            std::time::Duration::from_millis(self.decision_deadline_ms),
        )
    }

    /// The command line of these flags.
    pub fn to_args(&self) -> Vec<std::ffi::OsString> {
        let mut line = CommandLine::default();
        line.flag("safety", self.safety.to_string());
        line.flag("geofence-margin", self.geofence_margin.to_string());
        for zone in &self.no_fly {
            line.flag("no-fly", zone.to_string());
        }
        line.flag("min-separation", self.min_separation.to_string());
        line.flag("stale-steps", self.stale_steps.to_string());
        line.flag("lost-link-steps", self.lost_link_steps.to_string());
        line.flag(
            "decision-deadline-ms",
            self.decision_deadline_ms.to_string(),
        );
        line.into_args()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        safety: SafetyArgs,
    }

    #[test]
    fn the_flags_of_a_config_parse_back_to_it() {
        let config = SafetyConfig {
            no_fly: vec![
                "40,40:60,40:60,60".parse().unwrap(),
                "0,0:5,0:5,5:0,5".parse().unwrap(),
            ],
            min_separation: 3,
            ..SafetyConfig::PAPER
        };
        let args = SafetyArgs::of(Rules::ALL, &config);
        let line = std::iter::once("robot".into()).chain(args.to_args());
        let back = Cli::try_parse_from(line).unwrap().safety;
        assert_eq!(back, args);
        assert_eq!(back.config(), config);
        let bad = Cli::try_parse_from(["robot", "--no-fly", "1,1:2,2"]);
        assert!(bad.is_err());
    }
}
