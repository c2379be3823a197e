//! The weights rollout: how a pushed bundle becomes the team's without a step that mixes two
//! versions.
//!
//! 1. A coordinator pushes a bundle under a version ([`next_version`]: one above any the team
//!    uses, holds or rejected).
//! 2. Each robot validates it and holds it beside its active weights ([`Staging::offer`]);
//!    its action reports say which version it holds (`staged_version`) or rejected.
//! 3. The process that numbers the steps (world-sim) switches the team at the step after
//!    every robot that answered holds the same newer version ([`TeamSwitch`]); each robot
//!    activates it when told ([`Staging::switch_to`]).
//! 4. The coordinator reads the outcome off the reports ([`push_outcome`]).
//!
//! A robot's side of steps 2 and 3, when it takes a push and which version it decides with
//! at each step, is [`WeightsSchedule`].
//!
//! Versions are numbered from [`INITIAL_VERSION`], the weights every robot starts with;
//! [`NO_VERSION`] means none (no weights at all, nothing staged, nothing rejected).

mod schedule;

pub use schedule::{SwitchPassed, WeightsSchedule};

use crate::{ActionReport, RobotId};

/// The version of the weights a team starts with, in world-sim and in every robot.
pub const INITIAL_VERSION: u32 = 1;
/// No version: a policy without weights, nothing staged, nothing rejected.
pub const NO_VERSION: u32 = 0;

/// A weights bundle as pushed to a team under `version`, not yet validated.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PushedWeights {
    pub version: u32,
    pub bytes: Vec<u8>,
    /// The team key's signature of [`PushedWeights::signed_message`], if the pusher signed.
    pub signature: Option<[u8; 64]>,
    /// The step from which the team decides with this version, for a team without a
    /// process that numbers its steps (on a team clock, a future slot); `None` when world-sim
    /// announces the switch.
    pub switch_at: Option<u64>,
}

impl PushedWeights {
    /// What the team key signs: the bundle, followed by the switch step when the push names
    /// one, so that neither can be changed on the way.
    pub fn signed_message(&self) -> std::borrow::Cow<'_, [u8]> {
        match self.switch_at {
            None => std::borrow::Cow::Borrowed(&self.bytes),
            Some(step) => {
                let mut message = self.bytes.clone();
                message.extend_from_slice(b"switch-at");
                message.extend_from_slice(&step.to_le_bytes());
                std::borrow::Cow::Owned(message)
            }
        }
    }
}

/// Which weights versions a robot holds, as it reports them with every action.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WeightsState {
    /// The version deciding now; [`NO_VERSION`] for a policy without weights.
    pub active: u32,
    /// A validated version waiting for the switch.
    pub staged: u32,
    /// The last version offered and rejected.
    pub rejected: u32,
}

/// Why a robot did not take a version.
#[derive(Debug, PartialEq, Eq, thiserror::Error)]
pub enum RolloutError {
    #[error("version {version} is not newer than the active version {active}")]
    NotNewer { version: u32, active: u32 },
    #[error("version {version} rejected: {reason}")]
    Invalid { version: u32, reason: String },
    #[error(
        "the team switched to weights version {version}, which this robot does not hold (active {active})"
    )]
    NotHeld { version: u32, active: u32 },
}

/// A robot's weights: the active ones, and at most one validated version waiting for the
/// team's switch. `T` is whatever the robot runs (a loaded network).
#[derive(Clone, Debug)]
pub struct Staging<T> {
    active: (u32, T),
    staged: Option<(u32, T)>,
    rejected: u32,
}

impl<T> Staging<T> {
    /// `initial` active as [`INITIAL_VERSION`].
    pub fn new(initial: T) -> Staging<T> {
        Staging {
            active: (INITIAL_VERSION, initial),
            staged: None,
            rejected: NO_VERSION,
        }
    }

    pub fn active(&self) -> &T {
        &self.active.1
    }

    pub fn active_mut(&mut self) -> &mut T {
        &mut self.active.1
    }

    pub fn active_version(&self) -> u32 {
        self.active.0
    }

    /// Offers `version`; `load` validates the bytes and builds what the robot runs. A newer
    /// valid version replaces whatever was staged; the staged version offered again is kept
    /// as it is, unloaded; an invalid one is remembered as rejected, and the active weights
    /// stay in use either way.
    pub fn offer<E: std::fmt::Display>(
        &mut self,
        version: u32,
        load: impl FnOnce() -> Result<T, E>,
    ) -> Result<(), RolloutError> {
        let active = self.active.0;
        if version <= active {
            return Err(RolloutError::NotNewer { version, active });
        }
        // The same push again (sent once more for robots that missed it): already held.
        if self
            .staged
            .as_ref()
            .is_some_and(|(staged, _)| *staged == version)
        {
            return Ok(());
        }
        match load() {
            Ok(loaded) => {
                self.staged = Some((version, loaded));
                Ok(())
            }
            Err(e) => {
                self.rejected = version;
                Err(RolloutError::Invalid {
                    version,
                    reason: e.to_string(),
                })
            }
        }
    }

    /// The team decides with `version` from this step on: activates it if it is staged.
    /// [`NO_VERSION`] (a team that announces none) and the active version change nothing.
    pub fn switch_to(&mut self, version: u32) -> Result<(), RolloutError> {
        if version == NO_VERSION || version == self.active.0 {
            return Ok(());
        }
        match self.staged.take() {
            Some(staged) if staged.0 == version => {
                self.active = staged;
                Ok(())
            }
            other => {
                self.staged = other;
                Err(RolloutError::NotHeld {
                    version,
                    active: self.active.0,
                })
            }
        }
    }

    pub fn state(&self) -> WeightsState {
        WeightsState {
            active: self.active.0,
            staged: self.staged.as_ref().map_or(NO_VERSION, |s| s.0),
            rejected: self.rejected,
        }
    }
}

/// The team's version, as the process that numbers the steps keeps it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TeamSwitch {
    version: u32,
}

impl Default for TeamSwitch {
    fn default() -> TeamSwitch {
        TeamSwitch {
            version: INITIAL_VERSION,
        }
    }
}

impl TeamSwitch {
    /// The version the team decides with.
    pub fn version(&self) -> u32 {
        self.version
    }

    /// Looks at one step's reports (of the robots that answered) and switches the team from
    /// the next step on when every one of them holds the same newer version; returns it
    /// then. A version some robot rejected never becomes complete.
    pub fn update<'a>(
        &mut self,
        reports: impl IntoIterator<Item = &'a ActionReport>,
    ) -> Option<u32> {
        let mut reports = reports.into_iter().peekable();
        let first = reports.peek()?.staged_version;
        if first > self.version && reports.all(|r| r.staged_version == first) {
            self.version = first;
            return Some(first);
        }
        None
    }
}

/// The version a push should use: one above any the team uses, holds or rejected.
pub fn next_version<'a>(reports: impl IntoIterator<Item = &'a ActionReport>) -> u32 {
    reports
        .into_iter()
        .map(|r| {
            r.weights_version
                .max(r.staged_version)
                .max(r.rejected_version)
        })
        .max()
        .unwrap_or(NO_VERSION)
        .max(INITIAL_VERSION)
        + 1
}

/// What became of a push.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PushOutcome {
    /// The team decides with `version` from step `step` on.
    Switched { version: u32, step: u64 },
    /// These robots rejected `version`; the team goes on with its old weights.
    Rejected { version: u32, robots: Vec<RobotId> },
}

/// The outcome of pushing `version`, read off each robot's latest report; `None` while it is
/// not known yet.
pub fn push_outcome<'a>(
    version: u32,
    latest: impl IntoIterator<Item = &'a ActionReport> + Clone,
) -> Option<PushOutcome> {
    let rejected: Vec<RobotId> = latest
        .clone()
        .into_iter()
        .filter(|r| r.rejected_version == version)
        .map(|r| r.robot)
        .collect();
    if !rejected.is_empty() {
        return Some(PushOutcome::Rejected {
            version,
            robots: rejected,
        });
    }
    let mut all = latest.into_iter().peekable();
    all.peek()?;
    let mut step = u64::MAX;
    for r in all {
        if r.weights_version != version {
            return None;
        }
        step = step.min(r.step);
    }
    Some(PushOutcome::Switched { version, step })
}

/// How many of `latest` hold or use `version`.
pub fn holding<'a>(version: u32, latest: impl IntoIterator<Item = &'a ActionReport>) -> usize {
    latest
        .into_iter()
        .filter(|r| r.staged_version == version || r.weights_version == version)
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Primitive;

    fn report(robot: RobotId, step: u64, active: u32, staged: u32, rejected: u32) -> ActionReport {
        ActionReport {
            weights_version: active,
            staged_version: staged,
            rejected_version: rejected,
            ..ActionReport::of(step, robot, Primitive::Stay)
        }
    }

    #[test]
    fn a_robot_stages_then_switches_when_told() {
        let mut s = Staging::new("v1");
        assert_eq!(s.state().active, INITIAL_VERSION);
        assert!(matches!(
            s.offer(1, || Ok::<_, String>("again")),
            Err(RolloutError::NotNewer { .. })
        ));
        assert!(matches!(
            s.offer(3, || Err::<&str, _>("garbage")),
            Err(RolloutError::Invalid { version: 3, .. })
        ));
        s.offer(2, || Ok::<_, String>("v2")).unwrap();
        s.offer(2, || -> Result<&str, String> {
            panic!("a held version loaded again")
        })
        .unwrap();
        assert_eq!(
            s.state(),
            WeightsState {
                active: 1,
                staged: 2,
                rejected: 3
            }
        );
        assert!(matches!(s.switch_to(4), Err(RolloutError::NotHeld { .. })));
        s.switch_to(NO_VERSION).unwrap();
        assert_eq!(*s.active(), "v1");
        s.switch_to(2).unwrap();
        assert_eq!((*s.active(), s.active_version()), ("v2", 2));
        assert_eq!(s.state().staged, NO_VERSION);
    }

    #[test]
    fn the_team_switches_once_every_answering_robot_holds_the_version() {
        let mut team = TeamSwitch::default();
        assert_eq!(team.version(), INITIAL_VERSION);
        assert_eq!(
            team.update(&[report(0, 0, 1, 2, 0), report(1, 0, 1, 0, 0)]),
            None
        );
        assert_eq!(team.update(&[]), None);
        assert_eq!(
            team.update(&[report(0, 1, 1, 2, 0), report(1, 1, 1, 2, 0)]),
            Some(2)
        );
        assert_eq!(team.version(), 2);
        assert_eq!(team.update(&[report(0, 2, 2, 2, 0)]), None);
    }

    #[test]
    fn pushes_get_a_fresh_version_and_an_outcome() {
        assert_eq!(next_version(&[]), INITIAL_VERSION + 1);
        let team = [report(0, 5, 1, 0, 3), report(1, 5, 2, 0, 0)];
        assert_eq!(next_version(&team), 4);
        assert_eq!(push_outcome(4, &team), None);
        assert_eq!(
            push_outcome(3, &team),
            Some(PushOutcome::Rejected {
                version: 3,
                robots: vec![0]
            })
        );
        let switched = [report(0, 7, 4, 0, 0), report(1, 6, 4, 0, 0)];
        assert_eq!(
            push_outcome(4, &switched),
            Some(PushOutcome::Switched {
                version: 4,
                step: 6
            })
        );
        assert_eq!(
            holding(4, &[report(0, 0, 1, 4, 0), report(1, 0, 1, 0, 0)]),
            1
        );
    }
}
