//! Observations from world-sim: the robot's observation service, its wake-up event, and the
//! run's control service (stop).
//!
//! The sensor ends its stream when world-sim says stop, when a termination signal arrives,
//! or when world-sim's node is no longer alive: a robot never outlives its world by more than
//! a couple of seconds. Liveness is checked only while no observation arrives: the
//! check lists the run's nodes (a file read and parse per node), which a hundred robots doing
//! it all the time would turn into the machine's main load.

use super::{IpcError, port_error};
use crate::sensor::{Sensed, Sensor, SensorError};
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::subscriber::Subscriber;
use std::rc::Rc;
use std::time::{Duration, Instant};
use tracking::{Control, RobotId};
use wire::{
    Ipc, RunName, SIM_NODE, Topic, Wake, WireControl, WireObservation, decode_control,
    decode_observation, live_nodes, open_topic, open_wake,
};

/// The longest single wait, between looks at the stop and termination signals.
const LIVENESS_PERIOD: Duration = Duration::from_millis(200);
/// How long a robot goes without an observation before it checks that world-sim is alive,
/// and how often it checks again: well above a step of a large team on a busy machine.
const SILENCE_BEFORE_CHECK: Duration = Duration::from_secs(1);

pub struct IpcSensor {
    node: Rc<Node<Ipc>>,
    run: RunName,
    robot: RobotId,
    observations: Subscriber<Ipc, WireObservation, ()>,
    control: Subscriber<Ipc, WireControl, ()>,
    wake: Listener<Ipc>,
    started: Instant,
    startup_grace: Duration,
    sim_seen: bool,
    /// The last observation, or the last liveness check, whichever is later.
    last_sign_of_life: Instant,
}

impl IpcSensor {
    pub(crate) fn new(
        node: Rc<Node<Ipc>>,
        run: &RunName,
        robot: RobotId,
        startup_grace: Duration,
    ) -> Result<IpcSensor, IpcError> {
        let control = open_topic::<WireControl>(&node, run, Topic::Control)?
            .subscriber_builder()
            .create()
            .map_err(|e| port_error("subscribe to control", e))?;
        let observations = open_topic::<WireObservation>(&node, run, Topic::Observation(robot))?
            .subscriber_builder()
            .create()
            .map_err(|e| port_error("subscribe to observations", e))?;
        let wake = open_wake(&node, run, Wake::Sensor(robot))?
            .listener_builder()
            .create()
            .map_err(|e| port_error("listen for observations", e))?;
        let now = Instant::now();
        Ok(IpcSensor {
            node,
            run: run.clone(),
            robot,
            observations,
            control,
            wake,
            started: now,
            startup_grace,
            sim_seen: false,
            last_sign_of_life: now,
        })
    }

    fn stop_requested(&self) -> Result<bool, SensorError> {
        let mut stop = false;
        while let Some(sample) = self.control.receive().map_err(transport)? {
            match decode_control(&sample, self.run.id()) {
                Ok(Some(Control::Stop { .. })) => stop = true,
                Ok(None) => tracing::warn!(robot = self.robot, "unknown control ignored"),
                Err(why) => tracing::warn!(robot = self.robot, "control ignored: {why}"),
            }
        }
        Ok(stop)
    }

    /// The newest observation of this run waiting, if any; older ones are skipped.
    fn newest(&mut self) -> Result<Option<Sensed>, SensorError> {
        let mut newest: Option<Sensed> = None;
        while let Some(sample) = self.observations.receive().map_err(transport)? {
            let received = Instant::now();
            let decoded = match decode_observation(&sample, self.run.id()) {
                Ok(decoded) => decoded,
                Err(why) => {
                    tracing::warn!(robot = self.robot, "observation dropped: {why}");
                    continue;
                }
            };
            let observation = decoded.observation;
            for repair in decoded.repairs {
                tracing::warn!(
                    robot = self.robot,
                    step = observation.step,
                    "observation repaired: {repair}"
                );
            }
            if let Some(old) = &newest {
                tracing::warn!(
                    robot = self.robot,
                    step = old.observation.step,
                    "fell behind: step skipped"
                );
            }
            newest = Some(Sensed {
                observation,
                received,
                weights_version: decoded.weights_version,
            });
        }
        Ok(newest)
    }

    /// Whether world-sim should be considered gone.
    fn sim_gone(&mut self) -> bool {
        if self.last_sign_of_life.elapsed() < SILENCE_BEFORE_CHECK {
            return false;
        }
        self.last_sign_of_life = Instant::now();
        let alive = live_nodes(&self.run)
            .map(|names| names.iter().any(|n| n == SIM_NODE))
            .unwrap_or(true);
        if alive {
            self.sim_seen = true;
            return false;
        }
        self.sim_seen || self.started.elapsed() > self.startup_grace
    }
}

fn transport(e: impl std::fmt::Debug) -> SensorError {
    SensorError::Transport(format!("{e:?}"))
}

impl Sensor for IpcSensor {
    fn next(&mut self) -> Result<Option<Sensed>, SensorError> {
        loop {
            if let Some(sensed) = self.newest()? {
                self.sim_seen = true;
                self.last_sign_of_life = sensed.received;
                return Ok(Some(sensed));
            }
            if self.stop_requested()? {
                tracing::info!(robot = self.robot, "world-sim said stop");
                return Ok(None);
            }
            if self.node.wait(Duration::ZERO).is_err() {
                tracing::info!(robot = self.robot, "termination requested");
                return Ok(None);
            }
            if self.sim_gone() {
                tracing::warn!(robot = self.robot, "world-sim is gone");
                return Ok(None);
            }
            self.wake
                .timed_wait(|_| {}, LIVENESS_PERIOD)
                .map_err(transport)?;
        }
    }
}
