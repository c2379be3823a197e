//! A team spread over hosts, as world-sim sees it: the robots of its own host over iceoryx2
//! ([`IpcTeam`]), the others over zenoh ([`ZenohTeam`]). One thread waits for both: the
//! zenoh mailbox's eventfd and the iceoryx2 listener's descriptor in one `ppoll`.

use super::{ActionInbox, IpcTeam, Received, ServeError, Team, ZenohTeam, collect_until};
use std::thread::sleep;
use std::time::{Duration, Instant};
use tracking::{Detections, MessagesSent, RobotId};
use wire::{Hosts, RunName, SIM_HOST};

/// Poll period while waiting for robots to connect (start-up only).
const READY_POLL: Duration = Duration::from_millis(10);

pub struct HostsTeam {
    local: IpcTeam,
    remote: ZenohTeam,
}

impl HostsTeam {
    /// Opens world-sim's ports for a team of `robots` in `run` spread over `hosts`, joined
    /// by `session`; the robots of world-sim's host are woken through a gate of
    /// `wake_limit` ([`IpcTeam::open`]).
    pub fn open(
        session: &zenoh::Session,
        run: &RunName,
        robots: u32,
        hosts: Hosts,
        wake_limit: u32,
    ) -> Result<HostsTeam, ServeError> {
        let (local, remote): (Vec<RobotId>, Vec<RobotId>) =
            (0..robots).partition(|&i| hosts.host_of(i) == SIM_HOST);
        let remote = ZenohTeam::open(session, run, &remote)?;
        let local = IpcTeam::open(&run.on_host(SIM_HOST), &local, wake_limit)?;
        Ok(HostsTeam { local, remote })
    }

    /// Waits until every robot listens for its observations, at most `timeout`; returns the
    /// robots still absent.
    pub fn wait_ready(&self, timeout: Duration) -> Vec<RobotId> {
        let start = Instant::now();
        loop {
            let mut absent = self.local.absent();
            absent.extend(self.remote.absent());
            if absent.is_empty() || start.elapsed() >= timeout {
                absent.sort_unstable();
                return absent;
            }
            sleep(READY_POLL);
        }
    }
}

impl ActionInbox for HostsTeam {
    fn take_actions(
        &mut self,
        step: u64,
        actions: &mut [Option<Received>],
    ) -> Result<u32, ServeError> {
        self.local.clear_wakes()?;
        let late = ActionInbox::take_actions(&mut self.local, step, actions)?;
        Ok(late + self.remote.take_actions(step, actions))
    }

    fn wait(&mut self, deadline: Instant) -> Result<(), ServeError> {
        let until = self.local.wait_until(deadline);
        self.remote.wait(until, Some(self.local.wake_fd()))
    }
}

impl Team for HostsTeam {
    fn observe(
        &mut self,
        step: u64,
        weights_version: u32,
        detections: &[Detections],
        groups: &[Vec<RobotId>],
    ) -> Result<(), ServeError> {
        self.remote.observe(weights_version, detections)?;
        self.local
            .observe(step, weights_version, detections, groups)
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
        let remote = self.remote.stop(last_step);
        self.local.stop(last_step)?;
        remote
    }

    fn terminated(&self) -> Option<i32> {
        self.local.terminated()
    }

    fn messages(&self) -> MessagesSent {
        let mut sent = self.local.messages();
        sent += self.remote.messages();
        sent
    }
}
