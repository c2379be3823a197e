//! The safety stage: what a robot flies, after `tracking::safety`'s rules have seen the
//! policy's choice.
//!
//! The stage sits between [`crate::Policy`] and [`crate::Actuator`] for every policy and
//! sensor. Once the policy has chosen, the robot tells the neighbours within communication
//! range that could come near it where it means to end (its intent, after the geofence),
//! and waits for theirs only if they could let it keep a choice the separation rule would
//! otherwise change: with them it keeps a move that a neighbour could have flown into, if
//! that neighbour does not mean to. Each rule it applies can be turned off for experiments ([`Rules`]); each step
//! it reports which rules decided the primitive ([`tracking::ActionReport::safety`]), and
//! it says so in the log once per run of steps a rule holds the robot.

use crate::neighbourhood::Neighbourhood;
use crate::policy::Decision;
use std::time::Duration;
use tracking::safety::separation::meeting_range;
use tracking::safety::{Fenced, Steering};
use tracking::{
    IntentMessage, NeighbourMessage, Observation, Primitive, RobotConfig, Rule, Rules,
    SafetyConfig, Tag,
};

/// The deadline a decision must meet unless told otherwise: world-sim's default wait for
/// the team's actions (the launcher passes the run's own).
pub const DEFAULT_DECISION_DEADLINE: Duration = Duration::from_millis(1000);

/// A robot's safety layer: the rules it applies, their parameters, and what they did.
pub struct SafetyStage {
    rules: Rules,
    config: SafetyConfig,
    robot: RobotConfig,
    deadline: Duration,
    /// Steps in a row that a rule held the robot, per rule that holds (stale, deadline).
    stale_run: u64,
    late_run: u64,
    /// Whether the robot has decided before: its first decision maps the links to its
    /// neighbours, which world-sim's first deadline allows for, so the deadline rule spares it.
    decided: bool,
    /// Whether the decision being checked is the robot's first.
    first: bool,
}

/// What one step's decision was made from.
pub struct StepFacts<'a> {
    pub obs: &'a Observation,
    /// The step the sensor acquired the reading at.
    pub acquired: u64,
    /// Observation received -> decision made.
    pub elapsed: Duration,
    /// Whether the robot decided alone, its links lost ([`crate::StepTiming::alone`]).
    pub alone: bool,
}

impl SafetyStage {
    /// `rules` with `config`'s parameters, for a robot configured as `robot`, whose
    /// decisions must be made within `deadline` of their reading.
    pub fn new(
        rules: Rules,
        config: SafetyConfig,
        robot: RobotConfig,
        deadline: Duration,
    ) -> SafetyStage {
        let meeting = meeting_range(&robot.geometry, config.min_separation);
        if rules.contains(Rule::Separation)
            && config.min_separation > 0
            && robot.proximity_range < meeting
        {
            tracing::warn!(
                "the proximity range {} is under the {meeting} cells within which robots can \
                 meet this step: separation is not guaranteed",
                robot.proximity_range
            );
        }
        SafetyStage {
            rules,
            config,
            robot,
            deadline,
            stale_run: 0,
            late_run: 0,
            decided: false,
            first: true,
        }
    }

    /// Every rule, with the paper scenario's parameters and the default deadline: what a
    /// robot-node runs unless told otherwise.
    pub fn paper(robot: RobotConfig) -> SafetyStage {
        SafetyStage::new(
            Rules::ALL,
            SafetyConfig::PAPER,
            robot,
            DEFAULT_DECISION_DEADLINE,
        )
    }

    /// No rule applied: the policy's choice goes to the motors as it is.
    pub fn off(robot: RobotConfig) -> SafetyStage {
        SafetyStage::new(Rules::NONE, SafetyConfig::PAPER, robot, Duration::MAX)
    }

    /// The rules this stage applies.
    pub fn rules(&self) -> Rules {
        self.rules
    }

    /// Whether the robot decides alone when its links are lost (the neighbourhood's part of
    /// the rule), and after how many silent steps.
    pub fn lost_link_steps(&self) -> Option<u32> {
        self.rules
            .contains(Rule::LostLinks)
            .then_some(self.config.lost_link_steps)
    }

    /// The primitive to fly for `decision`, and the rules that decided it; the intents are
    /// exchanged through `hood`.
    pub fn check(
        &mut self,
        facts: &StepFacts<'_>,
        decision: &Decision,
        hood: &mut Neighbourhood,
    ) -> (Primitive, Rules) {
        let obs = facts.obs;
        let checking = std::time::Instant::now();
        let (held, fenced) = self.fence(facts, decision);
        let intent = match &fenced {
            Some(fenced) => self.steering().intent(obs, fenced),
            None => IntentMessage {
                step: obs.step,
                sender: obs.robot,
                from: obs.pose,
                endpoint: obs.pose,
            },
        };
        let heard = self.exchange_intents(obs, intent, fenced.as_ref(), hood);
        // Late when the policy decided, or after waiting for intents: not flown either way
        // (the peers checked this robot staying, so staying is safe).
        let elapsed = facts.elapsed + checking.elapsed();
        let late = !held.contains(Rule::Stale) && self.past_deadline(elapsed);
        if hold(&mut self.late_run, late) {
            tracing::warn!(
                robot = obs.robot,
                step = obs.step,
                "decided in {elapsed:?}, past the {:?} deadline: hovering",
                self.deadline
            );
        }
        match fenced {
            _ if late => {
                let mut acted = held;
                acted.insert(Rule::Deadline);
                (Primitive::Stay, acted)
            }
            Some(fenced) => {
                let (primitive, steered) = self.steering().separate(obs, &fenced, &heard);
                (primitive, held | steered)
            }
            None => (Primitive::Stay, held),
        }
    }

    /// Whether a decision `elapsed` after its reading misses the deadline rule (the robot's
    /// first decision, which maps its links, spared).
    fn past_deadline(&self, elapsed: Duration) -> bool {
        self.rules.contains(Rule::Deadline) && !self.first && elapsed > self.deadline
    }

    fn steering(&self) -> Steering<'_> {
        Steering {
            rules: self.rules,
            config: &self.config,
            robot: &self.robot,
        }
    }

    /// Tells `intent` to the robot's peers ([`Steering::intent_peers`]) and, if `fenced`'s
    /// choice needs them, returns theirs. A radio that fails leaves the robot judging its
    /// neighbours by their whole reach, which is always safe.
    fn exchange_intents(
        &self,
        obs: &Observation,
        intent: IntentMessage,
        fenced: Option<&Fenced>,
        hood: &mut Neighbourhood,
    ) -> Vec<IntentMessage> {
        let peers = self.steering().intent_peers(obs);
        if peers.is_empty() {
            return Vec::new();
        }
        let wanted = fenced.is_some_and(|f| self.steering().needs_intents(obs, f, &peers));
        let heard = hood
            .tell(&peers, &NeighbourMessage::Intent(intent))
            .and_then(|()| match wanted {
                true => hood.gather(&peers, Tag::intent(obs.step)),
                false => Ok(Vec::new()),
            });
        match heard {
            Ok(heard) => heard
                .into_iter()
                .filter_map(|m| match m {
                    NeighbourMessage::Intent(i) => Some(i),
                    _ => None,
                })
                .collect(),
            Err(e) => {
                tracing::warn!(robot = obs.robot, step = obs.step, "intents: {e}");
                Vec::new()
            }
        }
    }

    /// The rules that hold the robot in place (stale reading, late decision) and the lost
    /// links it decided with; unless one holds it, `decision` through the geofence.
    fn fence(&mut self, facts: &StepFacts<'_>, decision: &Decision) -> (Rules, Option<Fenced>) {
        let mut acted = Rules::NONE;
        if facts.alone && self.rules.contains(Rule::LostLinks) {
            acted.insert(Rule::LostLinks);
        }
        let step = facts.obs.step;
        let stale = self.rules.contains(Rule::Stale) && self.config.is_stale(facts.acquired, step);
        if hold(&mut self.stale_run, stale) {
            tracing::warn!(
                robot = facts.obs.robot,
                step,
                "the reading was acquired at step {}: stale, hovering until a fresh one",
                facts.acquired
            );
        }
        self.first = !std::mem::replace(&mut self.decided, true);
        let late = !stale && self.past_deadline(facts.elapsed);
        if stale || late {
            acted.insert(if stale { Rule::Stale } else { Rule::Deadline });
            return (acted, None);
        }
        let fenced = self
            .steering()
            .fence(facts.obs, decision.primitive, decision.logits.as_ref());
        (acted, Some(fenced))
    }
}

/// Counts a run of steps a rule holds the robot in `run`; true on the run's first step (the
/// one to say it on).
fn hold(run: &mut u64, holds: bool) -> bool {
    if !holds {
        *run = 0;
        return false;
    }
    *run += 1;
    *run == 1
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;
    use tracking::{Cell, SensedRobot};

    fn facts(obs: &Observation) -> StepFacts<'_> {
        StepFacts {
            obs,
            acquired: obs.step,
            elapsed: Duration::from_millis(1),
            alone: false,
        }
    }

    fn at(x: i32, y: i32) -> Observation {
        Observation {
            step: 4,
            robot: 1,
            pose: Cell::new(x, y),
            ..Observation::default()
        }
    }

    /// A neighbourhood with nobody in it.
    fn hood() -> Neighbourhood {
        let radio = crate::radio::InProcessNet::new().radio(1);
        Neighbourhood::new(Box::new(radio), Duration::from_millis(10))
    }

    fn stage(rules: &str) -> SafetyStage {
        let rules = rules.parse().unwrap();
        SafetyStage::new(
            rules,
            SafetyConfig::PAPER,
            RobotConfig::PAPER,
            Duration::from_millis(100),
        )
    }

    #[test]
    fn a_move_out_of_the_area_becomes_the_best_move_inside() {
        let obs = at(95, 50);
        let logits = [0.0, 0.2, 0.1, 0.3, 0.9];
        let decision = Decision {
            logits: Some(logits),
            ..Decision::of(Primitive::Right)
        };
        let (p, acted) = stage("all").check(&facts(&obs), &decision, &mut hood());
        assert_eq!((p, acted), (Primitive::Left, "geofence".parse().unwrap()));
        let (p, acted) = stage("separation").check(&facts(&obs), &decision, &mut hood());
        assert_eq!((p, acted), (Primitive::Right, Rules::NONE));
    }

    #[test]
    fn a_stale_reading_or_a_late_decision_hovers() {
        let obs = at(50, 50);
        let mut s = stage("all");
        let old = StepFacts {
            acquired: 1,
            ..facts(&obs)
        };
        assert_eq!(
            s.check(&old, &Decision::of(Primitive::Up), &mut hood()),
            (Primitive::Stay, "stale".parse().unwrap())
        );
        let late = StepFacts {
            elapsed: Duration::from_millis(101),
            ..facts(&obs)
        };
        // The first decision was the stale one above: this one is held to the deadline.
        assert_eq!(
            s.check(&late, &Decision::of(Primitive::Up), &mut hood()),
            (Primitive::Stay, "deadline".parse().unwrap())
        );
        let mut first = stage("all");
        let decided = first
            .check(&late, &Decision::of(Primitive::Up), &mut hood())
            .0;
        assert_eq!(
            decided,
            Primitive::Up,
            "a robot's first decision maps its links"
        );
        let mut off = stage("geofence,separation");
        assert_eq!(
            off.check(&old, &Decision::of(Primitive::Up), &mut hood()).0,
            Primitive::Up
        );
    }

    #[test]
    fn a_robot_that_could_fly_onto_this_ones_endpoint_is_kept_clear_of() {
        let mut obs = at(30, 50);
        // Robot 7, 40 cells to the right, could fly left onto the same cell.
        obs.robots.push(SensedRobot {
            id: 7,
            offset: Vector2::new(40.0, 0.0),
        });
        let (p, acted) =
            stage("all").check(&facts(&obs), &Decision::of(Primitive::Right), &mut hood());
        assert_ne!(p, Primitive::Right);
        assert_eq!(acted, "separation".parse().unwrap());
    }
}
