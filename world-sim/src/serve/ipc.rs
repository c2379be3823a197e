//! The robot processes of world-sim's host, over iceoryx2: per robot an observation
//! publisher and a notifier on its sensor's wake-up event; one action subscriber woken by the
//! robots; one control publisher for stop.

use super::wake_gate::WakeGate;
use super::{ActionInbox, Received, ServeError, Team, collect_until, port_error};
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::PortFactory;
use std::time::{Duration, Instant};
use tracking::{ActionReport, Control, Detections, MessagesSent, RobotId};
use wire::{
    EventService, Ipc, Message, PubSub, RunName, SIM_NODE, TeamBundle, Topic, Wake, WireAction,
    WireControl, WireDetections, detections_payload, live_nodes, open_topic, open_wake,
};

/// Poll period while waiting for robots to connect (start-up only).
const READY_POLL: Duration = Duration::from_millis(10);

struct RobotPorts {
    id: RobotId,
    observation_service: PubSub<WireDetections>,
    wake_service: EventService,
    observations: Publisher<Ipc, WireDetections, ()>,
    wake: Notifier<Ipc>,
}

pub struct IpcTeam {
    run_id: u64,
    node: Node<Ipc>,
    robots: Vec<RobotPorts>,
    /// `robots`' index of each robot id, `None` for a robot of another host.
    slot_of: Vec<Option<usize>>,
    gate: WakeGate,
    actions: Subscriber<Ipc, WireAction, ()>,
    wake: Listener<Ipc>,
    control: Publisher<Ipc, WireControl, ()>,
    scratch: Box<WireDetections>,
    sent: MessagesSent,
    bundle: TeamBundle,
}

impl IpcTeam {
    /// Creates world-sim's node and ports for the robots `robots` of `run` (those of its
    /// host), woken through a [`WakeGate`] of `wake_limit`; refuses a run that already has
    /// a live world-sim.
    pub fn open(run: &RunName, robots: &[RobotId], wake_limit: u32) -> Result<IpcTeam, ServeError> {
        if live_nodes(run)?.iter().any(|n| n == SIM_NODE) {
            return Err(ServeError::AlreadyServed(run.to_string()));
        }
        let node = run.node(SIM_NODE)?;
        // The first look arms iceoryx2's handler of SIGINT and SIGTERM: from here on either
        // signal ends the episode after the step in progress (see `Team::terminated`),
        // with the record whole and the run's files removed, instead of killing the process.
        let _ = wire::termination_signal(&node);
        let actions = open_topic(&node, run, Topic::ACTION)?
            .subscriber_builder()
            .create()
            .map_err(|e| port_error("subscribe to actions", e))?;
        let wake = open_wake(&node, run, Wake::Sim)?
            .listener_builder()
            .create()
            .map_err(|e| port_error("listen for actions", e))?;
        let control = open_topic(&node, run, Topic::CONTROL)?
            .publisher_builder()
            .create()
            .map_err(|e| port_error("publish control", e))?;
        let robots = robots
            .iter()
            .map(|&i| {
                let observation_service = open_topic(&node, run, Topic::observation(i))?;
                let observations = observation_service
                    .publisher_builder()
                    .create()
                    .map_err(|e| port_error("publish observations", e))?;
                let wake_service = open_wake(&node, run, Wake::Sensor(i))?;
                let wake = wake_service
                    .notifier_builder()
                    .create()
                    .map_err(|e| port_error("create a robot notifier", e))?;
                Ok(RobotPorts {
                    id: i,
                    observation_service,
                    wake_service,
                    observations,
                    wake,
                })
            })
            .collect::<Result<Vec<_>, ServeError>>()?;
        let bundle = TeamBundle::open(&node, run)?;
        let mut slot_of = vec![None; robots.iter().map(|r| r.id as usize + 1).max().unwrap_or(0)];
        for (slot, r) in robots.iter().enumerate() {
            slot_of[r.id as usize] = Some(slot);
        }
        Ok(IpcTeam {
            slot_of,
            gate: WakeGate::new(wake_limit as usize),
            run_id: run.id(),
            bundle,
            node,
            robots,
            actions,
            wake,
            control,
            scratch: Box::default(),
            sent: MessagesSent::default(),
        })
    }

    /// Waits until every robot listens for its observations, at most `timeout`; returns the
    /// robots still absent. A robot creates that listener last, once all its ports exist.
    pub fn wait_ready(&self, timeout: Duration) -> Vec<u32> {
        let start = Instant::now();
        loop {
            let absent = self.absent();
            if absent.is_empty() || start.elapsed() >= timeout {
                return absent;
            }
            std::thread::sleep(READY_POLL);
        }
    }

    /// The robots not listening for their observations yet.
    pub(crate) fn absent(&self) -> Vec<RobotId> {
        self.robots
            .iter()
            .filter(|r| {
                r.observation_service
                    .dynamic_config()
                    .number_of_subscribers()
                    == 0
                    || r.wake_service.dynamic_config().number_of_listeners() == 0
            })
            .map(|r| r.id)
            .collect()
    }

    /// The descriptor readable while a robot's wake-up is pending.
    pub(crate) fn wake_fd(&self) -> std::os::fd::RawFd {
        wire::listener_fd(&self.wake)
    }

    /// The latest time to look for actions again when waiting until `deadline`: sooner
    /// while robots wait to be woken.
    pub(crate) fn wait_until(&self, deadline: Instant) -> Instant {
        self.gate.wait_until(deadline)
    }

    /// Wakes the sensors of `robots` (robots of this host).
    fn wake(&self, robots: &[RobotId]) {
        for &id in robots {
            if let Some(&Some(slot)) = self.slot_of.get(id as usize)
                && let Err(e) = self.robots[slot].wake.notify()
            {
                tracing::warn!(robot = id, "could not wake: {e:?}");
            }
        }
    }

    /// Consumes pending wake-ups without blocking.
    pub(crate) fn clear_wakes(&self) -> Result<(), ServeError> {
        wire::clear_wakes(&self.wake, "wait for actions").map_err(ServeError::Wire)
    }
}

/// What [`file_action`] did with an action.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Filed {
    /// Of an earlier step.
    Late,
    /// Filed into its robot's empty slot.
    Taken,
    /// A second answer, or of a robot outside the team.
    Ignored,
}

/// Files `received` into its robot's slot if it is of `step` and the slot is empty.
pub(crate) fn file_action(
    step: u64,
    received: Received,
    actions: &mut [Option<Received>],
) -> Filed {
    if received.action.step != step {
        return Filed::Late;
    }
    match actions.get_mut(received.action.robot as usize) {
        Some(slot @ None) => {
            *slot = Some(received);
            Filed::Taken
        }
        _ => Filed::Ignored,
    }
}

impl ActionInbox for IpcTeam {
    fn take_actions(
        &mut self,
        step: u64,
        actions: &mut [Option<Received>],
    ) -> Result<u32, ServeError> {
        let mut late = 0;
        let mut wake = Vec::new();
        while let Some(sample) = self
            .actions
            .receive()
            .map_err(|e| port_error("receive actions", e))?
        {
            let at = Instant::now();
            self.sent.local += 1;
            let action = match ActionReport::from_payload(&sample, self.run_id) {
                Ok(action) => action,
                Err(why) => {
                    tracing::warn!("action dropped: {why}");
                    continue;
                }
            };
            match file_action(step, Received { action, at }, actions) {
                Filed::Late => late += 1,
                Filed::Taken => wake.extend(self.gate.answered()),
                Filed::Ignored => {}
            }
        }
        wake.extend(self.gate.stalled(Instant::now()));
        self.wake(&wake);
        Ok(late)
    }

    fn wait(&mut self, deadline: Instant) -> Result<(), ServeError> {
        let left = self
            .wait_until(deadline)
            .saturating_duration_since(Instant::now());
        wire::wait_for_wake(&self.wake, left, "wait for actions").map_err(ServeError::Wire)
    }
}

impl Team for IpcTeam {
    fn terminated(&self) -> Option<i32> {
        wire::termination_signal(&self.node)
    }

    fn observe(
        &mut self,
        _step: u64,
        weights_version: u32,
        detections: &[Detections],
        groups: &[Vec<RobotId>],
    ) -> Result<(), ServeError> {
        self.bundle.step(weights_version)?;
        let here = |id: &RobotId| matches!(self.slot_of.get(*id as usize), Some(Some(_)));
        let groups: Vec<Vec<RobotId>> = groups
            .iter()
            .map(|g| g.iter().copied().filter(here).collect::<Vec<_>>())
            .filter(|g| !g.is_empty())
            .collect();
        for &id in groups.iter().flatten() {
            let (Some(&Some(slot)), Some(obs)) =
                (self.slot_of.get(id as usize), detections.get(id as usize))
            else {
                continue;
            };
            let ports = &self.robots[slot];
            let repairs = detections_payload(obs, weights_version, self.run_id, &mut self.scratch);
            for repair in repairs {
                tracing::warn!(
                    robot = obs.robot,
                    step = obs.step,
                    "detections clipped: {repair}"
                );
            }
            ports
                .observations
                .send_copy(*self.scratch)
                .map_err(|e| port_error("publish an observation", e))?;
            self.sent.local += 1;
        }
        let wake = self.gate.start(groups);
        self.wake(&wake);
        Ok(())
    }

    fn collect(
        &mut self,
        step: u64,
        deadline: Instant,
        actions: &mut [Option<Received>],
    ) -> Result<u32, ServeError> {
        collect_until(self, step, deadline, actions)
    }

    fn stop(&mut self, last_step: u64) -> Result<(), ServeError> {
        self.control
            .send_copy(Control::Stop { last_step }.payload(self.run_id))
            .map_err(|e| port_error("publish stop", e))?;
        for ports in &self.robots {
            if let Err(e) = ports.wake.notify() {
                tracing::warn!("could not wake a robot for stop: {e:?}");
            }
        }
        Ok(())
    }

    fn messages(&self) -> MessagesSent {
        self.sent
    }
}
