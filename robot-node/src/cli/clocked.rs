//! Robots on the team clock without world-sim: one replaying its sensor log, one reading
//! ROS 2 topics. Both link to their teammates while waiting for step 0 and send their
//! decisions to the run's action service.

use super::{NodeError, RobotArgs, drive, links};
use crate::actuator::JsonLinesActuator;
use crate::ipc;
use crate::{Policy, ReplaySensor, RunSummary, TeamClock};
use wire::zenoh::open_session;

/// How long until step 0 begins: the time a robot has to link to its teammates (not beyond).
fn until_epoch(clock: &TeamClock) -> std::time::Duration {
    clock
        .slot_start(0)
        .and_then(|start| start.duration_since(std::time::SystemTime::now()).ok())
        .unwrap_or_default()
}

/// Robot `args.id` as a ROS 2 node: readings from its ROS 2 topics on the team clock, each
/// decision to the run's action service and to ROS 2; the team over this host's iceoryx2,
/// and with `--hosts` above 1 over zenoh to the robots of other hosts (on the ROS 2 zenoh
/// network: one session carries both).
pub(super) fn ros2(args: &RobotArgs, policy: Box<dyn Policy>) -> Result<RunSummary, NodeError> {
    let clock = args.clock.clock()?.ok_or(NodeError::Arguments(
        "--ros2 numbers the steps with the team clock: it needs --clock-epoch-ms and --clock-period-ms",
    ))?;
    if args.replay.is_some() {
        return Err(NodeError::Arguments(
            "--ros2 and --replay are two sensors: give one",
        ));
    }
    if !args.zenoh.is_set() {
        return Err(NodeError::Arguments(
            "--ros2 meets ROS 2 on a zenoh network: give the router with --zenoh-connect (rmw_zenohd listens on tcp/localhost:7447)",
        ));
    }
    let node = args.ros2.node(args.id).map_err(NodeError::Arguments)?;
    // Without --team, any id the wire can carry.
    let team = args.team.unwrap_or(wire::MAX_ROBOTS as u32);
    let session = open_session(&args.zenoh)?;
    let participant = wire::ros2::Participant::join(session.clone(), node)?;
    let until_epoch = until_epoch(&clock);
    let (sensor, to_ros) = crate::ros2::connect(
        participant,
        args.id,
        team,
        args.robot.config(),
        &args.ros2,
        clock,
    )?;
    let links = links(args, policy.as_ref());
    let hosts = wire::Hosts::new(args.hosts).unwrap_or(wire::Hosts::ONE);
    if hosts.count() > 1 {
        let placement = crate::net::Placement {
            hosts,
            faults: args.faults.faults(),
            seed: args.seed,
        };
        let (radio, team) = crate::net::connect_without_world(
            &args.run,
            args.id,
            placement,
            session,
            links.as_ref(),
            until_epoch,
        )?;
        let to_both = (team.actuator, to_ros);
        return drive(args, sensor, radio, to_both, policy, Some(team.weights));
    }
    let (radio, to_team, live) =
        ipc::connect_without_world(&args.run, args.id, links.as_ref(), until_epoch)?;
    drive(
        args,
        sensor,
        radio,
        (to_team, to_ros),
        policy,
        Some(Box::new(live)),
    )
}

/// Plays robot `args.id`'s sensor log `path`: on the team clock if one is given, else back
/// to back with the actions on stdout. A log without a valid line of this robot is refused
/// before anything starts.
pub(super) fn replay(
    args: &RobotArgs,
    path: &std::path::Path,
    policy: Box<dyn Policy>,
) -> Result<RunSummary, NodeError> {
    let unreadable = |source| NodeError::Replay {
        path: path.to_owned(),
        source,
    };
    if args.record_sensors.as_deref() == Some(path) {
        return Err(NodeError::Arguments(
            "--record-sensors would overwrite the --replay log it reads",
        ));
    }
    if args.hosts > 1 {
        return Err(NodeError::Arguments(
            "--replay runs on one host's iceoryx2: --hosts must be 1",
        ));
    }
    if crate::sensor::log::valid_lines(path, args.id).map_err(unreadable)? == 0 {
        return Err(NodeError::EmptyReplay {
            path: path.to_owned(),
            robot: args.id,
        });
    }
    let file = std::fs::File::open(path).map_err(unreadable)?;
    let sensor = ReplaySensor::new(args.id, path, std::io::BufReader::new(file));
    let replayed = sensor.pushed_weights();
    match args.clock.clock()? {
        Some(clock) => {
            let until_epoch = until_epoch(&clock);
            let links = links(args, policy.as_ref());
            let (radio, actuator, live) =
                ipc::connect_without_world(&args.run, args.id, links.as_ref(), until_epoch)?;
            let sensor = crate::team_clock::ClockedSensor::new(args.id, sensor, clock);
            // On the team clock the robot also takes live pushes, which name their switch step.
            let weights = Box::new(crate::weights::BothInboxes(replayed, live));
            drive(args, sensor, radio, actuator, policy, Some(weights))
        }
        None => {
            let radio = ipc::connect_radio(&args.run, args.id, None)?;
            let actuator = JsonLinesActuator(std::io::stdout().lock());
            drive(
                args,
                sensor,
                radio,
                actuator,
                policy,
                Some(Box::new(replayed)),
            )
        }
    }
}
