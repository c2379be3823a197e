//! What a robot's sensor does with world-sim whatever the transport (iceoryx2 on its host,
//! zenoh from another): take the newest observation, end the stream when world-sim says stop,
//! when a termination signal arrives or when world-sim is gone, and otherwise wait.
//!
//! Whether world-sim is alive is asked only while no observation arrives: the question costs
//! a file listing (iceoryx2) or a network query (zenoh), which a hundred robots asking all
//! the time would turn into the machine's main load.

use crate::sensor::{Sensed, SensorError};
use std::time::{Duration, Instant};
use tracking::{Reading, RobotId};
use wire::Discarded;

/// The longest single wait, between looks at the stop and termination signals.
pub(crate) const LIVENESS_PERIOD: Duration = Duration::from_millis(200);
/// How long a robot goes without an observation before it asks whether world-sim is alive,
/// and how often it asks again: well above a step of a large team on a busy machine. Every
/// ask reads every node of the host (N robots asking: N^2 reads), so a slow step must not
/// set the whole team asking: at N = 256 on 2 cores, a 1 s threshold turned slow steps into
/// seconds-long storms of asks.
const SILENCE_BEFORE_CHECK: Duration = Duration::from_secs(3);

/// A transport's side of a robot's link to world-sim.
pub(crate) trait WorldLink {
    /// The newest observation waiting, if any; older ones are skipped with a warning.
    fn newest(&mut self) -> Result<Option<Sensed>, SensorError>;
    /// Whether world-sim has said stop.
    fn stop_requested(&mut self) -> Result<bool, SensorError>;
    /// The signal that asked this process to terminate, if one did.
    fn terminated(&self) -> Option<i32>;
    /// Whether world-sim is alive (`true` when the question cannot be answered).
    fn world_alive(&mut self) -> bool;
    /// Blocks until something may have arrived, at most `timeout`.
    fn wait(&mut self, timeout: Duration) -> Result<(), SensorError>;
}

/// Makes `decoded`, received at `received`, robot `robot`'s newest observation: the one it
/// replaces is a step the robot fell behind on and skips, and a discarded one is dropped,
/// both with a warning.
pub(crate) fn keep_newest(
    newest: &mut Option<Sensed>,
    robot: RobotId,
    decoded: Result<Reading, Discarded>,
    received: Instant,
) {
    let reading = match decoded {
        Ok(reading) => reading,
        Err(why) => {
            tracing::warn!(robot, "detections dropped: {why}");
            return;
        }
    };
    if let Some(old) = newest {
        tracing::warn!(
            robot,
            step = old.reading.detections.step,
            "fell behind: step skipped"
        );
    }
    *newest = Some(Sensed::at(reading, received));
}

/// When world-sim was last seen, to tell a slow world from a gone one.
pub(crate) struct WorldWatch {
    robot: RobotId,
    started: Instant,
    startup_grace: Duration,
    seen: bool,
    /// The last observation, or the last liveness check, whichever is later.
    last_sign_of_life: Instant,
}

impl WorldWatch {
    /// A watch for robot `robot`, which waits `startup_grace` for world-sim to appear.
    pub(crate) fn new(robot: RobotId, startup_grace: Duration) -> WorldWatch {
        let now = Instant::now();
        WorldWatch {
            robot,
            started: now,
            startup_grace,
            seen: false,
            last_sign_of_life: now,
        }
    }

    /// Blocks until the next observation; `None` when the stream has ended.
    pub(crate) fn next(
        &mut self,
        link: &mut impl WorldLink,
    ) -> Result<Option<Sensed>, SensorError> {
        loop {
            if let Some(sensed) = link.newest()? {
                self.seen = true;
                self.last_sign_of_life = sensed.received;
                return Ok(Some(sensed));
            }
            if link.stop_requested()? {
                tracing::info!(robot = self.robot, "world-sim said stop");
                return Ok(None);
            }
            if let Some(signal) = link.terminated() {
                tracing::info!(robot = self.robot, signal, "termination requested");
                return Err(SensorError::Stopped { signal });
            }
            if self.world_gone(link) {
                tracing::warn!(robot = self.robot, "world-sim is gone");
                return Ok(None);
            }
            link.wait(LIVENESS_PERIOD)?;
        }
    }

    fn world_gone(&mut self, link: &mut impl WorldLink) -> bool {
        if self.last_sign_of_life.elapsed() < SILENCE_BEFORE_CHECK {
            return false;
        }
        // Before world-sim's first observation only the start-up grace can end the wait:
        // asking would change nothing but the machine's load while a large team starts.
        if !self.seen && self.started.elapsed() <= self.startup_grace {
            return false;
        }
        let alive = link.world_alive();
        self.last_sign_of_life = Instant::now();
        if alive {
            self.seen = true;
            return false;
        }
        self.seen || self.started.elapsed() > self.startup_grace
    }
}
