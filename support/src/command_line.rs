//! Writing a child process's command line from its parsed arguments, so that a launcher
//! passes what the child's own argument types hold (see `RobotArgs::to_args` in
//! robot-node and `ServeArgs::to_args` in world-sim).

use std::ffi::{OsStr, OsString};

/// A command line being written, flag by flag.
#[derive(Debug, Default)]
pub struct CommandLine(Vec<OsString>);

impl CommandLine {
    /// `--name value`, or `--name=value` when the value starts with `-` (which a parser
    /// would take for a flag). A value stands as an argument of its own where it can, so
    /// that a run's processes can be found by their run name in `/proc/<pid>/cmdline`.
    pub fn flag(&mut self, name: &str, value: impl AsRef<OsStr>) {
        let value = value.as_ref();
        if value.as_encoded_bytes().starts_with(b"-") {
            let mut arg = OsString::from(format!("--{name}="));
            arg.push(value);
            self.0.push(arg);
        } else {
            self.0
                .extend([OsString::from(format!("--{name}")), value.to_owned()]);
        }
    }

    /// `--name value` if there is a value.
    pub fn optional(&mut self, name: &str, value: Option<impl AsRef<OsStr>>) {
        if let Some(value) = value {
            self.flag(name, value);
        }
    }

    /// Arguments written already, as they are.
    pub fn extend(&mut self, args: impl IntoIterator<Item = impl Into<OsString>>) {
        self.0.extend(args.into_iter().map(Into::into));
    }

    /// The arguments, in the order written.
    pub fn into_args(self) -> Vec<OsString> {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_value_stands_apart_unless_it_looks_like_a_flag() {
        let mut line = CommandLine::default();
        line.flag("run", "demo");
        line.flag("weights", "-odd.bundle");
        line.optional("seed", None::<&str>);
        line.optional("steps", Some("9"));
        line.extend(["--x", "1"]);
        let args = line.into_args();
        assert_eq!(
            args,
            [
                "--run",
                "demo",
                "--weights=-odd.bundle",
                "--steps",
                "9",
                "--x",
                "1"
            ]
        );
    }
}
