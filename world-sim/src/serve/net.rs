//! The robot processes of other hosts than world-sim's, over zenoh: an observation publisher
//! per robot, one action mailbox, one control publisher, and world-sim's presence on the
//! network (a second world-sim of the run is refused).

use super::ipc::{Filed, file_action};
use super::{Received, ServeError};
use std::time::Instant;
use tracking::{ActionReport, Control, Detections, MessagesSent, RobotId};
use wire::zenoh::{
    Mailbox, Presence, action_key, announce, control_key, decode, encode, observation_key,
    payload_bytes,
};
use wire::{RunName, SIM_NODE, WireDetections, WireError, detections_payload};
use zenoh::Wait;
use zenoh::bytes::ZBytes;
use zenoh::pubsub::Publisher;

/// Actions queued at most: a few steps of a large team.
const ACTION_QUEUE: usize = 4096;

fn zenoh_error(what: &str, e: impl std::fmt::Display) -> ServeError {
    ServeError::Wire(wire::zenoh_error(what, e))
}

pub struct ZenohTeam {
    run_id: u64,
    robots: Vec<(RobotId, Publisher<'static>)>,
    actions: Mailbox,
    control: Publisher<'static>,
    arrived: Vec<ZBytes>,
    /// Where each robot's observation is written before it is sent.
    scratch: Box<WireDetections>,
    sent: MessagesSent,
    _presence: Presence,
}

impl ZenohTeam {
    /// Announces world-sim in `run` on `session` and opens the ports for `robots`.
    pub fn open(
        session: &zenoh::Session,
        run: &RunName,
        robots: &[RobotId],
    ) -> Result<ZenohTeam, ServeError> {
        let presence = announce(session, run, SIM_NODE).map_err(|e| match e {
            WireError::NodeTaken { run, .. } => ServeError::AlreadyServed(run),
            other => ServeError::Wire(other),
        })?;
        let actions = Mailbox::new(session, &action_key(run), ACTION_QUEUE)?;
        let control = session
            .declare_publisher(control_key(run))
            .wait()
            .map_err(|e| zenoh_error("declare the control publisher", e))?;
        let robots = robots
            .iter()
            .map(|&i| {
                let publisher = session
                    .declare_publisher(observation_key(run, i))
                    .wait()
                    .map_err(|e| zenoh_error("declare an observation publisher", e))?;
                Ok((i, publisher))
            })
            .collect::<Result<Vec<_>, ServeError>>()?;
        Ok(ZenohTeam {
            run_id: run.id(),
            robots,
            actions,
            control,
            arrived: Vec::new(),
            scratch: Box::default(),
            sent: MessagesSent::default(),
            _presence: presence,
        })
    }

    /// The robots not subscribed to their observations yet (a robot subscribes last, once
    /// all its ports exist).
    pub(crate) fn absent(&self) -> Vec<RobotId> {
        self.robots
            .iter()
            .filter(|(_, p)| !p.matching_status().wait().is_ok_and(|s| s.matching()))
            .map(|&(i, _)| i)
            .collect()
    }

    pub(crate) fn observe(
        &mut self,
        weights_version: u32,
        detections: &[Detections],
    ) -> Result<(), ServeError> {
        for (i, publisher) in &self.robots {
            let Some(obs) = detections.get(*i as usize) else {
                continue;
            };
            self.sent.network += 1;
            let repairs = detections_payload(obs, weights_version, self.run_id, &mut self.scratch);
            for repair in repairs {
                tracing::warn!(robot = i, step = obs.step, "detections clipped: {repair}");
            }
            let bytes = payload_bytes(&*self.scratch);
            self.sent.network_bytes += bytes.len() as u32;
            if let Err(e) = publisher.put(bytes).wait() {
                tracing::warn!(robot = i, "observation lost: {e}");
                self.sent.network_dropped += 1;
            }
        }
        Ok(())
    }

    /// Files the actions of `step` that arrived into `actions`; returns how many of earlier
    /// steps arrived.
    pub(crate) fn take_actions(&mut self, step: u64, actions: &mut [Option<Received>]) -> u32 {
        self.arrived.clear();
        self.actions.take(&mut self.arrived);
        let at = Instant::now();
        let mut late = 0;
        for bytes in &self.arrived {
            self.sent.network += 1;
            self.sent.network_bytes += bytes.len() as u32;
            match decode::<ActionReport>(&bytes.to_bytes(), self.run_id) {
                Ok(action) => {
                    late += u32::from(
                        file_action(step, Received { action, at }, actions) == Filed::Late,
                    )
                }
                Err(why) => tracing::warn!("action dropped: {why}"),
            }
        }
        late
    }

    /// Blocks until an action is queued, `also` is readable or `deadline` passes.
    pub(crate) fn wait(
        &self,
        deadline: Instant,
        also: Option<std::os::fd::RawFd>,
    ) -> Result<(), ServeError> {
        Ok(self.actions.wait(deadline, also)?)
    }

    pub(crate) fn stop(&mut self, last_step: u64) -> Result<(), ServeError> {
        self.control
            .put(encode(&Control::Stop { last_step }, self.run_id).0)
            .wait()
            .map_err(|e| zenoh_error("put stop", e))
    }

    pub(crate) fn messages(&self) -> MessagesSent {
        self.sent
    }
}
