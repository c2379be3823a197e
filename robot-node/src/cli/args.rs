//! [`RobotArgs`] back to a command line: the launcher builds a robot's arguments as this
//! type and starts it with [`RobotArgs::to_args`], so a flag renamed here breaks this
//! crate's test, not a launched team.

use super::RobotArgs;
use clap::{Args, FromArgMatches};
use std::ffi::OsString;
use support::CommandLine;
use tracking::{PolicyKind, RobotId};
use wire::RunName;

impl RobotArgs {
    /// Robot `id` of `run` running `policy`, every other flag at its default.
    pub fn new(run: RunName, id: RobotId, policy: PolicyKind) -> RobotArgs {
        let required = ["robot-node", "--run=r", "--id=0", "--policy=random"];
        let mut args = parse(required.map(OsString::from)).expect("the required flags parse");
        (args.run, args.id, args.policy) = (run, id, policy);
        args
    }

    /// robot-node's command line for these arguments: it parses back to them.
    pub fn to_args(&self) -> Vec<OsString> {
        let mut line = CommandLine::default();
        line.flag("run", self.run.as_str());
        line.flag("id", self.id.to_string());
        line.flag("policy", self.policy.name());
        line.extend(self.robot.to_args());
        line.extend(self.safety.to_args());
        line.extend(self.ros2.to_args());
        line.optional("team", self.team.map(|n| n.to_string()));
        line.flag("hop-deadline-us", self.hop_deadline_us.to_string());
        line.optional("slow-us", self.slow_us.map(|us| us.to_string()));
        line.flag("seed", self.seed.to_string());
        line.optional(
            "clock-epoch-ms",
            self.clock.epoch_ms.map(|ms| ms.to_string()),
        );
        line.optional(
            "clock-period-ms",
            self.clock.period_ms.map(|ms| ms.to_string()),
        );
        line.flag("clock-skew", self.clock.skew.to_string());
        line.flag("startup-grace-ms", self.startup_grace_ms.to_string());
        line.flag("hosts", self.hosts.to_string());
        line.optional("weights", self.weights.as_ref());
        line.optional("team-key", self.team_key.as_ref());
        line.optional("replay", self.replay.as_ref());
        line.optional("record-sensors", self.record_sensors.as_ref());
        line.optional("decisions", self.decisions.as_ref());
        line.optional("zenoh-config", self.zenoh.config.as_ref());
        self.zenoh
            .listen
            .iter()
            .for_each(|e| line.flag("zenoh-listen", e));
        self.zenoh
            .connect
            .iter()
            .for_each(|e| line.flag("zenoh-connect", e));
        line.optional("link-loss", self.faults.link_loss.map(|p| p.to_string()));
        line.optional(
            "link-delay-ms",
            self.faults.link_delay_ms.map(|ms| ms.to_string()),
        );
        for p in &self.faults.partition {
            let spec = format!("{}:{}..{}", p.host, p.steps.start, p.steps.end);
            line.flag("partition", spec);
        }
        line.into_args()
    }

    /// These arguments with `extra` (a launch file's `args` of one robot) over them: a flag
    /// given in `extra` replaces its value here.
    pub fn overridden_by(&self, extra: &[String]) -> Result<RobotArgs, clap::Error> {
        let line = std::iter::once(OsString::from("robot-node"))
            .chain(self.to_args())
            .chain(extra.iter().map(OsString::from));
        parse(line)
    }
}

/// Parses a robot's command line (program name first); a later flag overrides an earlier.
fn parse(line: impl IntoIterator<Item = OsString>) -> Result<RobotArgs, clap::Error> {
    let command =
        RobotArgs::augment_args(clap::Command::new("robot-node")).args_override_self(true);
    RobotArgs::from_arg_matches(&command.try_get_matches_from(line)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net::faults::Partition;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: RobotArgs,
    }

    fn every_flag_set() -> RobotArgs {
        let mut x = RobotArgs::new(RunName::new("trip").unwrap(), 7, PolicyKind::Gnn);
        x.weights = Some("-odd name.bundle".into());
        x.team_key = Some("team.pub".into());
        x.robot.communication_range = 7.25;
        x.robot.area_width = 223;
        x.team = Some(12);
        x.hop_deadline_us = 80_000;
        x.slow_us = Some(500);
        x.seed = 9;
        x.replay = Some("logs/robot-7.jsonl".into());
        x.record_sensors = Some("out/robot-7.jsonl".into());
        x.clock.epoch_ms = Some(1_700_000_000_000);
        x.clock.period_ms = Some(250);
        x.clock.skew = 0.2;
        x.decisions = Some("d.jsonl".into());
        x.startup_grace_ms = 1234;
        x.hosts = 3;
        x.zenoh.listen = vec!["tcp/127.0.0.1:0".into()];
        x.zenoh.connect = vec!["tcp/127.0.0.1:7447".into(), "tcp/10.0.0.1:7447".into()];
        x.zenoh.config = Some("z.json5".into());
        x.ros2 = crate::ros2::Ros2Args::on(7, Some(40));
        x.ros2.ros_namespace = Some("/team/r7".into());
        x.faults.link_loss = Some(0.125);
        x.faults.link_delay_ms = Some(30);
        x.faults.partition = vec![Partition {
            host: 1,
            steps: 50..100,
        }];
        x
    }

    #[test]
    fn arguments_parse_back_to_themselves() {
        let x = every_flag_set();
        let line = std::iter::once(OsString::from("robot-node")).chain(x.to_args());
        assert_eq!(Cli::parse_from(line).args, x);
        // The run stands as an argument of its own: tests and scripts find a run's
        // processes by it in /proc/<pid>/cmdline.
        let args = x.to_args();
        assert!(args.windows(2).any(|w| w == ["--run", "trip"]), "{args:?}");
    }

    #[test]
    fn extra_flags_override_and_bad_ones_are_refused() {
        let x = every_flag_set();
        let over = x.overridden_by(&["--seed".into(), "4".into()]).unwrap();
        assert_eq!((over.seed, over.slow_us), (4, Some(500)));
        // Repeatable flags keep every value.
        assert_eq!(over.zenoh.connect, x.zenoh.connect);
        assert!(x.overridden_by(&["--no-such-flag".into()]).is_err());
    }
}
