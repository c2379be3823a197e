//! What each child process is told, in the child's own argument types: world-sim's
//! [`ServeArgs`] and each robot's [`RobotArgs`], which the children turn into their command
//! lines ([`ServeArgs::to_args`], [`RobotArgs::to_args`]). A flag renamed in a child then
//! breaks that child's round-trip test, not a launched team.

use super::ClockedSensors;
use super::sensor_logs::log_path;
use super::{ConfigError, TeamConfig};
use robot_node::cli::{RobotArgs, RobotConfigArgs, SafetyArgs};
use std::path::Path;
use wire::zenoh::ZenohEndpoints;
use world_sim::serve::ServeArgs;

/// A zenoh endpoint on loopback whose port the OS picks.
pub const LOOPBACK_ANY_PORT: &str = "tcp/127.0.0.1:0";

impl TeamConfig {
    /// world-sim's arguments for this team, writing its record to `record`.
    pub fn simulator_args(&self, record: &Path) -> ServeArgs {
        let mut args = ServeArgs::new(self.run.clone(), self.robots, self.steps);
        args.scenario = self.scenario.clone();
        args.seed = self.seed.unwrap_or(args.seed);
        args.deadline_ms = self.deadline_ms.unwrap_or(args.deadline_ms);
        args.period_ms = self.period_ms.unwrap_or(args.period_ms);
        args.wake_limit = self.wake_limit.unwrap_or(args.wake_limit);
        args.record = Some(record.to_owned());
        args.foxglove = self.foxglove;
        if let Some(zenoh) = self.network() {
            (args.hosts, args.zenoh) = (self.hosts, zenoh);
        }
        args
    }

    /// Robot `id`'s arguments, its launch-file `args` over them; those were checked with the
    /// plan ([`TeamConfig::check`]).
    pub fn robot_args(&self, id: u32) -> Result<RobotArgs, ConfigError> {
        let args = self.robot_args_before_overrides(id);
        match self.overrides.get(&id).map(|o| &o.args) {
            Some(extra) if !extra.is_empty() => {
                args.overridden_by(extra)
                    .map_err(|e| ConfigError::RobotArgs {
                        id,
                        problem: first_line(&e.to_string()),
                    })
            }
            _ => Ok(args),
        }
    }

    /// Robot `id`'s arguments from the team's settings and its own policy, weights and hop
    /// deadline.
    fn robot_args_before_overrides(&self, id: u32) -> RobotArgs {
        let mut args = RobotArgs::new(self.run.clone(), id, self.policy_of(id));
        // A team without world-sim has no start-up barrier: its robots link to the whole
        // team before the first slot, as do served robots with `--link-all`. Otherwise a
        // served robot links to the robots it senses, as it senses them: start-up stays
        // linear in N.
        if self.replay.is_some() || self.link_all {
            args.team = Some(self.robots);
        }
        args.robot = RobotConfigArgs::of(&self.robot_config);
        args.safety = SafetyArgs::of(self.safety_rules, &self.safety);
        // A decision is due when the step that asked for it ends: world-sim's deadline, or
        // on the team clock a slot's length from the reading (a ROS 2 reading may come late
        // in its slot: its decision may then end in the next one, which the recorder and
        // the flight stack still take).
        let step_ms = match &self.replay {
            Some(_) => self.period_ms,
            None => self.deadline_ms,
        };
        args.safety.decision_deadline_ms = step_ms.unwrap_or(args.safety.decision_deadline_ms);
        args.weights = self.weights_of(id).cloned();
        args.team_key = self.team_key.clone();
        let own_hop = self.overrides.get(&id).and_then(|o| o.hop_deadline_us);
        args.hop_deadline_us = own_hop
            .or(self.hop_deadline_us)
            .unwrap_or(args.hop_deadline_us);
        if let Some(zenoh) = self.network() {
            (args.hosts, args.zenoh) = (self.hosts, zenoh);
        }
        // The faults are drawn from the run's seed.
        args.faults = self.faults.clone();
        if let (false, Some(seed)) = (self.faults.faults().is_none(), self.seed) {
            args.seed = seed;
        }
        args.record_sensors = self.record_sensors.as_ref().map(|dir| log_path(dir, id));
        if let Some(replay) = &self.replay {
            match &replay.sensors {
                ClockedSensors::Logs(logs) => args.replay = Some(log_path(&logs.dir, id)),
                ClockedSensors::Ros2 { router, domain } => {
                    args.ros2 = robot_node::ros2::Ros2Args::on(*domain, Some(self.steps));
                    args.zenoh.connect = vec![router.clone()];
                }
            }
            args.clock = replay.clock.clone();
        }
        args
    }

    /// Checks every robot's launch-file `args` against the robot's own parser.
    pub(super) fn check_robot_args(&self) -> Result<(), ConfigError> {
        self.overrides
            .keys()
            .try_for_each(|&id| self.robot_args(id).map(drop))
    }

    /// The zenoh network of a team spread over simulated hosts: every process joins the
    /// launcher's router, and listens on a loopback port of its own so that the processes
    /// of different hosts link directly once the router has introduced them.
    pub(crate) fn network(&self) -> Option<ZenohEndpoints> {
        let router = self.zenoh_router.as_ref().filter(|_| self.hosts > 1)?;
        Some(ZenohEndpoints {
            listen: vec![LOOPBACK_ANY_PORT.to_owned()],
            connect: vec![router.clone()],
            config: None,
        })
    }
}

/// A clap error's first line, without its `error: ` prefix.
fn first_line(message: &str) -> String {
    let line = message.lines().next().unwrap_or(message);
    line.strip_prefix("error: ").unwrap_or(line).to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inputs::team;
    use crate::plan::RobotSettings;
    use tracking::PolicyKind;

    #[test]
    fn simulator_gets_the_team() {
        let c = team(&["--run", "r", "--robots", "4", "--steps", "9", "--seed", "3"]);
        let args = c.simulator_args(Path::new("/tmp/rec.jsonl"));
        assert_eq!(args.run.as_str(), "r");
        assert_eq!((args.robots, args.steps, args.seed), (4, 9, 3));
        assert_eq!(args.scenario, "paper");
        assert_eq!(args.record.as_deref(), Some(Path::new("/tmp/rec.jsonl")));
        assert_eq!((args.hosts, args.zenoh.connect.len()), (1, 0));
    }

    #[test]
    fn link_all_links_every_teammate_before_step_0() {
        assert_eq!(team(&["--run", "r"]).robot_args(2).unwrap().team, None);
        let all = team(&["--run", "r", "--robots", "6", "--link-all"]);
        assert_eq!(all.robot_args(2).unwrap().team, Some(6));
    }

    #[test]
    fn robot_gets_its_policy_and_range() {
        let c = team(&["--run", "r", "--policy", "decent", "--deadline-ms", "5"]);
        let args = c.robot_args(2).unwrap();
        assert_eq!((args.id, args.policy), (2, PolicyKind::Decent));
        assert_eq!(args.robot.config(), c.robot_config);
        assert_eq!(
            args.hop_deadline_us,
            robot_node::cli::DEFAULT_HOP_DEADLINE_US
        );
        assert_eq!((args.weights, args.seed, args.replay), (None, 0, None));
    }

    #[test]
    fn robot_overrides_apply() {
        let mut c = team(&[
            "--run",
            "r",
            "--weights",
            "team.bin",
            "--hop-deadline-us",
            "80",
        ]);
        let own = RobotSettings {
            policy: Some(PolicyKind::Random),
            weights: Some("own.bin".into()),
            hop_deadline_us: None,
            args: vec!["--slow-us".into(), "500".into()],
        };
        c.overrides.insert(1, own);
        let own = c.robot_args(1).unwrap();
        assert_eq!(own.policy, PolicyKind::Random);
        assert_eq!(own.weights.as_deref(), Some(Path::new("own.bin")));
        assert_eq!((own.hop_deadline_us, own.slow_us), (80, Some(500)));
        let other = c.robot_args(0).unwrap();
        assert_eq!(other.policy, PolicyKind::Gnn);
        assert_eq!(other.weights.as_deref(), Some(Path::new("team.bin")));
        assert_eq!((other.hop_deadline_us, other.slow_us), (80, None));
    }

    #[test]
    fn a_robot_flag_the_robot_does_not_have_is_refused_with_the_plan() {
        let mut c = team(&["--run", "r", "--robots", "3"]);
        let bad = RobotSettings {
            args: vec!["--delay-us".into(), "500".into()],
            ..RobotSettings::default()
        };
        c.overrides.insert(2, bad);
        let e = c.check_robot_args().unwrap_err().to_string();
        assert!(e.starts_with("robot 2's args in the launch file: "), "{e}");
        assert!(e.contains("--delay-us"), "{e}");
    }

    #[test]
    fn faults_come_with_the_runs_seed() {
        let mut c = team(&["--run", "r", "--robots", "4", "--seed", "8"]);
        assert_eq!(c.robot_args(0).unwrap().seed, 0);
        c.faults.link_delay_ms = Some(20);
        let args = c.robot_args(0).unwrap();
        assert_eq!((args.seed, args.faults.link_delay_ms), (8, Some(20)));
    }
}
