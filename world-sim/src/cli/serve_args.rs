//! [`ServeArgs`] back to a command line: the launcher builds world-sim's arguments as this
//! type and starts it with [`ServeArgs::to_args`], so a flag renamed here breaks this
//! crate's test, not a launched team.

use crate::serve::ServeArgs;
use clap::{Args, FromArgMatches};
use std::ffi::OsString;
use support::CommandLine;
use wire::RunName;

impl ServeArgs {
    /// An episode of `steps` steps for `robots` robots of `run`, every other flag at its
    /// default.
    pub fn new(run: RunName, robots: u32, steps: u64) -> ServeArgs {
        let line = ["world-sim", "--run=r", "--robots=1", "--steps=1"].map(OsString::from);
        let command = ServeArgs::augment_args(clap::Command::new("world-sim"));
        let matches = command.try_get_matches_from(line);
        let mut args = matches
            .and_then(|m| ServeArgs::from_arg_matches(&m))
            .expect("the required flags parse");
        (args.run, args.robots, args.steps) = (run, robots, steps);
        args
    }

    /// `world-sim serve`'s command line for these arguments (after `serve`): it parses back
    /// to them.
    pub fn to_args(&self) -> Vec<OsString> {
        let mut line = CommandLine::default();
        line.flag("run", self.run.as_str());
        line.flag("robots", self.robots.to_string());
        line.flag("steps", self.steps.to_string());
        line.flag("scenario", &self.scenario);
        line.flag("seed", self.seed.to_string());
        line.flag("deadline-ms", self.deadline_ms.to_string());
        line.flag("period-ms", self.period_ms.to_string());
        line.optional("record", self.record.as_ref());
        line.optional("foxglove", self.foxglove.map(|a| a.to_string()));
        line.flag("wake-limit", self.wake_limit.to_string());
        line.flag("startup-timeout-ms", self.startup_timeout_ms.to_string());
        line.flag("hosts", self.hosts.to_string());
        self.zenoh
            .listen
            .iter()
            .for_each(|e| line.flag("zenoh-listen", e));
        self.zenoh
            .connect
            .iter()
            .for_each(|e| line.flag("zenoh-connect", e));
        line.optional("zenoh-config", self.zenoh.config.as_ref());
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
        args: ServeArgs,
    }

    #[test]
    fn arguments_parse_back_to_themselves() {
        let mut x = ServeArgs::new(RunName::new("trip").unwrap(), 12, 300);
        x.scenario = "scenarios/-odd.toml".into();
        x.seed = 5;
        x.deadline_ms = 250;
        x.period_ms = 40;
        x.record = Some("-record.jsonl".into());
        x.foxglove = Some("127.0.0.1:0".parse().unwrap());
        x.wake_limit = 2;
        x.startup_timeout_ms = 9000;
        x.hosts = 3;
        x.zenoh.listen = vec!["tcp/127.0.0.1:0".into()];
        x.zenoh.connect = vec!["tcp/127.0.0.1:7447".into()];
        x.zenoh.config = Some("z.json5".into());
        let line = std::iter::once(OsString::from("world-sim")).chain(x.to_args());
        let parsed = Cli::parse_from(line).args;
        // ServeArgs has no PartialEq: every field shows in its Debug form.
        assert_eq!(format!("{parsed:?}"), format!("{x:?}"));
    }
}
