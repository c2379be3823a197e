//! Which robots world-sim wakes, and when, on a host with fewer cores than robots.
//!
//! All robots woken at once queue for the cores in an order the kernel picks, and a robot
//! waiting for a neighbour's message waits behind unrelated robots. The gate wakes the
//! team one group (a connected component of the communication graph) at a time, the next
//! group as soon as fewer than `limit` woken robots are still deciding: robots that talk to
//! each other share the cores, and the cores stay busy. A robot that never answers (dead,
//! or stuck) would hold its place for good, so a gate whose robots are all silent for
//! [`WakeGate::STALL`] wakes everyone left.

use std::time::{Duration, Instant};
use tracking::RobotId;

#[derive(Debug)]
pub(crate) struct WakeGate {
    /// Robots still deciding at most this many before the next group is woken (0: no gate).
    limit: usize,
    groups: Vec<Vec<RobotId>>,
    next: usize,
    deciding: usize,
    /// When a robot last answered or a group was woken.
    progress: Instant,
}

impl WakeGate {
    /// How long woken robots may all be silent before the rest of the team is woken.
    pub(crate) const STALL: Duration = Duration::from_millis(20);

    /// A gate that wakes the next group while fewer than `limit` robots decide; 0 wakes
    /// every group at once.
    pub(crate) fn new(limit: usize) -> WakeGate {
        WakeGate {
            limit,
            groups: Vec::new(),
            next: 0,
            deciding: 0,
            progress: Instant::now(),
        }
    }

    /// Starts a step whose robots are woken in `groups`, in order; returns the robots to
    /// wake now.
    pub(crate) fn start(&mut self, groups: Vec<Vec<RobotId>>) -> Vec<RobotId> {
        self.groups = groups;
        self.next = 0;
        self.deciding = 0;
        self.release(false)
    }

    /// A woken robot answered; returns the robots to wake now.
    pub(crate) fn answered(&mut self) -> Vec<RobotId> {
        self.deciding = self.deciding.saturating_sub(1);
        self.progress = Instant::now();
        self.release(false)
    }

    /// The robots to wake now because the woken ones have been silent since `STALL`
    /// before `now` (all that are left), else none.
    pub(crate) fn stalled(&mut self, now: Instant) -> Vec<RobotId> {
        let stalled = now >= self.progress + Self::STALL;
        self.release(stalled)
    }

    /// The latest time to look at the gate again: `deadline`, or sooner while groups wait.
    pub(crate) fn wait_until(&self, deadline: Instant) -> Instant {
        if self.next < self.groups.len() {
            deadline.min(self.progress + Self::STALL)
        } else {
            deadline
        }
    }

    fn release(&mut self, all: bool) -> Vec<RobotId> {
        let mut wake = Vec::new();
        while let Some(group) = self.groups.get(self.next) {
            if !all && self.limit > 0 && self.deciding >= self.limit {
                break;
            }
            wake.extend_from_slice(group);
            self.deciding += group.len();
            self.next += 1;
        }
        if !wake.is_empty() {
            self.progress = Instant::now();
        }
        wake
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wakes_the_next_group_as_robots_answer() {
        let mut gate = WakeGate::new(2);
        assert_eq!(
            gate.start(vec![vec![3, 1, 4], vec![0], vec![2], vec![5]]),
            [3, 1, 4]
        );
        assert!(gate.answered().is_empty());
        assert_eq!(gate.answered(), [0]);
        assert_eq!(gate.answered(), [2]);
        assert_eq!(gate.answered(), [5]);
        assert!(gate.answered().is_empty());
    }

    #[test]
    fn without_a_limit_every_group_wakes_at_once() {
        let mut gate = WakeGate::new(0);
        assert_eq!(gate.start(vec![vec![1, 0], vec![2], vec![3]]), [1, 0, 2, 3]);
    }

    #[test]
    fn silent_robots_release_everyone_left() {
        let mut gate = WakeGate::new(1);
        let start = Instant::now();
        assert_eq!(gate.start(vec![vec![0], vec![1], vec![2]]), [0]);
        assert!(gate.stalled(start).is_empty());
        assert!(gate.wait_until(start + Duration::from_secs(1)) <= start + 2 * WakeGate::STALL);
        let later = Instant::now() + WakeGate::STALL;
        assert_eq!(gate.stalled(later), [1, 2]);
        assert_eq!(gate.wait_until(later), later);
    }
}
