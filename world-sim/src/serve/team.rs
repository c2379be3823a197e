//! The robots as world-sim sees them ([`Team`]), and the wait for their actions.

use super::ServeError;
use std::time::Instant;
use tracking::{ActionReport, Detections, MessagesSent, RobotId};

/// An action as world-sim received it.
#[derive(Clone, Copy, Debug)]
pub struct Received {
    pub action: ActionReport,
    pub at: Instant,
}

/// The robots, as world-sim sees them: something to hand observations to and collect
/// actions from.
pub trait Team {
    /// Hands robot `i` its sensor readings `detections[i]` of `step`, at which the team
    /// decides with weights `weights_version`. `groups` holds every robot once, robots that
    /// talk to each other in one group: a team on a host with fewer cores than robots
    /// wakes them group by group, in order.
    fn observe(
        &mut self,
        step: u64,
        weights_version: u32,
        detections: &[Detections],
        groups: &[Vec<RobotId>],
    ) -> Result<(), ServeError>;

    /// Fills `actions[i]` with robot `i`'s action of `step` until all are in or `deadline`;
    /// returns how many actions of earlier steps arrived meanwhile.
    fn collect(
        &mut self,
        step: u64,
        deadline: Instant,
        actions: &mut [Option<Received>],
    ) -> Result<u32, ServeError>;

    /// Tells every robot the episode is over after `last_step`.
    fn stop(&mut self, last_step: u64) -> Result<(), ServeError>;

    /// Observations sent and actions received so far, by transport.
    fn messages(&self) -> MessagesSent {
        MessagesSent::default()
    }

    /// The signal (SIGINT or SIGTERM) that asked world-sim to stop, if one came: the
    /// episode then ends after the step in progress, whole.
    fn terminated(&self) -> Option<i32> {
        None
    }
}

/// Where a team's actions arrive, as [`collect_until`] drives it.
pub(crate) trait ActionInbox {
    /// Files the actions of `step` that have arrived into `actions`, without blocking;
    /// returns how many actions of earlier steps arrived.
    fn take_actions(
        &mut self,
        step: u64,
        actions: &mut [Option<Received>],
    ) -> Result<u32, ServeError>;
    /// Blocks until an action may have arrived, at most until `deadline`.
    fn wait(&mut self, deadline: Instant) -> Result<(), ServeError>;
}

/// [`Team::collect`] over `inbox`: until every robot answered or `deadline`.
pub(crate) fn collect_until(
    inbox: &mut impl ActionInbox,
    step: u64,
    deadline: Instant,
    actions: &mut [Option<Received>],
) -> Result<u32, ServeError> {
    let mut late = 0;
    loop {
        late += inbox.take_actions(step, actions)?;
        if actions.iter().all(Option::is_some) || Instant::now() >= deadline {
            return Ok(late);
        }
        inbox.wait(deadline)?;
    }
}
