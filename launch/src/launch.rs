//! One launch, the layers in order: the inputs make the plan ([`inputs::plan`]), the run
//! layer runs it ([`Supervisor`]), the report layer says what happened ([`Report`]). This is
//! the only module beside the command line that sees every layer.

use crate::inputs::{self, InputError, LaunchArgs};
use crate::plan::children::LOOPBACK_ANY_PORT;
use crate::plan::sensor_logs::prepare_log_dir;
use crate::plan::{ClockedSensors, ConfigError, TeamConfig};
use crate::report::Report;
use crate::report::replay::ReplayReport;
use crate::report::summary::Summary;
use crate::run::program::Program;
use crate::run::{self, End, Outcome, Supervisor, cleanup, interrupted_code, lock, recorder};
use episode::recording::RecordingError;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use wire::{RunName, WireError, run_is_active};

/// Why a launch could not run or could not be reported.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    #[error(transparent)]
    Input(#[from] InputError),
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Wire(#[from] WireError),
    #[error("cannot locate the simulator and robot programs")]
    Programs(#[source] std::io::Error),
    #[error("{0}")]
    MissingProgram(String),
    #[error(transparent)]
    Lock(#[from] lock::LockError),
    #[error(
        "run `{0}` already has live iceoryx2 processes (started without this launcher?); choose another --run"
    )]
    AlreadyActive(RunName),
    #[error("cannot remove the leftovers of an earlier run `{run}`")]
    Leftovers {
        run: RunName,
        #[source]
        error: WireError,
    },
    #[error("cannot replace {}", .path.display())]
    ReplaceRecord {
        path: PathBuf,
        #[source]
        error: std::io::Error,
    },
    #[error("cannot start the async runtime")]
    Runtime(#[source] std::io::Error),
    #[error(transparent)]
    Record(#[from] RecordingError),
    #[error(transparent)]
    Recorder(#[from] recorder::RecorderError),
    #[error("the action recorder stopped unexpectedly")]
    RecorderPanicked,
    #[error("cannot write the report {}", .path.display())]
    WriteReport {
        path: PathBuf,
        #[source]
        error: std::io::Error,
    },
}

impl LaunchError {
    /// Whether what the user asked is at fault (exit code 2), not the run (1).
    pub fn is_bad_input(&self) -> bool {
        match self {
            LaunchError::Input(_) | LaunchError::Config(_) => true,
            LaunchError::Wire(e) | LaunchError::Recorder(recorder::RecorderError::Wire(e)) => {
                e.is_bad_input()
            }
            _ => false,
        }
    }
}

/// One launch, from flags to the printed summary; the exit code says how the run ended.
pub fn launch(args: &LaunchArgs) -> Result<ExitCode, LaunchError> {
    let config = inputs::plan(args)?;
    let program = Program::new(args.bin_dir.clone()).map_err(LaunchError::Programs)?;
    program.check().map_err(LaunchError::MissingProgram)?;
    let lock = lock::RunLock::acquire(config.run.as_str())?;
    if run_is_active(&config.run)? {
        return Err(LaunchError::AlreadyActive(config.run));
    }
    let cleanup = cleanup::CleanupOnDrop::new(config.run.clone());
    cleanup::remove_run_resources(&config.run).map_err(|error| LaunchError::Leftovers {
        run: config.run.clone(),
        error,
    })?;
    let record = RecordFile::new(&config, &lock)?;
    if let Some(dir) = &config.record_sensors {
        prepare_log_dir(dir, config.robots).map_err(ConfigError::from)?;
    }
    let code = match config.replay {
        Some(_) => launch_replay(config, program, &record.path)?,
        None => launch_served(config, program, &record)?,
    };
    drop(cleanup);
    drop(lock);
    Ok(code)
}

/// A team served by world-sim: run it, then report it from the record world-sim wrote.
fn launch_served(
    mut config: TeamConfig,
    program: Program,
    record: &RecordFile,
) -> Result<ExitCode, LaunchError> {
    let router = start_router(&mut config)?;
    let supervisor = Supervisor::new(config.clone(), program, record.path.clone());
    let mut outcome = supervise(supervisor)?;
    let summary = Summary::from_file(&record.path)?;
    outcome.memory.launcher_peak_kb = run::memory_usage::own_peak_rss_kb();
    let mut report = Report::new(&config, summary, &outcome);
    // The floor's hop, measured on this host once the team is gone and the machine quiet.
    if config.hosts == 1 {
        report.floor = crate::report::floor::exchanges(config.policy, config.weights.as_deref())
            .and_then(|n| crate::report::floor::measure(&config.run, n, &report.summary));
    }
    print!("{}", report.table());
    if let Some(path) = &config.report {
        report
            .write_atomically(path)
            .map_err(|error| LaunchError::WriteReport {
                path: path.clone(),
                error,
            })?;
    }
    record.write_mcap()?;
    drop(router);
    Ok(exit_code(&outcome.end))
}

/// Runs the team to its end on a runtime of its own.
fn supervise(supervisor: Supervisor) -> Result<Outcome, LaunchError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(LaunchError::Runtime)?;
    Ok(runtime.block_on(supervisor.run()))
}

/// A team replaying its sensor logs with no world-sim: the team clock's epoch is fixed now,
/// the launcher records the actions the robots send to `record`, and prints what it saw.
fn launch_replay(
    mut config: TeamConfig,
    program: Program,
    record: &Path,
) -> Result<ExitCode, LaunchError> {
    let clock = start_team_clock(&mut config)?;
    // A ROS 2 team over several hosts joins them on the ROS 2 system's zenoh network.
    if let Some(ClockedSensors::Ros2 { router, .. }) = config.replay.as_ref().map(|r| &r.sensors)
        && config.hosts > 1
    {
        config.zenoh_router = Some(router.clone());
    }
    let network = config.network();
    // iceoryx2 ports stay on the thread that made them: the recorder is opened on its own
    // thread, and the robots start once it listens.
    let stop = Arc::new(AtomicBool::new(false));
    let (opened_tx, opened) = std::sync::mpsc::channel();
    let recording = {
        let (stop, run, record) = (Arc::clone(&stop), config.run.clone(), record.to_owned());
        let (robots, steps) = (config.robots, config.steps);
        std::thread::spawn(move || {
            let opening = recorder::ActionRecorder::open(
                &run,
                robots,
                steps,
                clock,
                &record,
                network.as_ref(),
            );
            match opening {
                Ok(recorder) => {
                    let _ = opened_tx.send(Ok(()));
                    recorder.run(stop)
                }
                Err(e) => {
                    let _ = opened_tx.send(Err(e));
                    Ok(recorder::RecorderSummary::default())
                }
            }
        })
    };
    opened.recv().map_err(|_| LaunchError::RecorderPanicked)??;
    let supervisor = Supervisor::new(config.clone(), program, record.to_path_buf());
    let outcome = supervise(supervisor)?;
    stop.store(true, Ordering::Release);
    let seen = recording
        .join()
        .map_err(|_| LaunchError::RecorderPanicked)??;
    let report = ReplayReport::new(&config, &seen, &outcome);
    print!("{}", report.table());
    if let Some(path) = &config.report {
        support::write_atomically(path, report.json().as_bytes()).map_err(|error| {
            LaunchError::WriteReport {
                path: path.clone(),
                error: error.into(),
            }
        })?;
    }
    Ok(exit_code(&outcome.end))
}

/// Fixes the team clock of a replay: step 0 begins the replay's start-up time from now.
fn start_team_clock(config: &mut TeamConfig) -> Result<robot_node::TeamClock, LaunchError> {
    let replay = config.replay.as_mut().expect("a replay launch");
    let now_ms = support::unix_time_ns() / 1_000_000;
    let start_ms = u64::try_from(replay.clock_start.as_millis()).unwrap_or(u64::MAX);
    let epoch_ms = *replay
        .clock
        .epoch_ms
        .get_or_insert(now_ms.saturating_add(start_ms));
    replay.clock.period_ms = Some(replay.period_ms);
    tracing::info!(
        epoch_ms,
        period_ms = replay.period_ms,
        "team clock: step k begins at epoch_ms + k * period_ms (ms since the Unix epoch)"
    );
    let clock = replay.clock.clock().map_err(ConfigError::from)?;
    Ok(clock.expect("the clock was just set"))
}

/// How a launch that ended with `end` exits.
fn exit_code(end: &End) -> ExitCode {
    match end {
        End::Completed => ExitCode::SUCCESS,
        End::Interrupted { signal } => ExitCode::from(interrupted_code(*signal)),
        End::SimulatorFailed { reason } | End::StartFailed { reason } => {
            eprintln!("launch: {reason}");
            ExitCode::FAILURE
        }
    }
}

/// For a team over several hosts, the zenoh router joining them, in this process; its
/// endpoint goes into `config`. Dropped, the router closes its port.
fn start_router(config: &mut TeamConfig) -> Result<Option<zenoh::Session>, LaunchError> {
    if config.hosts <= 1 {
        return Ok(None);
    }
    let router = wire::zenoh::open_router(&wire::zenoh::ZenohEndpoints {
        listen: vec![LOOPBACK_ANY_PORT.to_owned()],
        ..Default::default()
    })?;
    let endpoint = wire::zenoh::listening_on(&router)
        .into_iter()
        .find(|e| e.starts_with("tcp/"))
        .ok_or_else(|| WireError::Zenoh {
            what: "say where the router listens".to_owned(),
            detail: "no tcp endpoint".to_owned(),
        })?;
    tracing::info!(hosts = config.hosts, "zenoh router listening on {endpoint}");
    config.zenoh_router = Some(endpoint);
    Ok(Some(router))
}

/// Where world-sim records the run (JSON lines): `--record`, or a temporary file removed
/// afterwards, which is also where an MCAP `--record` is written from when the run ends.
struct RecordFile {
    path: PathBuf,
    temporary: bool,
    mcap: Option<PathBuf>,
}

impl RecordFile {
    fn new(config: &TeamConfig, lock: &lock::RunLock) -> Result<RecordFile, LaunchError> {
        let temporary_path = || lock.path().with_extension("record.jsonl");
        let (path, temporary, mcap) = match &config.record {
            Some(path) if episode::recording::is_mcap_path(path) => {
                (temporary_path(), true, Some(path.clone()))
            }
            Some(path) => (path.clone(), false, None),
            None => (temporary_path(), true, None),
        };
        // world-sim appends; a stale record would mix two runs into one summary.
        match std::fs::remove_file(&path) {
            Ok(()) => tracing::info!("replacing the earlier record {}", path.display()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(error) => return Err(LaunchError::ReplaceRecord { path, error }),
        }
        Ok(RecordFile {
            path,
            temporary,
            mcap,
        })
    }

    /// Writes the MCAP record, if one was asked for, from the steps recorded (none if the
    /// simulator never wrote one).
    fn write_mcap(&self) -> Result<(), RecordingError> {
        let Some(mcap) = &self.mcap else {
            return Ok(());
        };
        let steps = match self.path.exists() {
            true => episode::recording::read(&self.path)?,
            false => Vec::new(),
        };
        if steps.is_empty() {
            // Nothing to keep, and an earlier record at that path stays.
            tracing::warn!("no step was recorded: {} not written", mcap.display());
            return Ok(());
        }
        episode::recording::write_mcap(&steps, mcap)?;
        tracing::info!(
            steps = steps.len(),
            "MCAP record written to {}",
            mcap.display()
        );
        Ok(())
    }
}

impl Drop for RecordFile {
    fn drop(&mut self) {
        if self.temporary {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}
