//! Tagged exchanges with the neighbours: send own message, gather theirs by a deadline.
//!
//! Every exchange of a step has a [`Tag`]. A message whose tag is older than the exchange in
//! progress is late and dropped, so an old step never leaks into a newer one; a newer one is
//! kept until its exchange comes. A neighbour that misses one deadline is not waited for
//! again in the same step: a dead or stalled robot costs one deadline per step, not one per
//! hop.
//!
//! A neighbour's first message may come late for a reason of its own: a link opened on the
//! spot, for a robot it had not sensed the step before. Such a miss is counted apart
//! ([`StepTiming::first_contacts_missed`]), once per neighbour and episode; every other miss
//! is a deadline missed.
//!
//! A step's intents ([`tracking::IntentMessage`]) come after the policy's exchanges: every
//! robot tells them ([`Neighbourhood::tell`]), but only a robot whose choice they could
//! change waits for them ([`Neighbourhood::gather`]), so an intent nobody took is dropped
//! with its step and not counted late.
//!
//! On a team clock ([`Neighbourhood::with_team_clock`]) no exchange waits past the slot's
//! exchanges ([`TeamClock::exchanges_end`]): a neighbour that is late (or skipped the slot)
//! costs this robot the rest of its own slot at most, never the next one's, and leaves it
//! time to decide within the slot, so one late robot cannot make its neighbours late in
//! turn.
//!
//! With every link lost (neighbours in range, none heard for several steps in a row), a
//! robot decides alone ([`Neighbourhood::with_lost_links`]): it still sends, takes what has
//! arrived, and waits for no deadline, until it hears a neighbour again. This is the safety
//! layer's lost-links rule; without it each step would wait out one deadline per neighbour.

use crate::radio::{Radio, RadioError};
use crate::team_clock::TeamClock;
use std::collections::HashSet;
use std::time::{Duration, Instant, SystemTime};
use tracking::RobotId;
use tracking::{MessagesSent, NeighbourMessage, Tag};

/// Early messages kept at most; beyond it the oldest are dropped.
const MAX_EARLY: usize = 4096;

/// What communication cost in the current step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepTiming {
    /// Blocked waiting for neighbours.
    pub wait: Duration,
    /// Spent handing messages to the radio.
    pub send: Duration,
    /// Neighbour messages that missed their deadline, first contacts apart.
    pub missed: u32,
    /// Neighbours never heard from whose first expected message missed its deadline.
    pub first_contacts_missed: u32,
    /// Messages dropped because their exchange was over.
    pub late: u32,
    /// Messages handed to the radio.
    pub sent: MessagesSent,
    /// The step was decided alone: no neighbour heard for the lost-links bound, so none was
    /// waited for.
    pub alone: bool,
}

/// A robot's exchanges with its neighbours over a [`Radio`].
pub struct Neighbourhood {
    radio: Box<dyn Radio>,
    hop_deadline: Duration,
    /// Added to the first exchange's deadline of every step.
    first_hop_grace: Duration,
    /// Whether the step in progress has had its first exchange.
    exchanged: bool,
    /// The team clock whose slots bound each step's exchanges, if the team runs on one.
    clock: Option<TeamClock>,
    /// When the step in progress's exchanges end, on a team clock.
    slot_end: Option<Instant>,
    step: u64,
    early: Vec<NeighbourMessage>,
    inbox: Vec<NeighbourMessage>,
    timing: StepTiming,
    dropped: Vec<RobotId>,
    /// The radio's counts when the step began.
    sent_before: MessagesSent,
    /// Neighbours a message has come from, this episode.
    heard: HashSet<RobotId>,
    /// Neighbours never heard from whose first contact has missed once already.
    first_missed: HashSet<RobotId>,
    /// Silent steps in a row after which the robot decides alone (`None`: never).
    lost_after: Option<u32>,
    links: Links,
}

/// Whether the robot hears its neighbours: what the lost-links rule counts.
#[derive(Clone, Copy, Debug, Default)]
struct Links {
    /// Steps in a row in which neighbours were expected and none was heard.
    silent_steps: u32,
    alone: bool,
    /// In the step in progress: a neighbour was expected, one was heard.
    expected: bool,
    heard: bool,
}

impl Neighbourhood {
    /// Exchanges over `radio`, waiting at most `hop_deadline` for each.
    pub fn new(radio: Box<dyn Radio>, hop_deadline: Duration) -> Neighbourhood {
        Neighbourhood {
            radio,
            hop_deadline,
            first_hop_grace: Duration::ZERO,
            exchanged: false,
            clock: None,
            slot_end: None,
            step: 0,
            early: Vec::new(),
            inbox: Vec::new(),
            timing: StepTiming::default(),
            dropped: Vec::new(),
            sent_before: MessagesSent::default(),
            heard: HashSet::new(),
            first_missed: HashSet::new(),
            lost_after: None,
            links: Links::default(),
        }
    }

    /// Decides alone after `steps` steps in a row with neighbours in range and none heard,
    /// until one is heard again (`None`: always waits for the neighbours).
    pub fn with_lost_links(self, steps: Option<u32>) -> Neighbourhood {
        Neighbourhood {
            lost_after: steps,
            ..self
        }
    }

    /// Waits `grace` longer for the first exchange of each step: on a team clock, how far
    /// apart the robots' clocks may be, since a neighbour may begin the step that much later.
    pub fn with_first_hop_grace(self, grace: Duration) -> Neighbourhood {
        Neighbourhood {
            first_hop_grace: grace,
            ..self
        }
    }

    /// On `clock`: the first exchange of a step waits the clock's skew longer (a neighbour
    /// may begin the slot that much later), and no exchange waits past the slot's
    /// exchanges ([`TeamClock::exchanges_end`]).
    pub fn with_team_clock(self, clock: TeamClock) -> Neighbourhood {
        Neighbourhood {
            first_hop_grace: clock.skew(),
            clock: Some(clock),
            ..self
        }
    }

    /// Starts step `step`: forgets older messages and the step's drop-outs and timings.
    pub fn begin_step(&mut self, step: u64) {
        self.count_silence(step);
        self.step = step;
        self.slot_end = self.clock.as_ref().map(|clock| {
            let left = clock
                .exchanges_end(step)
                .and_then(|end| end.duration_since(SystemTime::now()).ok());
            Instant::now() + left.unwrap_or_default()
        });
        self.exchanged = false;
        let before = self.early.iter().filter(|m| counts_late(m)).count();
        self.early.retain(|m| m.tag().step >= step);
        let after = self.early.iter().filter(|m| counts_late(m)).count();
        self.timing = StepTiming {
            late: (before - after) as u32,
            alone: self.links.alone,
            ..StepTiming::default()
        };
        self.dropped.clear();
        self.sent_before = self.radio.sent();
    }

    /// Counts the step that ended in the lost-links rule's run of silent steps, and says
    /// when the robot starts or stops deciding alone.
    fn count_silence(&mut self, next: u64) {
        let links = &mut self.links;
        match (links.expected, links.heard) {
            (true, true) => {
                if links.alone {
                    tracing::info!(
                        step = next,
                        "a neighbour heard again: deciding with the team"
                    );
                }
                links.silent_steps = 0;
                links.alone = false;
            }
            (true, false) => {
                links.silent_steps += 1;
                if let Some(after) = self.lost_after
                    && links.silent_steps >= after
                    && !links.alone
                {
                    tracing::warn!(
                        step = next,
                        "no neighbour heard for {} steps: deciding alone until one is",
                        links.silent_steps
                    );
                    links.alone = true;
                }
            }
            (false, _) => {}
        }
        links.expected = false;
        links.heard = false;
    }

    pub fn timing(&self) -> StepTiming {
        StepTiming {
            sent: self.radio.sent().since(self.sent_before),
            ..self.timing
        }
    }

    /// Sends `message` to `neighbours` and returns their messages of the same tag, in
    /// ascending sender order; neighbours silent by the deadline are missing from it.
    pub fn exchange(
        &mut self,
        neighbours: &[RobotId],
        message: NeighbourMessage,
    ) -> Result<Vec<NeighbourMessage>, RadioError> {
        let tag = message.tag();
        self.tell(neighbours, &message)?;
        self.gather(neighbours, tag)
    }

    /// Sends `message` to `neighbours`, waiting for nothing.
    pub fn tell(
        &mut self,
        neighbours: &[RobotId],
        message: &NeighbourMessage,
    ) -> Result<(), RadioError> {
        let sent = Instant::now();
        self.radio.send(neighbours, message)?;
        self.timing.send += sent.elapsed();
        Ok(())
    }

    /// The messages of tag `tag` from `neighbours`, in ascending sender order, waiting for
    /// them until the hop's deadline; neighbours silent by then are missing from it.
    pub fn gather(
        &mut self,
        neighbours: &[RobotId],
        tag: Tag,
    ) -> Result<Vec<NeighbourMessage>, RadioError> {
        let expected: Vec<RobotId> = neighbours
            .iter()
            .copied()
            .filter(|id| !self.dropped.contains(id))
            .collect();
        let mut got: Vec<NeighbourMessage> = Vec::with_capacity(expected.len());
        let early = std::mem::take(&mut self.early);
        for m in early {
            self.sort(m, tag, &expected, &mut got);
        }
        let grace = match std::mem::replace(&mut self.exchanged, true) {
            false => self.first_hop_grace,
            true => Duration::ZERO,
        };
        let mut deadline = Instant::now() + self.hop_deadline + grace;
        if let Some(end) = self.slot_end {
            deadline = deadline.min(end);
        }
        self.links.expected |= !expected.is_empty();
        if (self.links.alone || Instant::now() >= deadline) && got.len() < expected.len() {
            // Alone, or out of time: what has arrived, without waiting.
            self.receive(Instant::now(), tag, &expected, &mut got)?;
        }
        while !self.links.alone && got.len() < expected.len() {
            let now = Instant::now();
            if now >= deadline {
                break;
            }
            self.receive(deadline, tag, &expected, &mut got)?;
            self.timing.wait += now.elapsed();
        }
        for id in expected {
            if got.iter().any(|m| m.sender() == id) {
                self.heard.insert(id);
                continue;
            }
            tracing::debug!(neighbour = id, ?tag, "missed the hop deadline");
            self.dropped.push(id);
            if !self.heard.contains(&id) && self.first_missed.insert(id) {
                self.timing.first_contacts_missed += 1;
            } else {
                self.timing.missed += 1;
            }
        }
        got.sort_by_key(NeighbourMessage::sender);
        Ok(got)
    }

    /// Takes what the radio has by `deadline` and files each message ([`Self::sort`]).
    fn receive(
        &mut self,
        deadline: Instant,
        tag: Tag,
        expected: &[RobotId],
        got: &mut Vec<NeighbourMessage>,
    ) -> Result<(), RadioError> {
        self.inbox.clear();
        self.radio.receive(deadline, &mut self.inbox)?;
        let inbox = std::mem::take(&mut self.inbox);
        for m in inbox.iter().cloned() {
            self.sort(m, tag, expected, got);
        }
        self.inbox = inbox;
        Ok(())
    }

    /// Files `m` as current (for `tag`), early, or late. Any message from a neighbour, late
    /// or early, shows its link alive: a robot deciding alone, which waits for nobody, may
    /// well hear its neighbours only after their exchange is over.
    fn sort(
        &mut self,
        m: NeighbourMessage,
        tag: Tag,
        expected: &[RobotId],
        got: &mut Vec<NeighbourMessage>,
    ) {
        self.links.heard = true;
        let t = m.tag();
        if t == tag {
            let sender = m.sender();
            if expected.contains(&sender) && !got.iter().any(|g| g.sender() == sender) {
                got.push(m);
            }
        } else if t > tag {
            if self.early.len() == MAX_EARLY {
                self.early.remove(0);
            }
            self.early.push(m);
        } else if counts_late(&m) {
            self.timing.late += 1;
        }
    }
}

/// Whether `m`, dropped because its exchange was over, counts as late: an intent is told
/// to every neighbour and waited for only by those it could help.
fn counts_late(m: &NeighbourMessage) -> bool {
    !matches!(m, NeighbourMessage::Intent(_))
}

#[cfg(test)]
mod tests;
