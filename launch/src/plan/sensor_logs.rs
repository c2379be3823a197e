//! The sensor logs of a team without world-sim: each robot replays its own log on the team
//! clock, and the launcher records the actions they send (the run layer's `recorder`).
//!
//! `launch --record-sensors DIR` has every robot write `DIR/robot-<id>.jsonl`;
//! `launch --replay-sensors DIR --period-ms P` plays such a directory back. Everything that
//! can be checked is checked before any process starts ([`SensorLogs::scan`]): the files
//! name the team (robots `0..N`, no gaps), each holds a valid line of its robot, and the
//! period is above 0.

use std::path::{Path, PathBuf};

/// A directory of sensor logs that cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error("--replay-sensors {}: {source}", dir.display())]
    ReadDir {
        dir: PathBuf,
        source: std::io::Error,
    },
    #[error("--replay-sensors {}: no robot-<id>.jsonl file", dir.display())]
    NoLogs { dir: PathBuf },
    #[error("--replay-sensors {}: robot {missing}'s log is missing (the logs name robots 0..{robots})", dir.display())]
    Gap {
        dir: PathBuf,
        missing: u32,
        robots: u32,
    },
    #[error("--robots {flag} disagrees with the {logs} sensor logs in {}", dir.display())]
    TeamSize { flag: u32, logs: u32, dir: PathBuf },
    #[error("--replay-sensors and --ros2 need --period-ms above 0: the team clock's period")]
    Period,
    #[error("the sensor log {}: {source}", path.display())]
    Unreadable {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("the sensor log {} holds no valid line of robot {robot}", path.display())]
    Empty { path: PathBuf, robot: u32 },
    #[error("--replay-sensors and --ros2 are two sources of the robots' readings: give one")]
    LogsAndRos2,
    #[error(
        "--clock-epoch-ms, --clock-start-ms and --clock-skew set the team clock of --replay-sensors or --ros2; a team served by world-sim has none"
    )]
    ClockWithWorld,
    #[error(
        "--ros-domain and --ros-router set the ROS 2 system of --ros2 (or `ros2 = true` in the launch file)"
    )]
    RosWithoutRos2,
    #[error("--record-sensors and --replay-sensors cannot be given together")]
    Both,
    #[error("--replay-sensors runs on one host: --hosts must be 1")]
    Hosts,
    #[error("--foxglove needs world-sim, which hosts the live view: a replay has none")]
    Foxglove,
    #[error("a replayed team's record is JSON lines: --record {} cannot be MCAP", path.display())]
    McapRecord { path: PathBuf },
    #[error("--steps: a replay lasts as long as its sensor logs")]
    Steps,
    #[error("--record-sensors {}: {source}", dir.display())]
    LogDir {
        dir: PathBuf,
        source: std::io::Error,
    },
}

/// The sensor logs of a replayed team, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorLogs {
    pub dir: PathBuf,
    /// `files[id]` is robot `id`'s log.
    pub files: Vec<PathBuf>,
    /// One more than the last step any log holds: the slots the replay lasts.
    pub steps: u64,
    pub period_ms: u64,
}

/// Makes `dir` ready for the sensor logs of a team of `robots`: created if missing, and the
/// logs and bundles an earlier run left for these robots removed (a robot respawned during
/// the run appends to its log; two runs must not).
pub fn prepare_log_dir(dir: &Path, robots: u32) -> Result<(), ReplayError> {
    let error = |source| ReplayError::LogDir {
        dir: dir.to_owned(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(error)?;
    for entry in std::fs::read_dir(dir).map_err(error)? {
        let entry = entry.map_err(error)?;
        let name = entry.file_name();
        let stale = name
            .to_str()
            .and_then(|n| n.strip_prefix("robot-"))
            .is_some_and(|rest| {
                let id = rest.split('.').next().and_then(|id| id.parse::<u32>().ok());
                id.is_some_and(|id| id < robots)
                    && (rest.ends_with(".jsonl") || rest.ends_with(".bundle"))
            });
        if stale {
            std::fs::remove_file(entry.path()).map_err(error)?;
        }
    }
    Ok(())
}

/// Robot `id`'s sensor log in `dir`.
pub fn log_path(dir: &Path, id: u32) -> PathBuf {
    dir.join(format!("robot-{id}.jsonl"))
}

impl SensorLogs {
    /// The logs in `dir`, checked against `--robots` (if given) and the period.
    pub fn scan(
        dir: &Path,
        robots: Option<u32>,
        period_ms: Option<u64>,
    ) -> Result<SensorLogs, ReplayError> {
        let period_ms = period_ms.filter(|&p| p > 0).ok_or(ReplayError::Period)?;
        let read_dir = |source| ReplayError::ReadDir {
            dir: dir.to_owned(),
            source,
        };
        let mut ids: Vec<u32> = Vec::new();
        for entry in std::fs::read_dir(dir).map_err(read_dir)? {
            let name = entry.map_err(read_dir)?.file_name();
            let id: Option<u32> = name.to_str().and_then(|n| {
                n.strip_prefix("robot-")?
                    .strip_suffix(".jsonl")?
                    .parse()
                    .ok()
            });
            ids.extend(id);
        }
        ids.sort_unstable();
        let logs = ids.len() as u32;
        if logs == 0 {
            return Err(ReplayError::NoLogs {
                dir: dir.to_owned(),
            });
        }
        if let Some(missing) = (0..logs).find(|&id| ids[id as usize] != id) {
            return Err(ReplayError::Gap {
                dir: dir.to_owned(),
                missing,
                robots: logs,
            });
        }
        if let Some(flag) = robots.filter(|&n| n != logs) {
            return Err(ReplayError::TeamSize {
                flag,
                logs,
                dir: dir.to_owned(),
            });
        }
        let mut files = Vec::new();
        let mut steps = 0;
        for id in 0..logs {
            let path = log_path(dir, id);
            let last = last_step(&path, id)?;
            steps = steps.max(last.saturating_add(1));
            files.push(path);
        }
        Ok(SensorLogs {
            dir: dir.to_owned(),
            files,
            steps,
            period_ms,
        })
    }

    pub fn robots(&self) -> u32 {
        self.files.len() as u32
    }
}

/// The last step of robot `id`'s valid lines in `path`; an error if it has none.
fn last_step(path: &Path, id: u32) -> Result<u64, ReplayError> {
    use robot_node::sensor::log::SensorLogLine;
    let text = std::fs::read_to_string(path).map_err(|source| ReplayError::Unreadable {
        path: path.to_owned(),
        source,
    })?;
    text.lines()
        .filter_map(|line| serde_json::from_str::<SensorLogLine>(line).ok())
        .filter(|line| line.reading.detections.robot == id)
        .map(|line| line.reading.detections.step)
        .max()
        .ok_or_else(|| ReplayError::Empty {
            path: path.to_owned(),
            robot: id,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(robot: u32, step: u64) -> String {
        format!(r#"{{"step":{step},"robot":{robot},"pose":[1.0,2.0],"robots":[],"targets":[]}}"#)
            + "\n"
    }

    #[test]
    fn a_directory_of_logs_names_the_team_and_its_steps() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(log_path(dir.path(), 0), line(0, 0) + &line(0, 1)).unwrap();
        std::fs::write(
            log_path(dir.path(), 1),
            line(1, 0) + "{oops\n" + &line(1, 4),
        )
        .unwrap();
        std::fs::write(dir.path().join("notes.txt"), "not a log").unwrap();
        let logs = SensorLogs::scan(dir.path(), None, Some(50)).unwrap();
        assert_eq!((logs.robots(), logs.steps, logs.period_ms), (2, 5, 50));
        assert!(matches!(
            SensorLogs::scan(dir.path(), Some(3), Some(50)),
            Err(ReplayError::TeamSize {
                flag: 3,
                logs: 2,
                ..
            })
        ));
        assert!(matches!(
            SensorLogs::scan(dir.path(), None, Some(0)),
            Err(ReplayError::Period)
        ));
    }

    #[test]
    fn gaps_empty_logs_and_other_robots_lines_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(log_path(dir.path(), 0), line(0, 0)).unwrap();
        std::fs::write(log_path(dir.path(), 2), line(2, 0)).unwrap();
        let e = SensorLogs::scan(dir.path(), None, Some(50)).unwrap_err();
        assert!(matches!(e, ReplayError::Gap { missing: 1, .. }), "{e}");
        std::fs::write(log_path(dir.path(), 1), line(0, 3)).unwrap();
        let e = SensorLogs::scan(dir.path(), None, Some(50)).unwrap_err();
        assert!(matches!(e, ReplayError::Empty { robot: 1, .. }), "{e}");
        assert!(e.to_string().contains("robot-1.jsonl"), "{e}");
    }
}
