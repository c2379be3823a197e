//! A robot's weights schedule: when it takes pushed weights, which version it decides with
//! at each step, and when it hands a taken bundle over, without I/O (the robot's loop polls
//! its inbox and asks its policy; this says what follows).
//!
//! - Hold: a bundle the policy took is held until the robot decides with its version, then
//!   handed over once ([`WeightsSchedule::adopt`]), so that an inbox can pass the team's
//!   bundle on to robots joining late.
//! - Join: before its first decision a robot takes the push waiting for it (a robot
//!   respawned into a running team is given the team's bundle as it subscribes), so that it
//!   decides with the team's version at once; later pushes are taken after the decision, off
//!   its path ([`WeightsSchedule::joining`]).
//! - Switch: the version announced with the step (world-sim, a replayed log), unless a push
//!   named a newer one from an earlier step on, for a team without world-sim. Versions only
//!   grow, so a live push into a replay switches the team although the log announces the old
//!   one ([`WeightsSchedule::version_at`]).

use super::{NO_VERSION, PushedWeights};

/// A robot's weights schedule (see the module).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct WeightsSchedule {
    /// A version a push said to switch to, and the step it switches at.
    scheduled: Option<(u32, u64)>,
    /// The bundle taken last, until the robot decides with it.
    taken: Option<PushedWeights>,
    /// Whether the robot has made its first decision.
    decided: bool,
}

/// A push taken after the step its switch names: this robot switches a step later than a
/// team that took it in time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "the push's switch step {at} has passed: switching at step {next}, later than a team that took it in time"
)]
pub struct SwitchPassed {
    pub version: u32,
    pub at: u64,
    pub next: u64,
}

impl WeightsSchedule {
    /// Whether pushes are taken before this step's decision: only before the first one, when
    /// the switch step of the team's bundle has passed by design.
    pub fn joining(&self) -> bool {
        !self.decided
    }

    /// The policy was offered `pushed` at `step` and took it (`taken`) or not. A taken
    /// bundle is held, and its switch step, if it names one, scheduled.
    pub fn offered(
        &mut self,
        pushed: &PushedWeights,
        taken: bool,
        step: u64,
    ) -> Result<(), SwitchPassed> {
        if !taken {
            return Ok(());
        }
        self.taken = Some(pushed.clone());
        let Some(at) = pushed.switch_at else {
            return Ok(());
        };
        self.scheduled = Some((pushed.version, at));
        let next = step + 1;
        if self.decided && at < next {
            return Err(SwitchPassed {
                version: pushed.version,
                at,
                next,
            });
        }
        Ok(())
    }

    /// The version to decide with at `step`, where the source announced `announced`.
    pub fn version_at(&self, step: u64, announced: u32) -> u32 {
        let due = self
            .scheduled
            .filter(|&(_, at)| step >= at)
            .map_or(NO_VERSION, |(version, _)| version);
        announced.max(due)
    }

    /// The held bundle, once the robot decides with its version `active`.
    pub fn adopt(&mut self, active: u32) -> Option<PushedWeights> {
        self.taken.take_if(|t| t.version == active)
    }

    /// The robot made a decision.
    pub fn decided(&mut self) {
        self.decided = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn push(version: u32, switch_at: Option<u64>) -> PushedWeights {
        PushedWeights {
            version,
            bytes: vec![1, 2],
            signature: None,
            switch_at,
        }
    }

    #[test]
    fn a_joining_robot_takes_the_teams_switch_as_passed_without_warning() {
        let mut s = WeightsSchedule::default();
        assert!(s.joining());
        assert_eq!(s.offered(&push(3, Some(2)), true, 10), Ok(()));
        assert_eq!(s.version_at(10, 1), 3);
        assert_eq!(s.adopt(1), None);
        assert_eq!(s.adopt(3), Some(push(3, Some(2))));
        assert_eq!(s.adopt(3), None);
        s.decided();
        assert!(!s.joining());
    }

    #[test]
    fn a_later_push_switches_at_its_step_or_says_it_is_late() {
        let mut s = WeightsSchedule::default();
        s.decided();
        assert_eq!(s.offered(&push(2, Some(8)), true, 5), Ok(()));
        assert_eq!((s.version_at(7, 1), s.version_at(8, 1)), (1, 2));
        // Versions only grow: an announced newer version wins, an older one does not.
        assert_eq!((s.version_at(8, 4), s.version_at(9, 0)), (4, 2));
        assert_eq!(
            s.offered(&push(3, Some(5)), true, 5),
            Err(SwitchPassed {
                version: 3,
                at: 5,
                next: 6
            })
        );
        assert_eq!(s.version_at(6, 1), 3);
    }

    #[test]
    fn a_refused_push_changes_nothing_and_an_unscheduled_one_waits_for_the_announcement() {
        let mut s = WeightsSchedule::default();
        assert_eq!(s.offered(&push(2, Some(1)), false, 0), Ok(()));
        assert_eq!((s.version_at(5, 1), s.adopt(2)), (1, None));
        assert_eq!(s.offered(&push(2, None), true, 0), Ok(()));
        assert_eq!(s.version_at(5, 1), 1);
        assert_eq!(s.version_at(5, 2), 2);
        assert!(s.adopt(2).is_some());
    }
}
