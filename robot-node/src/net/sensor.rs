//! Detections from world-sim on another host, over zenoh: the robot's observation key and
//! the run's control key (stop). The stream ends as `crate::world_link` says; world-sim is
//! alive while its liveliness token is on the network.

use crate::sensor::{Sensed, Sensor, SensorError};
use crate::world_link::{WorldLink, WorldWatch, keep_newest};
use iceoryx2::node::Node;
use std::rc::Rc;
use std::time::{Duration, Instant};
use tracking::{Control, Reading, RobotId};
use wire::zenoh::{Mailbox, control_key, decode, members, observation_key};
use wire::{Ipc, RunName, SIM_NODE};
use zenoh::bytes::ZBytes;

/// Observations queued at most: the newest is used, older ones are skipped anyway.
const QUEUE: usize = 8;

/// world-sim's observations and commands over zenoh, and when it was last seen.
pub struct ZenohSensor {
    link: Link,
    watch: WorldWatch,
}

/// The zenoh subscriptions of the link.
struct Link {
    node: Rc<Node<Ipc>>,
    session: zenoh::Session,
    run: RunName,
    robot: RobotId,
    observations: Mailbox,
    control: Mailbox,
    arrived: Vec<ZBytes>,
}

impl ZenohSensor {
    /// Subscribes robot `robot` to its observations and the run's control; `node` is the
    /// robot's iceoryx2 node on its host, through which termination signals are seen.
    pub(crate) fn new(
        node: Rc<Node<Ipc>>,
        session: zenoh::Session,
        run: &RunName,
        robot: RobotId,
        startup_grace: Duration,
    ) -> Result<ZenohSensor, SensorError> {
        let control = Mailbox::new(&session, &control_key(run), QUEUE)?;
        let observations = Mailbox::new(&session, &observation_key(run, robot), QUEUE)?;
        Ok(ZenohSensor {
            link: Link {
                node,
                session,
                run: run.clone(),
                robot,
                observations,
                control,
                arrived: Vec::new(),
            },
            watch: WorldWatch::new(robot, startup_grace),
        })
    }
}

impl WorldLink for Link {
    fn newest(&mut self) -> Result<Option<Sensed>, SensorError> {
        self.arrived.clear();
        self.observations.take(&mut self.arrived);
        let received = Instant::now();
        let mut newest: Option<Sensed> = None;
        for bytes in &self.arrived {
            let decoded = decode::<Reading>(&bytes.to_bytes(), self.run.id());
            keep_newest(&mut newest, self.robot, decoded, received);
        }
        Ok(newest)
    }

    fn stop_requested(&mut self) -> Result<bool, SensorError> {
        self.arrived.clear();
        self.control.take(&mut self.arrived);
        let mut stop = false;
        for bytes in &self.arrived {
            match decode::<Control>(&bytes.to_bytes(), self.run.id()) {
                Ok(Control::Stop { .. }) => stop = true,
                Err(why) => tracing::warn!(robot = self.robot, "control ignored: {why}"),
            }
        }
        Ok(stop)
    }

    fn terminated(&self) -> Option<i32> {
        wire::termination_signal(&self.node)
    }

    fn world_alive(&mut self) -> bool {
        members(&self.session, &self.run).map_or(true, |m| m.iter().any(|(n, _)| n == SIM_NODE))
    }

    fn wait(&mut self, timeout: Duration) -> Result<(), SensorError> {
        let control = self.control.fd();
        Ok(self
            .observations
            .wait(Instant::now() + timeout, Some(control))?)
    }
}

impl Sensor for ZenohSensor {
    fn next(&mut self) -> Result<Option<Sensed>, SensorError> {
        self.watch.next(&mut self.link)
    }
}
