//! The launch flags: every one also exists in the launch file.

use clap::Args;
use std::path::PathBuf;
use tracking::PolicyKind;

/// What a launch can be told on the command line; every flag also exists in the file.
#[derive(Clone, Debug, Default, Args)]
pub struct LaunchArgs {
    /// TOML launch file (same keys as these flags, plus `respawn` and `[[robot]]` overrides).
    #[arg(long, value_name = "FILE")]
    pub file: Option<PathBuf>,
    /// Team size [default: 20].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub robots: Option<u32>,
    /// Simulated hosts, 1..=N: robot j lives on host j % K, world-sim on host 0; each host
    /// is its own iceoryx2 domain and the hosts are joined by zenoh on loopback, through a
    /// router this launcher runs [default: 1].
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u32).range(1..))]
    pub hosts: Option<u32>,
    /// Steps of the episode [default: 200].
    #[arg(long, value_name = "T", value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: Option<u64>,
    /// Policy of every robot: gnn, decent, myopic or random [default: gnn].
    #[arg(long, value_parser = robot_node::policy::robot_policy)]
    pub policy: Option<PolicyKind>,
    /// GNN weights bundle [default: the shipped weights].
    #[arg(long, value_name = "FILE")]
    pub weights: Option<PathBuf>,
    /// The team's public key (`coordinator keygen`): every robot takes only pushed bundles
    /// signed with it.
    #[arg(long, value_name = "FILE")]
    pub team_key: Option<PathBuf>,
    /// Scenario preset name or scenario file [default: paper].
    #[arg(long, value_name = "NAME|FILE")]
    pub scenario: Option<String>,
    /// Run name: isolates this run's shared memory from any other run [default: run-<pid>].
    #[arg(long, value_name = "NAME")]
    pub run: Option<String>,
    /// Seed of the episode's instance.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Per-step deadline for the team's actions, in milliseconds.
    #[arg(long, value_name = "D")]
    pub deadline_ms: Option<u64>,
    /// Control period: a step starts at most every P milliseconds (default: back to back);
    /// with --replay-sensors, the team clock's period.
    #[arg(long, value_name = "P")]
    pub period_ms: Option<u64>,
    /// world-sim wakes the robots one group of talking robots at a time, the next once fewer
    /// than W woken robots are still deciding (default 0: all at once). With W = the host's
    /// cores a robot's decision latency is not queued behind unrelated robots; the team
    /// step grows.
    #[arg(long, value_name = "W")]
    pub wake_limit: Option<u32>,
    /// What the run measures: `team` (every robot woken at once, the team as this host runs
    /// it) or `latency` (world-sim wakes at most this host's cores' worth of robots at a
    /// time, --wake-limit CORES, so that a decision is not queued behind unrelated robots;
    /// the team step grows) [default: team].
    #[arg(long, value_name = "WHAT")]
    pub measure: Option<crate::plan::Measure>,
    /// The safety rules every robot applies: on (all), off (none), or a comma-separated
    /// list of geofence, separation, stale, lost-links, deadline; the report names those
    /// left off (see docs/safety.md) [default: on].
    #[arg(long, value_name = "RULES")]
    pub safety: Option<tracking::Rules>,
    /// Per-hop deadline of a robot waiting on its neighbours, in microseconds.
    #[arg(long, value_name = "D")]
    pub hop_deadline_us: Option<u64>,
    /// Write the run's report as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Keep the per-step record in FILE: JSON lines, or MCAP (one channel per message kind,
    /// see docs/recording.md) if FILE ends in .mcap [default: a temporary file].
    #[arg(long, value_name = "FILE")]
    pub record: Option<PathBuf>,
    /// Have every robot write its sensor log, DIR/robot-<id>.jsonl: its readings as
    /// received, a line per step, with the weights it was told (see docs/sensors.md).
    #[arg(long, value_name = "DIR", conflicts_with = "replay_sensors")]
    pub record_sensors: Option<PathBuf>,
    /// Run the team from the sensor logs in DIR with no world-sim: each robot replays its
    /// own log on the team clock (period --period-ms, above 0), slot k playing recorded step
    /// k; the team size is the number of logs. --record gets the actions the robots sent.
    #[arg(long, value_name = "DIR")]
    pub replay_sensors: Option<PathBuf>,
    /// Drive the team over ROS 2 with no world-sim: each robot is a ROS 2 node reading its
    /// pose and detections from ROS 2 topics on the team clock (period --period-ms, above 0)
    /// and publishing its goal and diagnostics (see docs/ros2.md). --record gets the actions.
    #[arg(long, conflicts_with = "replay_sensors")]
    pub ros2: bool,
    /// With --ros2: the ROS domain (`ROS_DOMAIN_ID`) [default: 0].
    #[arg(long, value_name = "ID")]
    pub ros_domain: Option<u32>,
    /// With --ros2: the zenoh router of the ROS 2 system (`ros2 run rmw_zenoh_cpp rmw_zenohd`)
    /// [default: tcp/127.0.0.1:7447].
    #[arg(long, value_name = "ENDPOINT")]
    pub ros_router: Option<String>,
    /// With --replay-sensors or --ros2: when step 0 of the team clock begins, in
    /// milliseconds since the Unix epoch (default: --clock-start-ms from now). Teams of
    /// several launchers, and ROS 2 drivers that play recorded steps, share it.
    #[arg(long, value_name = "MS", conflicts_with = "clock_start_ms")]
    pub clock_epoch_ms: Option<u64>,
    /// With --replay-sensors or --ros2: how long after the launch step 0 of the team clock begins,
    /// leaving the robots time to start [default: 1000 ms + 100 ms per robot].
    #[arg(long, value_name = "MS")]
    pub clock_start_ms: Option<u64>,
    /// With --replay-sensors or --ros2: how far apart the robots' clocks may be, as a fraction of the
    /// period in (0, 0.5) [default: 0.1].
    #[arg(long, value_name = "FRACTION")]
    pub clock_skew: Option<f64>,
    /// Restart a robot that dies while the simulator runs.
    #[arg(long, overrides_with = "no_respawn")]
    pub respawn: bool,
    /// Do not restart dead robots (overrides `respawn = true` in the file).
    #[arg(long, overrides_with = "respawn")]
    pub no_respawn: bool,
    /// Restarts allowed per robot [default: 3].
    #[arg(long, value_name = "K")]
    pub max_respawns: Option<u32>,
    /// Run the `world-sim` and `robot-node` binaries found in DIR instead of hosting them in
    /// this binary.
    #[arg(long, value_name = "DIR")]
    pub bin_dir: Option<PathBuf>,
    /// Every robot links to every teammate before step 0: start-up grows with N^2, and no
    /// step opens a link. Without it a robot links to a neighbour when it first sends it a
    /// message: start-up grows with N, and the episode opens links as robots meet.
    #[arg(long)]
    pub link_all: bool,
    /// Sample every process's resident memory this often, in milliseconds, for the report's
    /// `memory` (0: off) [default: 1000].
    #[arg(long, value_name = "MS")]
    pub memory_sample_ms: Option<u64>,
    /// Serve the team live to Foxglove on ADDR (port 0: any free port) while the episode
    /// runs: world-sim hosts the WebSocket server and prints the address it bound; the report
    /// has it as `foxglove_address` (see docs/recording.md) [ADDR default: 127.0.0.1:8765].
    #[arg(long, value_name = "ADDR", num_args = 0..=1,
          default_missing_value = episode::view::DEFAULT_ADDRESS)]
    pub foxglove: Option<std::net::SocketAddr>,
    /// Faults on the links between hosts (need --hosts above 1).
    #[command(flatten)]
    pub faults: robot_node::net::LinkFaultArgs,
    /// How long children get to exit after SIGTERM before SIGKILL, in milliseconds.
    #[arg(long, value_name = "MS", default_value_t = 5000)]
    pub stop_timeout_ms: u64,
    /// How long world-sim gets to become ready, in milliseconds.
    #[arg(long, value_name = "MS", default_value_t = 60_000)]
    pub ready_timeout_ms: u64,
}

impl LaunchArgs {
    /// `Some(true)` for `--respawn`, `Some(false)` for `--no-respawn`, `None` if neither.
    pub fn respawn_flag(&self) -> Option<bool> {
        match (self.respawn, self.no_respawn) {
            (true, _) => Some(true),
            (_, true) => Some(false),
            _ => None,
        }
    }
}
