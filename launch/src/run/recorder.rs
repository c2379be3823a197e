//! The actions of a team without world-sim, as the launcher records them: a line per step
//! with `step`, `actions` (a robot whose action did not arrive is `null`, never a stand-in)
//! and `missing`, plus each robot's decision time, weights version and missed neighbour
//! messages. Fields that need a world (coverage,
//! positions) are absent: there is none.
//!
//! A step's line is written once every robot's action of it is in, or once the slot after
//! it has ended (a robot that late has skipped it); actions that arrive after their step's
//! line are counted as late.
//!
//! With no world-sim, the recorder is also the process that lives as long as the run: it
//! holds the team's weights bundle for robots that join late ([`wire::TeamBundle`]), the
//! version being the newest any robot decided with.

use iceoryx2::port::listener::Listener;
use iceoryx2::port::subscriber::Subscriber;
use robot_node::TeamClock;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, SystemTime};
use tracking::ActionReport;
use tracking::rollout::INITIAL_VERSION;
use wire::zenoh::{Mailbox, ZenohEndpoints, action_key, decode, open_session};
use wire::{Ipc, Message, RECORDER_NODE, RunName, TeamBundle, Topic, Wake, WireAction, WireError};

/// The longest wait for actions between looks at the clock and the stop flag.
const POLL: Duration = Duration::from_millis(5);

/// Actions of other hosts queued at most between two looks: a few steps of a full team.
const REMOTE_QUEUE: usize = 4 * wire::MAX_ROBOTS;

/// One line of the record of a replayed team.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ReplayStep {
    pub step: u64,
    /// Robot `i`'s primitive index, `null` when its action did not arrive.
    pub actions: Vec<Option<u8>>,
    pub missing: u32,
    /// Robot `i`'s decision time in microseconds, `null` when missing.
    pub decision_us: Vec<Option<u64>>,
    /// Robot `i`'s weights version, `null` when missing.
    pub weights_versions: Vec<Option<u32>>,
    /// Robot `i`'s neighbour messages that missed their hop deadline, `null` when missing.
    pub missed: Vec<Option<u32>>,
}

/// What the recorder saw.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RecorderSummary {
    pub steps: u64,
    /// Actions missing from steps after the first.
    pub missing_after_first: u64,
    /// Actions that arrived after their step's line was written.
    pub late: u64,
    /// Every decision time recorded, in microseconds.
    pub decisions_us: Vec<f64>,
}

/// Records the actions a team without world-sim sends, over the run's iceoryx2 action
/// service.
pub struct ActionRecorder {
    run_id: u64,
    robots: usize,
    steps: u64,
    clock: TeamClock,
    path: PathBuf,
    out: std::fs::File,
    _node: iceoryx2::node::Node<Ipc>,
    actions: Subscriber<Ipc, WireAction, ()>,
    /// The actions of robots on other hosts than the first, over zenoh.
    remote: Option<(zenoh::Session, Mailbox)>,
    wake: Listener<Ipc>,
    pending: BTreeMap<u64, Vec<Option<ActionReport>>>,
    next_step: u64,
    summary: RecorderSummary,
    bundle: TeamBundle,
    /// The newest weights version a robot decided with in a written step.
    team_version: u32,
}

/// Why the recorder could not record.
#[derive(Debug, thiserror::Error)]
pub enum RecorderError {
    #[error(transparent)]
    Wire(#[from] WireError),
    #[error("writing the record {}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl ActionRecorder {
    /// Subscribes to run `run`'s actions of `robots` robots over `steps` slots of `clock`,
    /// to be recorded at `path` (replaced); on the zenoh network `network` too, for a team
    /// over several hosts. Created before the robots start, so that no action is sent
    /// before anyone listens.
    pub fn open(
        run: &RunName,
        robots: u32,
        steps: u64,
        clock: TeamClock,
        path: &Path,
        network: Option<&ZenohEndpoints>,
    ) -> Result<ActionRecorder, RecorderError> {
        let remote = match network {
            Some(endpoints) => {
                let session = open_session(endpoints)?;
                let actions = Mailbox::new(&session, &action_key(run), REMOTE_QUEUE)?;
                Some((session, actions))
            }
            None => None,
        };
        let node = run.node(RECORDER_NODE)?;
        let actions = wire::open_topic(&node, run, Topic::ACTION)?
            .subscriber_builder()
            .create()
            .map_err(|e| wire::iceoryx("subscribe to actions", e))?;
        let wake = wire::open_wake(&node, run, Wake::Sim)?
            .listener_builder()
            .create()
            .map_err(|e| wire::iceoryx("listen for actions", e))?;
        let bundle = TeamBundle::open(&node, run)?;
        let out = std::fs::File::create(path).map_err(|source| RecorderError::Write {
            path: path.to_owned(),
            source,
        })?;
        Ok(ActionRecorder {
            run_id: run.id(),
            robots: robots as usize,
            steps,
            clock,
            path: path.to_owned(),
            out,
            _node: node,
            actions,
            remote,
            wake,
            pending: BTreeMap::new(),
            next_step: 0,
            summary: RecorderSummary::default(),
            bundle,
            team_version: INITIAL_VERSION,
        })
    }

    /// Records until every step is written or `stop` is set (the robots have all exited),
    /// then writes what is left.
    pub fn run(mut self, stop: Arc<AtomicBool>) -> Result<RecorderSummary, RecorderError> {
        while self.next_step < self.steps {
            let stopping = stop.load(Ordering::Acquire);
            wire::wait_for_wake(&self.wake, POLL, "wait for actions")?;
            self.take_actions()?;
            self.write_closed_steps(stopping)?;
            self.bundle.step(self.team_version)?;
        }
        Ok(self.summary)
    }

    fn take_actions(&mut self) -> Result<(), RecorderError> {
        let mut received = Vec::new();
        while let Some(sample) = self
            .actions
            .receive()
            .map_err(|e| wire::iceoryx("receive actions", e))?
        {
            received.push(ActionReport::from_payload(&sample, self.run_id));
        }
        if let Some((_, mailbox)) = &self.remote {
            let mut bytes = Vec::new();
            mailbox.take(&mut bytes);
            received.extend(
                bytes
                    .iter()
                    .map(|b| decode::<ActionReport>(&b.to_bytes(), self.run_id)),
            );
        }
        for action in received {
            let action = match action {
                Ok(action) => action,
                Err(why) => {
                    tracing::warn!("action dropped: {why}");
                    continue;
                }
            };
            let robot = action.robot as usize;
            if robot >= self.robots {
                tracing::warn!(robot, "an action of a robot outside the team: dropped");
                continue;
            }
            if action.step < self.next_step {
                self.summary.late += 1;
                continue;
            }
            // Beyond the run (a process of another run's clock on a shared network): never
            // written, so not kept.
            if action.step >= self.steps {
                tracing::debug!(
                    robot,
                    step = action.step,
                    "an action beyond the run: dropped"
                );
                continue;
            }
            // The team's bundle is held for late joiners from its first decision, not from
            // the first step closed with it: a robot respawned in the switch's step finds it.
            self.team_version = self.team_version.max(action.weights_version);
            let slots = self
                .pending
                .entry(action.step)
                .or_insert_with(|| vec![None; self.robots]);
            slots[robot].get_or_insert(action);
        }
        Ok(())
    }

    /// Writes the lines of the steps that are complete or over; all of them when `all`.
    fn write_closed_steps(&mut self, all: bool) -> Result<(), RecorderError> {
        while self.next_step < self.steps {
            let step = self.next_step;
            let complete = self
                .pending
                .get(&step)
                .is_some_and(|slots| slots.iter().all(Option::is_some));
            let now = SystemTime::now();
            let reached = |slot| self.clock.slot_start(slot).is_some_and(|t| now >= t);
            let over = reached(step.saturating_add(2));
            // Stopping, the steps whose slot never began are not the team's: not written.
            let begun = reached(step) || self.pending.contains_key(&step);
            if !(complete || over || (all && begun)) {
                if all {
                    self.next_step = self.steps;
                }
                return Ok(());
            }
            let slots = self
                .pending
                .remove(&step)
                .unwrap_or_else(|| vec![None; self.robots]);
            self.write_step(step, &slots)?;
            self.next_step += 1;
        }
        Ok(())
    }

    fn write_step(
        &mut self,
        step: u64,
        slots: &[Option<ActionReport>],
    ) -> Result<(), RecorderError> {
        let missing = slots.iter().filter(|s| s.is_none()).count() as u32;
        if step > 0 {
            self.summary.missing_after_first += u64::from(missing);
        }
        let line = ReplayStep {
            step,
            actions: slots
                .iter()
                .map(|s| s.map(|a| a.primitive.index() as u8))
                .collect(),
            missing,
            decision_us: slots
                .iter()
                .map(|s| s.map(|a| a.decision.as_micros() as u64))
                .collect(),
            weights_versions: slots.iter().map(|s| s.map(|a| a.weights_version)).collect(),
            missed: slots.iter().map(|s| s.map(|a| a.missed)).collect(),
        };
        self.summary.decisions_us.extend(
            slots
                .iter()
                .flatten()
                .map(|a| a.decision.as_secs_f64() * 1e6),
        );
        self.summary.steps += 1;
        let mut text = serde_json::to_string(&line).expect("a record line serializes");
        text.push('\n');
        self.out
            .write_all(text.as_bytes())
            .map_err(|source| RecorderError::Write {
                path: self.path.clone(),
                source,
            })
    }
}
