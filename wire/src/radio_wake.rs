//! A robot's radio wake-ups: a datagram socket per robot, named after its run, host and id
//! in Linux's abstract socket namespace, that any neighbour can ring without setting up a
//! port first.
//!
//! The radio's wake-ups are many-to-many and the pairs change every step: as an iceoryx2
//! event, every pair needs the receiver's event service opened and a notifier created, a
//! third of what opening a link costs (`wire/examples/link_cost.rs`). An iceoryx2 event is
//! itself a Unix datagram to the listener's socket; here the sender addresses the datagram
//! to the receiver's name from one socket of its own, so a new neighbour costs nothing to
//! wake. An abstract name is no file: it goes with the process that bound it, so a dead run
//! leaves nothing behind, and a second process with the same robot id of the same run is
//! refused. Abstract names belong to a network namespace: the robots of one host domain
//! share one, as they share `/dev/shm`.

use crate::error::WireError;
use crate::service::RunName;
use std::io::ErrorKind;
use std::os::fd::{AsRawFd, RawFd};
use std::os::linux::net::SocketAddrExt;
use std::os::unix::net::{SocketAddr, UnixDatagram};
use tracking::RobotId;

/// The abstract name of robot `robot`'s radio wake-ups in `run`'s domain: the prefix of the
/// domain's files, so that two runs, or two hosts of one run, never share a name.
fn name(run: &RunName, robot: RobotId) -> String {
    format!("{}robot-{robot}.wake-radio", run.host_file_prefix())
}

/// The address a neighbour rings to wake robot `robot` of `run`.
pub fn radio_wake_address(run: &RunName, robot: RobotId) -> Result<SocketAddr, WireError> {
    let name = name(run, robot);
    SocketAddr::from_abstract_name(name.as_bytes()).map_err(|source| WireError::Os {
        what: format!("name the radio wake-ups `{name}`"),
        source,
    })
}

/// Robot `robot`'s end: readable while a neighbour's wake-up is pending.
pub struct RadioWakes {
    socket: UnixDatagram,
}

impl RadioWakes {
    /// Binds robot `robot`'s wake-ups in `run`; fails while another process holds them (the
    /// same robot started twice).
    pub fn bind(run: &RunName, robot: RobotId) -> Result<RadioWakes, WireError> {
        let address = radio_wake_address(run, robot)?;
        let socket = UnixDatagram::bind_addr(&address).map_err(|source| WireError::Os {
            what: match source.kind() {
                ErrorKind::AddrInUse => format!(
                    "listen for robot {robot}'s neighbours: run `{run}` already has a live `{}` on this host",
                    crate::robot_node_name(robot)
                ),
                _ => format!("listen for robot {robot}'s neighbours"),
            },
            source,
        })?;
        socket
            .set_nonblocking(true)
            .map_err(|source| WireError::Os {
                what: "make the radio wake-ups non-blocking".to_owned(),
                source,
            })?;
        Ok(RadioWakes { socket })
    }

    /// The descriptor to wait on (see [`crate::wait_readable`]).
    pub fn fd(&self) -> RawFd {
        self.socket.as_raw_fd()
    }

    /// Consumes the pending wake-ups without blocking.
    pub fn clear(&self) -> Result<(), WireError> {
        let mut byte = [0u8; 1];
        loop {
            match self.socket.recv(&mut byte) {
                Ok(_) => {}
                Err(e) if e.kind() == ErrorKind::WouldBlock => return Ok(()),
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(source) => {
                    return Err(WireError::Os {
                        what: "read the radio wake-ups".to_owned(),
                        source,
                    });
                }
            }
        }
    }
}

/// A robot's socket for ringing its neighbours' [`RadioWakes`].
pub struct RadioWaker {
    socket: UnixDatagram,
}

impl RadioWaker {
    pub fn new() -> Result<RadioWaker, WireError> {
        let socket = UnixDatagram::unbound().map_err(|source| WireError::Os {
            what: "open a socket to wake neighbours".to_owned(),
            source,
        })?;
        socket
            .set_nonblocking(true)
            .map_err(|source| WireError::Os {
                what: "make the neighbour waker non-blocking".to_owned(),
                source,
            })?;
        Ok(RadioWaker { socket })
    }

    /// Wakes the robot listening at `address` (from [`radio_wake_address`]). A robot that is
    /// gone, or whose wake-ups are already pending in a full queue, is not an error: the
    /// first has nothing to wake, the second will look at its inboxes anyway.
    pub fn wake(&self, address: &SocketAddr) -> Result<(), std::io::Error> {
        match self.socket.send_to_addr(&[1], address) {
            Ok(_) => Ok(()),
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock | ErrorKind::ConnectionRefused | ErrorKind::NotFound
                ) =>
            {
                Ok(())
            }
            Err(e) => Err(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wait_readable;
    use std::time::{Duration, Instant};

    fn run() -> RunName {
        RunName::new(&format!("radiowake{}", std::process::id())).expect("a valid run name")
    }

    fn pending(wakes: &RadioWakes) -> bool {
        let mut fds = [libc::pollfd {
            fd: wakes.fd(),
            events: libc::POLLIN,
            revents: 0,
        }];
        // SAFETY: `fds` is valid for the call; a zero timeout does not block.
        unsafe { libc::poll(fds.as_mut_ptr(), 1, 0) == 1 }
    }

    #[test]
    fn a_ring_wakes_only_the_robot_rung_until_cleared() {
        let run = run();
        let (three, four) = (
            RadioWakes::bind(&run, 3).expect("bind robot 3"),
            RadioWakes::bind(&run, 4).expect("bind robot 4"),
        );
        let waker = RadioWaker::new().expect("a waker");
        waker
            .wake(&radio_wake_address(&run, 3).expect("an address"))
            .expect("ring robot 3");
        waker
            .wake(&radio_wake_address(&run, 3).expect("an address"))
            .expect("ring robot 3 again");
        wait_readable(
            [three.fd()],
            Instant::now() + Duration::from_secs(5),
            "wait",
        )
        .expect("a wait");
        assert!(pending(&three));
        assert!(!pending(&four));
        three.clear().expect("clear");
        assert!(!pending(&three));
    }

    #[test]
    fn the_same_robot_cannot_listen_twice_and_a_gone_robot_is_no_error() {
        let run = run().on_host(1);
        let first = RadioWakes::bind(&run, 7).expect("bind robot 7");
        let again = RadioWakes::bind(&run, 7).err().expect("robot 7 is taken");
        assert!(again.to_string().contains("live `robot-7`"), "{again}");
        drop(first);
        let waker = RadioWaker::new().expect("a waker");
        waker
            .wake(&radio_wake_address(&run, 7).expect("an address"))
            .expect("ringing a robot that is gone is no error");
        RadioWakes::bind(&run, 7).expect("robot 7 is free again once its process let go");
    }

    #[test]
    fn hosts_of_one_run_do_not_share_wake_ups() {
        let run = run();
        let _host0 = RadioWakes::bind(&run.on_host(2), 1).expect("robot 1 on host 2");
        let _host1 = RadioWakes::bind(&run.on_host(3), 1).expect("robot 1 on host 3");
    }
}
