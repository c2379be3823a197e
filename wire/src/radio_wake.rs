//! A robot's radio wake-ups: a datagram socket per robot, named after its run, host and id
//! in Linux's abstract socket namespace, that a neighbour rings without opening an iceoryx2
//! port.
//!
//! The radio's wake-ups are many-to-many and the pairs change every step: as an iceoryx2
//! event, every pair needs the receiver's event service opened and a notifier created, a
//! third of what opening a link cost (`wire/examples/link_cost.rs`). An iceoryx2 event is
//! itself a Unix datagram to the listener's socket; here a sender keeps one unbound socket
//! per neighbour ([`RadioWaker`]) and addresses the datagram to the neighbour's name, which
//! costs a `socket` call. One socket per neighbour, not one for all: the datagrams waiting
//! in a receiver's queue count against the sender's buffer, so a neighbour that stopped
//! reading must not fill the buffer that wakes the others.
//!
//! An abstract name is no file: it goes with the process that bound it, so a dead run
//! leaves nothing behind, and a second process with the same robot id of the same run is
//! refused. Abstract names belong to a network namespace (the robots of one host domain
//! share one, as they share `/dev/shm`) and carry no permissions: any local process could
//! take a run's name first, as it could create the run's files in `/dev/shm`.
//!
//! A robot rings only a neighbour that may sleep: each robot of a host domain has a
//! doorbell word in one shared file ([`crate::doorbells`]). A robot arms its own before it
//! looks at its inboxes ([`RadioWakes::arm`]); a sender, after its message is in the inbox,
//! rings only if it is the first to find the doorbell armed ([`RadioWaker::wake`]).
//! Neighbours that post while the robot waits for a core then cost one datagram, not one
//! each, and the robot reads one wake-up, not one per message.

use crate::doorbells::Doorbells;
use crate::error::{WireError, os};
use crate::service::RunName;
use std::io::ErrorKind;
use std::os::fd::{AsRawFd, RawFd};
use std::os::linux::net::SocketAddrExt;
use std::os::unix::net::{SocketAddr, UnixDatagram};
use std::sync::Arc;
use tracking::RobotId;

/// The address of robot `robot`'s radio wake-ups in `run`'s host domain: named with the
/// prefix of the domain's files, so that two runs, or two hosts of one run, never share one.
fn address(run: &RunName, robot: RobotId) -> Result<SocketAddr, WireError> {
    let name = format!("{}robot-{robot}.wake-radio", run.host_file_prefix());
    SocketAddr::from_abstract_name(name.as_bytes())
        .map_err(os(format!("name the radio wake-ups `{name}`")))
}

/// Robot `robot`'s end: readable while a neighbour's wake-up is pending.
pub struct RadioWakes {
    socket: UnixDatagram,
    doorbells: Arc<Doorbells>,
    run: RunName,
    robot: RobotId,
}

impl RadioWakes {
    /// Binds robot `robot`'s wake-ups in `run`; fails while another process holds them (the
    /// same robot started twice).
    pub fn bind(run: &RunName, robot: RobotId) -> Result<RadioWakes, WireError> {
        let socket = UnixDatagram::bind_addr(&address(run, robot)?).map_err(|source| {
            let what = match source.kind() {
                ErrorKind::AddrInUse => format!(
                    "listen for robot {robot}'s neighbours: run `{run}` already has a live `{}` on this host",
                    crate::robot_node_name(robot)
                ),
                _ => format!("listen for robot {robot}'s neighbours"),
            };
            WireError::Os { what, source }
        })?;
        socket
            .set_nonblocking(true)
            .map_err(os("make the radio wake-ups non-blocking"))?;
        Ok(RadioWakes {
            socket,
            doorbells: Doorbells::open(run)?,
            run: run.clone(),
            robot,
        })
    }

    /// Arms this robot's doorbell: the next neighbour to send it a message rings it. Call
    /// it before looking at the inboxes, so that a message those looks miss still rings.
    pub fn arm(&self) {
        self.doorbells.arm(self.robot);
    }

    /// A waker of robot `robot` of this run and host domain, whether or not that robot
    /// listens yet.
    pub fn waker(&self, robot: RobotId) -> Result<RadioWaker, WireError> {
        let socket = UnixDatagram::unbound().map_err(os("open a socket to wake a neighbour"))?;
        socket
            .set_nonblocking(true)
            .map_err(os("make a neighbour's waker non-blocking"))?;
        Ok(RadioWaker {
            socket,
            to: address(&self.run, robot)?,
            doorbells: Arc::clone(&self.doorbells),
            robot,
        })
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
                Err(source) => return Err(os("read the radio wake-ups")(source)),
            }
        }
    }
}

/// A robot's way to wake one neighbour ([`RadioWakes::waker`]): its own unbound socket,
/// the neighbour's address and its doorbell.
pub struct RadioWaker {
    socket: UnixDatagram,
    to: SocketAddr,
    doorbells: Arc<Doorbells>,
    robot: RobotId,
}

impl RadioWaker {
    /// Wakes the neighbour if its doorbell is armed; call it once the message is in the
    /// neighbour's inbox. One that is not listening (gone, or not started yet) is not an
    /// error, nor is a full queue: the first has nothing to wake, the second has wake-ups
    /// pending and will look at its inboxes anyway.
    pub fn wake(&self) -> Result<(), WireError> {
        if !self.doorbells.answer(self.robot) {
            return Ok(());
        }
        match self.socket.send_to_addr(&[1], &self.to) {
            Ok(_) => Ok(()),
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock | ErrorKind::ConnectionRefused | ErrorKind::NotFound
                ) =>
            {
                Ok(())
            }
            Err(source) => {
                // Nothing rang: leave the doorbell armed for the next message.
                self.doorbells.arm(self.robot);
                Err(os(format!("wake robot {}", self.robot))(source))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{cleanup_run, wait_readable};
    use std::time::{Duration, Instant};

    /// A run of its own for each test, its doorbell files removed at the end.
    struct TestRun(RunName);

    impl TestRun {
        fn new(test: &str) -> TestRun {
            let name = format!("radiowake{test}{}", std::process::id());
            TestRun(RunName::new(&name).expect("a valid run name"))
        }
    }

    impl Drop for TestRun {
        fn drop(&mut self) {
            cleanup_run(&self.0).expect("the test run's files removed");
        }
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
        let run = TestRun::new("only");
        let (three, four) = (
            RadioWakes::bind(&run.0, 3).expect("bind robot 3"),
            RadioWakes::bind(&run.0, 4).expect("bind robot 4"),
        );
        three.arm();
        four.arm();
        let waker = four.waker(3).expect("a waker");
        waker.wake().expect("ring robot 3");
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
    fn a_doorbell_rings_once_until_it_is_armed_again() {
        let run = TestRun::new("once");
        let (one, two) = (
            RadioWakes::bind(&run.0, 1).expect("bind robot 1"),
            RadioWakes::bind(&run.0, 2).expect("bind robot 2"),
        );
        let to_one = two.waker(1).expect("a waker");
        to_one.wake().expect("ring a robot that never armed");
        assert!(!pending(&one), "a robot that has not armed is not rung");
        one.arm();
        for _ in 0..5 {
            to_one.wake().expect("ring robot 1");
        }
        let mut byte = [0u8; 1];
        one.socket.recv(&mut byte).expect("one wake-up");
        assert!(!pending(&one), "five messages, one wake-up");
        one.arm();
        to_one.wake().expect("ring robot 1 again");
        assert!(pending(&one), "armed again, rung again");
    }

    #[test]
    fn robots_past_the_doorbells_are_always_rung() {
        let run = TestRun::new("past");
        let far = crate::MAX_ROBOTS as RobotId;
        let (past, near) = (
            RadioWakes::bind(&run.0, far).expect("bind a robot past the file"),
            RadioWakes::bind(&run.0, 0).expect("bind robot 0"),
        );
        let waker = near.waker(far).expect("a waker");
        waker.wake().expect("ring");
        assert!(pending(&past));
    }

    #[test]
    fn the_same_robot_cannot_listen_twice_and_a_gone_robot_is_no_error() {
        let run = TestRun::new("twice");
        let first = RadioWakes::bind(&run.0, 7).expect("bind robot 7");
        let again = RadioWakes::bind(&run.0, 7).err().expect("robot 7 is taken");
        assert!(again.to_string().contains("live `robot-7`"), "{again}");
        first.arm();
        drop(first);
        let other = RadioWakes::bind(&run.0, 8).expect("bind robot 8");
        other
            .waker(7)
            .expect("a waker")
            .wake()
            .expect("ringing a robot that is gone is no error");
        RadioWakes::bind(&run.0, 7).expect("robot 7 is free again once its process let go");
    }

    #[test]
    fn a_neighbour_that_stops_reading_does_not_silence_the_others() {
        let run = TestRun::new("silence");
        let (asleep, awake, sender) = (
            RadioWakes::bind(&run.0, 1).expect("bind robot 1"),
            RadioWakes::bind(&run.0, 2).expect("bind robot 2"),
            RadioWakes::bind(&run.0, 3).expect("bind robot 3"),
        );
        let (to_asleep, to_awake) = (
            sender.waker(1).expect("a waker"),
            sender.waker(2).expect("a waker"),
        );
        // A robot that keeps looking at its inboxes without reading its wake-ups.
        for _ in 0..10_000 {
            asleep.arm();
            to_asleep.wake().expect("a full queue is no error");
        }
        awake.arm();
        to_awake.wake().expect("ring robot 2");
        assert!(pending(&awake), "robot 2 was woken");
    }

    #[test]
    fn hosts_of_one_run_do_not_share_wake_ups_or_doorbells() {
        let run = TestRun::new("hosts");
        let on_two = RadioWakes::bind(&run.0.on_host(2), 1).expect("robot 1 on host 2");
        let on_three = RadioWakes::bind(&run.0.on_host(3), 1).expect("robot 1 on host 3");
        on_two.arm();
        let waker = on_three.waker(1).expect("a waker on host 3");
        waker.wake().expect("ring robot 1 of host 3");
        assert!(!pending(&on_two), "host 2's robot 1 was not rung");
        assert!(!pending(&on_three), "host 3's robot 1 never armed");
    }
}
