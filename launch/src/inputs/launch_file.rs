//! The TOML launch file: a team described once, so that a run can be repeated exactly.
//!
//! Every key is optional (the defaults are the shipped run) and unknown keys are errors, so
//! that a typo never silently falls back to a default. Errors name the file, the line and
//! the key. Relative paths in the file are relative to the file, not to the caller's
//! working directory, so a launch file can ship next to its weights.

use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;
use tracking::PolicyKind;
use wire::RunName;

/// A launch file as written; [`crate::inputs`] merges it with the flags into the plan.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaunchFile {
    pub robots: Option<Spanned<usize>>,
    pub hosts: Option<Spanned<u32>>,
    pub steps: Option<Spanned<u64>>,
    pub policy: Option<PolicyKind>,
    pub weights: Option<PathBuf>,
    pub team_key: Option<PathBuf>,
    pub scenario: Option<String>,
    /// Checked as it is read, so that a bad name is an error at its line.
    #[serde(default, deserialize_with = "run_name")]
    pub run: Option<RunName>,
    pub seed: Option<u64>,
    pub deadline_ms: Option<u64>,
    pub period_ms: Option<u64>,
    pub hop_deadline_us: Option<u64>,
    /// world-sim wakes the robots group by group (`--wake-limit`).
    pub wake_limit: Option<u32>,
    /// What the run measures (`--measure`: team or latency).
    pub measure: Option<crate::plan::Measure>,
    /// The safety rules every robot applies (`--safety`).
    pub safety: Option<tracking::Rules>,
    pub report: Option<PathBuf>,
    pub record: Option<PathBuf>,
    /// Every robot writes its sensor log in this directory.
    pub record_sensors: Option<PathBuf>,
    /// The team replays the sensor logs of this directory, with no world-sim.
    pub replay_sensors: Option<PathBuf>,
    /// The team is driven over ROS 2 (`--ros2`), in this domain, through this router.
    pub ros2: Option<bool>,
    pub ros_domain: Option<u32>,
    pub ros_router: Option<String>,
    /// Restart a robot process that dies while the simulator still runs.
    pub respawn: Option<bool>,
    /// Bound on restarts per robot, so a robot that dies on start cannot loop forever.
    pub max_respawns: Option<u32>,
    /// How often every process's memory is sampled, in milliseconds (0: off).
    pub memory_sample_ms: Option<u64>,
    /// Every robot links to every teammate before step 0 (`--link-all`).
    pub link_all: Option<bool>,
    /// Serve the team live to Foxglove on this address (`--foxglove`).
    pub foxglove: Option<std::net::SocketAddr>,
    /// Faults between hosts: a loss probability, a delay, partitions `HOST:FROM..TO`.
    pub link_loss: Option<f64>,
    pub link_delay_ms: Option<u64>,
    #[serde(default)]
    pub partition: Vec<String>,
    /// Per-robot overrides, `[[robot]]` tables.
    #[serde(default)]
    pub robot: Vec<RobotOverride>,
}

/// What one robot does differently from the rest of the team.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotOverride {
    pub id: Spanned<u32>,
    pub policy: Option<PolicyKind>,
    pub weights: Option<PathBuf>,
    pub hop_deadline_us: Option<u64>,
    /// Extra arguments for this robot's process, e.g. a fault-injection flag.
    #[serde(default)]
    pub args: Vec<String>,
}

/// A launch file that could not be used; always names the file, and the line and key
/// where the problem is.
#[derive(Debug, thiserror::Error)]
pub enum LaunchFileError {
    #[error("cannot read launch file {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("launch file {path}:{line}:{column}: {key}{message}", key = key_prefix(.key))]
    Invalid {
        path: String,
        line: usize,
        column: usize,
        key: Option<String>,
        message: String,
    },
}

fn key_prefix(key: &Option<String>) -> String {
    key.as_ref()
        .map(|k| format!("key `{k}`: "))
        .unwrap_or_default()
}

impl LaunchFile {
    /// Reads, parses and checks a launch file; relative paths become relative to its folder.
    pub fn load(path: &Path) -> Result<LaunchFile, LaunchFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| LaunchFileError::Read {
            path: path.display().to_string(),
            source,
        })?;
        let mut file = LaunchFile::parse(&text, &path.display().to_string())?;
        file.rebase(path.parent().unwrap_or(Path::new(".")));
        Ok(file)
    }

    /// Parses and checks launch-file TOML; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<LaunchFile, LaunchFileError> {
        let file: LaunchFile = toml::from_str(text).map_err(|e| {
            let start = e.span().map_or(0, |s| s.start);
            let message = e.message().trim_end().replace('\n', " ");
            let key = unknown_field(&message).or_else(|| key_at(text, start));
            invalid(text, origin, start, key, message)
        })?;
        file.check(text, origin)?;
        Ok(file)
    }

    /// Checks what the types alone cannot: counts, ids in range, no duplicate override.
    fn check(&self, text: &str, origin: &str) -> Result<(), LaunchFileError> {
        if let Some(robots) = &self.robots
            && *robots.get_ref() == 0
        {
            return Err(invalid(
                text,
                origin,
                robots.span().start,
                Some("robots".into()),
                "must be at least 1".into(),
            ));
        }
        if let Some(hosts) = &self.hosts
            && *hosts.get_ref() == 0
        {
            return Err(invalid(
                text,
                origin,
                hosts.span().start,
                Some("hosts".into()),
                "must be at least 1".into(),
            ));
        }
        if let Some(steps) = &self.steps
            && *steps.get_ref() == 0
        {
            return Err(invalid(
                text,
                origin,
                steps.span().start,
                Some("steps".into()),
                "must be at least 1".into(),
            ));
        }
        let robots = self.robots.as_ref().map(|r| *r.get_ref());
        for (i, over) in self.robot.iter().enumerate() {
            let id = *over.id.get_ref();
            let at = over.id.span().start;
            if let Some(n) = robots
                && id as usize >= n
            {
                return Err(invalid(
                    text,
                    origin,
                    at,
                    Some(format!("robot[{i}].id")),
                    format!("robot {id} does not exist in a team of {n} (ids are 0..{n})"),
                ));
            }
            if self.robot[..i].iter().any(|o| *o.id.get_ref() == id) {
                return Err(invalid(
                    text,
                    origin,
                    at,
                    Some(format!("robot[{i}].id")),
                    format!("robot {id} is overridden twice"),
                ));
            }
        }
        Ok(())
    }

    fn rebase(&mut self, dir: &Path) {
        let join = |p: &mut Option<PathBuf>| {
            if let Some(path) = p
                && path.is_relative()
            {
                *path = dir.join(&*path);
            }
        };
        join(&mut self.weights);
        join(&mut self.report);
        join(&mut self.record);
        join(&mut self.record_sensors);
        join(&mut self.replay_sensors);
        for over in &mut self.robot {
            join(&mut over.weights);
        }
    }
}

/// A run name, by the wire protocol's one rule (it prefixes iceoryx2 files and names the
/// lock file).
fn run_name<'de, D: serde::Deserializer<'de>>(from: D) -> Result<Option<RunName>, D::Error> {
    let name = String::deserialize(from)?;
    RunName::new(&name)
        .map(Some)
        .map_err(serde::de::Error::custom)
}

fn invalid(
    text: &str,
    origin: &str,
    offset: usize,
    key: Option<String>,
    message: String,
) -> LaunchFileError {
    let (line, column) = line_column(text, offset);
    LaunchFileError::Invalid {
        path: origin.to_owned(),
        line,
        column,
        key,
        message,
    }
}

/// 1-based line and column of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// The key named by serde's "unknown field `x`" message.
fn unknown_field(message: &str) -> Option<String> {
    let rest = message.strip_prefix("unknown field `")?;
    Some(rest[..rest.find('`')?].to_owned())
}

/// The key of the `key = value` line holding `offset`, when there is one.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let (key, _) = text[start..end].split_once('=')?;
    let key = key.trim();
    (!key.is_empty() && !key.starts_with('[') && !key.starts_with('#')).then(|| key.to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error(text: &str) -> String {
        LaunchFile::parse(text, "team.toml")
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn empty_file_is_all_defaults() {
        assert_eq!(
            LaunchFile::parse("", "team.toml").unwrap(),
            LaunchFile::default()
        );
    }

    #[test]
    fn full_file_parses() {
        let text = r#"
robots = 8
steps = 50
policy = "decent"
scenario = "paper"
run = "demo"
seed = 7
deadline_ms = 20
respawn = true
max_respawns = 2
memory_sample_ms = 250

[[robot]]
id = 3
policy = "random"
args = ["--delay-us", "500"]
"#;
        let file = LaunchFile::parse(text, "team.toml").unwrap();
        assert_eq!(file.robots.unwrap().into_inner(), 8);
        assert_eq!(file.policy, Some(PolicyKind::Decent));
        assert_eq!(file.respawn, Some(true));
        assert_eq!(file.memory_sample_ms, Some(250));
        assert_eq!(file.robot.len(), 1);
        assert_eq!(*file.robot[0].id.get_ref(), 3);
        assert_eq!(file.robot[0].policy, Some(PolicyKind::Random));
        assert_eq!(file.robot[0].args, ["--delay-us", "500"]);
    }

    #[test]
    fn unknown_key_names_file_line_and_key() {
        let e = error("robots = 4\nstepz = 10\n");
        assert!(
            e.starts_with("launch file team.toml:2:1: key `stepz`:"),
            "{e}"
        );
    }

    #[test]
    fn wrong_type_names_the_key() {
        let e = error("robots = 4\nsteps = \"ten\"\n");
        assert!(e.starts_with("launch file team.toml:2:"), "{e}");
        assert!(e.contains("key `steps`"), "{e}");
    }

    #[test]
    fn unknown_policy_is_rejected() {
        let e = error("policy = \"clever\"\n");
        assert!(e.contains("key `policy`"), "{e}");
        assert!(e.contains("clever"), "{e}");
    }

    #[test]
    fn malformed_toml_names_the_line() {
        let e = error("robots = 4\nsteps = = 3\n");
        assert!(e.starts_with("launch file team.toml:2:"), "{e}");
    }

    #[test]
    fn zero_robots_is_rejected() {
        let e = error("steps = 3\nrobots = 0\n");
        assert!(
            e.starts_with("launch file team.toml:2:10: key `robots`: must be at least 1"),
            "{e}"
        );
    }

    #[test]
    fn override_out_of_team_is_rejected() {
        let e = error("robots = 4\n[[robot]]\nid = 4\n");
        assert!(
            e.starts_with("launch file team.toml:3:6: key `robot[0].id`"),
            "{e}"
        );
    }

    #[test]
    fn duplicate_override_is_rejected() {
        let e = error("[[robot]]\nid = 1\n[[robot]]\nid = 1\n");
        assert!(e.contains("key `robot[1].id`"), "{e}");
        assert!(e.contains("twice"), "{e}");
    }

    #[test]
    fn unknown_key_in_override_is_rejected() {
        let e = error("[[robot]]\nid = 1\nspeed = 3\n");
        assert!(e.contains("key `speed`"), "{e}");
        assert!(e.contains(":3:"), "{e}");
    }

    #[test]
    fn bad_run_name_is_rejected() {
        let e = error("run = \"a/b\"\n");
        assert!(e.contains("key `run`"), "{e}");
    }

    #[test]
    fn relative_paths_follow_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("team.toml");
        std::fs::write(
            &path,
            "weights = \"w.bin\"\nreport = \"/abs/r.json\"\n[[robot]]\nid = 0\nweights = \"x.bin\"\n",
        )
        .unwrap();
        let file = LaunchFile::load(&path).unwrap();
        assert_eq!(file.weights.unwrap(), dir.path().join("w.bin"));
        assert_eq!(file.report.unwrap(), PathBuf::from("/abs/r.json"));
        assert_eq!(
            file.robot[0].weights.as_deref(),
            Some(dir.path().join("x.bin").as_path())
        );
    }

    #[test]
    fn shipped_launch_files_parse() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("teams");
        let mut seen = 0;
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            LaunchFile::load(&path).unwrap_or_else(|e| panic!("{e}"));
            seen += 1;
        }
        assert!(seen >= 2);
    }

    #[test]
    fn missing_file_is_named() {
        let e = LaunchFile::load(Path::new("/nonexistent/team.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("cannot read launch file /nonexistent/team.toml"),
            "{e}"
        );
    }
}
