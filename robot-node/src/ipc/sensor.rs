//! Detections from world-sim: the robot's observation service, its wake-up event, and the
//! run's control service (stop).
//!
//! The stream ends as `crate::world_link` says; world-sim is alive while its node is in the
//! run's node list.

use super::{IpcError, port_error};
use crate::sensor::{Sensed, Sensor, SensorError};
use crate::world_link::{WorldLink, WorldWatch, keep_newest};
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::subscriber::Subscriber;
use std::rc::Rc;
use std::time::{Duration, Instant};
use tracking::{Control, Reading, RobotId};
use wire::{
    Ipc, Message, RunName, SIM_NODE, Topic, Wake, WireControl, WireDetections, live_nodes,
    open_topic, open_wake,
};

/// world-sim's observations and commands over iceoryx2, and when it was last seen.
pub struct IpcSensor {
    link: Link,
    watch: WorldWatch,
}

/// The iceoryx2 ports of the link.
struct Link {
    node: Rc<Node<Ipc>>,
    run: RunName,
    robot: RobotId,
    observations: Subscriber<Ipc, WireDetections, ()>,
    control: Subscriber<Ipc, WireControl, ()>,
    wake: Listener<Ipc>,
}

impl IpcSensor {
    pub(crate) fn new(
        node: Rc<Node<Ipc>>,
        run: &RunName,
        robot: RobotId,
        startup_grace: Duration,
    ) -> Result<IpcSensor, IpcError> {
        let control = open_topic(&node, run, Topic::CONTROL)?
            .subscriber_builder()
            .create()
            .map_err(|e| port_error("subscribe to control", e))?;
        let observations = open_topic(&node, run, Topic::observation(robot))?
            .subscriber_builder()
            .create()
            .map_err(|e| port_error("subscribe to observations", e))?;
        let wake = open_wake(&node, run, Wake::Sensor(robot))?
            .listener_builder()
            .create()
            .map_err(|e| port_error("listen for observations", e))?;
        Ok(IpcSensor {
            link: Link {
                node,
                run: run.clone(),
                robot,
                observations,
                control,
                wake,
            },
            watch: WorldWatch::new(robot, startup_grace),
        })
    }
}

fn transport(what: &'static str) -> impl FnOnce(iceoryx2::port::ReceiveError) -> SensorError {
    move |e| SensorError::Transport(wire::iceoryx(what, e))
}

impl WorldLink for Link {
    fn stop_requested(&mut self) -> Result<bool, SensorError> {
        let mut stop = false;
        while let Some(sample) = self
            .control
            .receive()
            .map_err(transport("receive control"))?
        {
            match Control::from_payload(&sample, self.run.id()) {
                Ok(Control::Stop { .. }) => stop = true,
                Err(why) => tracing::warn!(robot = self.robot, "control ignored: {why}"),
            }
        }
        Ok(stop)
    }

    fn newest(&mut self) -> Result<Option<Sensed>, SensorError> {
        let mut newest: Option<Sensed> = None;
        while let Some(sample) = self
            .observations
            .receive()
            .map_err(transport("receive detections"))?
        {
            let received = Instant::now();
            let decoded = Reading::from_payload(&sample, self.run.id());
            keep_newest(&mut newest, self.robot, decoded, received);
        }
        Ok(newest)
    }

    fn terminated(&self) -> Option<i32> {
        wire::termination_signal(&self.node)
    }

    fn world_alive(&mut self) -> bool {
        live_nodes(&self.run)
            .map(|names| names.iter().any(|n| n == SIM_NODE))
            .unwrap_or(true)
    }

    fn wait(&mut self, timeout: Duration) -> Result<(), SensorError> {
        Ok(wire::wait_for_wake(
            &self.wake,
            timeout,
            "wait for detections",
        )?)
    }
}

impl Sensor for IpcSensor {
    fn next(&mut self) -> Result<Option<Sensed>, SensorError> {
        self.watch.next(&mut self.link)
    }
}
