//! The launcher: starts world-sim and N robot-node processes from a launch file or flags,
//! supervises them, removes the run's shared memory, and reports the run.
//!
//! Its parts, each with one job: what to launch ([`cli`], [`launch_file`], [`config`]);
//! starting, supervising and stopping the processes ([`supervise`]); and what
//! the run did, from the record the simulator wrote and what supervision saw ([`report`]:
//! the summary, the JSON report and its table, latency percentiles, the memory samples,
//! the figures). [`launch`] runs the three in order; [`router`] is the zenoh router of a team
//! spread over machines.
//!
//! The library holds every piece so that tests and other binaries can drive a launch; the
//! `launch` binary is [`main`].

pub mod cli;
pub mod config;
pub mod launch_file;
pub mod replay;
pub mod report;
pub mod router;
pub mod supervise;

use clap::Parser;
use cli::LaunchArgs;
use config::TeamConfig;
use episode::recording::RecordingError;
use nix::sys::signal::Signal;
use std::path::PathBuf;
use std::process::ExitCode;
use supervise::{End, cleanup, lock, program};
use wire::{RunName, WireError, run_is_active};

/// The `launch` command: parse, launch, report; errors end as one line on stderr.
pub fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    match cli.command {
        Some(cli::Command::Hosted(hosted)) => {
            init_tracing("warn");
            return hosted.run();
        }
        Some(cli::Command::Router(args)) => {
            init_tracing("info");
            return router::run(&args);
        }
        Some(cli::Command::Members { run, zenoh }) => {
            init_tracing("warn");
            return router::print_members(&run, &zenoh);
        }
        Some(cli::Command::RobotFlags { scenario, robots }) => {
            return match world_sim::Scenario::resolve(&scenario) {
                Ok(s) => {
                    let config = s.robot_config(robots as usize);
                    println!(
                        "{}",
                        robot_node::cli::RobotConfigArgs::args_of(&config).join(" ")
                    );
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("launch robot-flags: {e}");
                    ExitCode::from(2)
                }
            };
        }
        Some(cli::Command::Report(args)) => {
            init_tracing("info");
            return report_figures(&args);
        }
        None => {}
    }
    init_tracing("info");
    match launch(&cli.launch) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("launch: {}", support::error_line(&e));
            ExitCode::from(if matches!(e, LaunchError::Config(_)) {
                2
            } else {
                1
            })
        }
    }
}

/// `launch report`: the figures of the reports; exit code 2 for a report at fault.
fn report_figures(args: &cli::ReportArgs) -> ExitCode {
    let drawn = args
        .inputs
        .iter()
        .map(|path| report::figures::ReportFigures::load(path))
        .collect::<Result<Vec<_>, _>>()
        .and_then(|reports| report::figures::draw_figures(&reports, &args.out));
    match drawn {
        Ok(paths) => {
            for path in paths {
                println!("{}", path.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("launch report: {e}");
            ExitCode::from(if e.is_bad_input() { 2 } else { 1 })
        }
    }
}

/// Logs to stderr, filtered by `RUST_LOG` (else `default`: a hosted robot of a team of 100
/// should not chat at info).
fn init_tracing(default: &str) {
    wire::quiet_iceoryx_log();
    support::logging::init(default);
}

/// Why a launch could not run or could not be reported.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    #[error(transparent)]
    Config(#[from] config::ConfigError),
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
    Recorder(#[from] replay::RecorderError),
    #[error("the action recorder stopped unexpectedly")]
    RecorderPanicked,
    #[error("cannot write the report {}", .path.display())]
    WriteReport {
        path: PathBuf,
        #[source]
        error: std::io::Error,
    },
}

/// One launch, from flags to the printed summary; the exit code says how the run ended.
pub fn launch(args: &LaunchArgs) -> Result<ExitCode, LaunchError> {
    let config = TeamConfig::resolve(args)?;
    let run = RunName::new(&config.run)?;
    let program = program::Program::new(args.bin_dir.clone()).map_err(LaunchError::Programs)?;
    program.check().map_err(LaunchError::MissingProgram)?;
    let lock = lock::RunLock::acquire(&config.run)?;
    if run_is_active(&run)? {
        return Err(LaunchError::AlreadyActive(run));
    }
    let cleanup = cleanup::CleanupOnDrop(run.clone());
    cleanup::remove_run_resources(&run).map_err(|error| LaunchError::Leftovers {
        run: run.clone(),
        error,
    })?;
    let record = RecordFile::new(&config, &lock)?;
    if let Some(dir) = &config.record_sensors {
        replay::prepare_log_dir(dir, config.robots).map_err(config::ConfigError::from)?;
    }
    let mut config = config;
    if config.replay.is_some() {
        let code = launch_replay(config, run, program, &record.path)?;
        drop(cleanup);
        drop(lock);
        return Ok(code);
    }
    let router = start_router(&mut config)?;

    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(LaunchError::Runtime)?;
    let supervisor =
        supervise::Supervisor::new(config.clone(), run.clone(), program, record.path.clone());
    let mut outcome = runtime.block_on(supervisor.run());
    drop(runtime);

    let summary = report::summary::Summary::from_file(&record.path)?;
    outcome.memory.launcher_peak_kb = supervise::memory_usage::own_peak_rss_kb();
    let report = report::Report::new(&config, &summary, &outcome);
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
    drop(cleanup);
    drop(lock);
    Ok(exit_code(&outcome.end))
}

/// A team replaying its sensor logs with no world-sim: the team clock's epoch is fixed now,
/// the launcher records the actions the robots send to `record`, and prints what it saw.
fn launch_replay(
    mut config: TeamConfig,
    run: RunName,
    program: program::Program,
    record: &std::path::Path,
) -> Result<ExitCode, LaunchError> {
    let replay = config.replay.as_mut().expect("a replay launch");
    let now_ms = support::unix_time_ns() / 1_000_000;
    let start_ms = u64::try_from(replay.clock_start.as_millis()).unwrap_or(u64::MAX);
    let epoch_ms = now_ms.saturating_add(start_ms);
    replay.clock.epoch_ms = Some(epoch_ms);
    replay.clock.period_ms = Some(replay.logs.period_ms);
    tracing::info!(
        epoch_ms,
        period_ms = replay.logs.period_ms,
        "team clock: step k begins at epoch_ms + k * period_ms (ms since the Unix epoch)"
    );
    let clock = replay
        .clock
        .clock()
        .map_err(config::ConfigError::from)?
        .expect("the clock was just set");
    // iceoryx2 ports stay on the thread that made them: the recorder is opened on its own
    // thread, and the robots start once it listens.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let (opened_tx, opened) = std::sync::mpsc::channel();
    let recording = {
        let (stop, run, record) = (std::sync::Arc::clone(&stop), run.clone(), record.to_owned());
        let (robots, steps) = (config.robots, config.steps);
        std::thread::spawn(move || {
            match replay::ActionRecorder::open(&run, robots, steps, clock, &record) {
                Ok(recorder) => {
                    let _ = opened_tx.send(Ok(()));
                    recorder.run(stop)
                }
                Err(e) => {
                    let _ = opened_tx.send(Err(e));
                    Ok(replay::RecorderSummary::default())
                }
            }
        })
    };
    opened.recv().map_err(|_| LaunchError::RecorderPanicked)??;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(LaunchError::Runtime)?;
    let supervisor = supervise::Supervisor::new(config.clone(), run, program, record.to_path_buf());
    let outcome = runtime.block_on(supervisor.run());
    stop.store(true, std::sync::atomic::Ordering::Release);
    let seen = recording
        .join()
        .map_err(|_| LaunchError::RecorderPanicked)??;
    let report = replay::ReplayReport::new(&config, &seen, &outcome);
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
        listen: vec![program::LOOPBACK_ANY_PORT.to_owned()],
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

/// The exit code of a launch interrupted by `signal`, as a shell reports it.
pub fn interrupted_code(signal: Signal) -> u8 {
    128 + signal as u8
}
