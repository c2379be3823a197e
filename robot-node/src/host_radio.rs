//! The radio of a robot in a team spread over hosts: iceoryx2 to the robots of its own host,
//! zenoh to the others.
//!
//! One thread waits on both transports at once: the zenoh inbox signals an eventfd, the
//! neighbours of the robot's host ring its [`wire::RadioWakes`], and one `ppoll` covers the
//! two (see `wire::zenoh::Mailbox`).

use crate::ipc::IpcRadio;
use crate::net::ZenohRadio;
use crate::radio::{Inbox, Radio, RadioError, receive_until};
use std::time::Instant;
use tracking::{MessagesSent, NeighbourMessage, RobotId};
use wire::Hosts;

/// Robot `me`'s radio: `local` to its host's robots, `remote` to the other hosts'.
pub struct HostRadio {
    me: RobotId,
    hosts: Hosts,
    local: IpcRadio,
    remote: ZenohRadio,
    /// Scratch lists of the robots on this host and on others.
    split: (Vec<RobotId>, Vec<RobotId>),
}

impl HostRadio {
    pub fn new(me: RobotId, hosts: Hosts, local: IpcRadio, remote: ZenohRadio) -> HostRadio {
        HostRadio {
            me,
            hosts,
            local,
            remote,
            split: (Vec::new(), Vec::new()),
        }
    }

    /// The radio over zenoh, to open links to the other hosts' robots.
    pub fn remote(&mut self) -> &mut ZenohRadio {
        &mut self.remote
    }

    /// The radio over iceoryx2, to open links to this host's robots.
    pub fn local(&mut self) -> &mut IpcRadio {
        &mut self.local
    }

    /// Calls `f` with the local radio and the robots of `robots` on this robot's host, then
    /// with the remote radio and the others.
    fn on_each_side(
        &mut self,
        robots: &[RobotId],
        mut f: impl FnMut(&mut dyn Radio, &[RobotId]) -> Result<(), RadioError>,
    ) -> Result<(), RadioError> {
        let (mut local, mut remote) = std::mem::take(&mut self.split);
        local.clear();
        remote.clear();
        for &j in robots {
            if self.hosts.same_host(self.me, j) {
                local.push(j);
            } else {
                remote.push(j);
            }
        }
        let done = f(&mut self.local, &local).and_then(|()| f(&mut self.remote, &remote));
        self.split = (local, remote);
        done
    }
}

impl Inbox for HostRadio {
    fn take(&mut self, into: &mut Vec<NeighbourMessage>) -> Result<(), RadioError> {
        self.local.clear_wakes()?;
        self.local.drain(into)?;
        self.remote.drain(into);
        Ok(())
    }

    fn wait(&mut self, deadline: Instant) -> Result<(), RadioError> {
        self.remote.wait_or(deadline, Some(self.local.wake_fd()))
    }
}

impl Radio for HostRadio {
    fn send(&mut self, to: &[RobotId], message: &NeighbourMessage) -> Result<(), RadioError> {
        self.on_each_side(to, |radio, to| radio.send(to, message))
    }

    fn receive(
        &mut self,
        deadline: Instant,
        into: &mut Vec<NeighbourMessage>,
    ) -> Result<(), RadioError> {
        receive_until(self, deadline, into)
    }

    fn sent(&self) -> MessagesSent {
        let mut sent = self.local.sent();
        sent += self.remote.sent();
        sent
    }
}
