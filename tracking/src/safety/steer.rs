//! The geometric rules on one robot's choice: the geofence, then the separation. What the
//! robot runtime flies and what an in-process evaluation scores are these functions; the
//! rules that need a clock (stale readings, the deadline, lost links) are the runtime's.
//!
//! A robot applies them in two halves around the intent exchange: [`Steering::fence`]
//! before it tells its neighbours where it means to end ([`Steering::intent`]), and
//! [`Steering::separate`] with the intents it heard. [`steer_team`] is a whole team doing
//! so with no message lost.

use super::separation::{Nearby, Path, could_meet, meeting_range, separate};
use super::{Rule, Rules, SafetyConfig, keeps_to_geofence, ranking};
use crate::{Cell, IntentMessage, Observation, Primitive, RobotConfig, RobotId};
use std::collections::HashMap;

/// The geometric rules of `rules`, with `config`'s parameters, for robots configured as
/// `robot`.
#[derive(Clone, Copy, Debug)]
pub struct Steering<'a> {
    pub rules: Rules,
    pub config: &'a SafetyConfig,
    pub robot: &'a RobotConfig,
}

/// A robot's choice after the geofence.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fenced {
    /// The moves the robot may fly, most preferred first: never empty, since staying keeps
    /// to any fence.
    preferred: Vec<Primitive>,
    /// [`Rule::Geofence`] if the fence changed the policy's choice.
    acted: Rules,
}

impl Fenced {
    /// The move the robot means to fly unless the separation rule changes it.
    pub fn choice(&self) -> Primitive {
        self.preferred[0]
    }
}

impl Steering<'_> {
    /// `chosen` (with the policy's scores `logits`, if it has them) through the geofence.
    pub fn fence(
        &self,
        obs: &Observation,
        chosen: Primitive,
        logits: Option<&[f32; Primitive::COUNT]>,
    ) -> Fenced {
        let geometry = &self.robot.geometry;
        // Targets covered per primitive rank the moves only of a policy without scores.
        let covered = match logits {
            Some(_) => [0; Primitive::COUNT],
            None => Primitive::ALL.map(|p| obs.targets.iter().filter(|t| t.covered_by(p)).count()),
        };
        let fenced = self.rules.contains(Rule::Geofence);
        let preferred: Vec<Primitive> = ranking(chosen, logits, covered)
            .into_iter()
            .filter(|&p| !fenced || keeps_to_geofence(geometry, self.config, obs.pose, p))
            .collect();
        let mut acted = Rules::NONE;
        if preferred[0] != chosen {
            acted.insert(Rule::Geofence);
        }
        Fenced { preferred, acted }
    }

    /// What robot `obs.robot` tells its neighbours at `obs.step`: where `fenced`'s choice
    /// ends.
    pub fn intent(&self, obs: &Observation, fenced: &Fenced) -> IntentMessage {
        IntentMessage {
            step: obs.step,
            sender: obs.robot,
            from: obs.pose,
            endpoint: self.robot.geometry.destination(obs.pose, fenced.choice()),
        }
    }

    /// The robots that robot `obs.robot` tells its intent and may hear one from: its
    /// neighbours within communication range that could come within the separation of it
    /// this step, in ascending order. None if the separation rule is off.
    pub fn intent_peers(&self, obs: &Observation) -> Vec<RobotId> {
        let separation = self.config.min_separation;
        if !self.rules.contains(Rule::Separation) || separation == 0 {
            return Vec::new();
        }
        let geometry = &self.robot.geometry;
        let mut peers: Vec<RobotId> = nearby(obs, self.robot.communication_range, &[])
            .into_iter()
            .filter(|o| could_meet(geometry, separation, obs.pose, o.at))
            .map(|o| o.id)
            .collect();
        peers.sort_unstable();
        peers.dedup();
        peers
    }

    /// Whether the intents of `peers` could let the robot keep `fenced`'s choice where it
    /// could not without them: only then is it worth waiting for them. They could if every
    /// robot whose reach stops the choice is a peer, and none stops it by its cell.
    pub fn needs_intents(&self, obs: &Observation, fenced: &Fenced, peers: &[RobotId]) -> bool {
        if self.separate(obs, fenced, &[]).0 == fenced.choice() {
            return false;
        }
        // The best a peer could say: it means to stay where it is.
        let best: Vec<IntentMessage> = nearby(obs, self.robot.communication_range, &[])
            .into_iter()
            .filter(|o| peers.contains(&o.id))
            .map(|o| IntentMessage {
                step: obs.step,
                sender: o.id,
                from: o.at,
                endpoint: o.at,
            })
            .collect();
        self.separate(obs, fenced, &best).0 == fenced.choice()
    }

    /// The primitive to fly for `fenced`, having heard the intents `heard` (robots not in
    /// it are judged by their whole reach), and the rules that changed the policy's choice.
    pub fn separate(
        &self,
        obs: &Observation,
        fenced: &Fenced,
        heard: &[IntentMessage],
    ) -> (Primitive, Rules) {
        let separation = self.config.min_separation;
        if !self.rules.contains(Rule::Separation) || separation == 0 {
            return (fenced.choice(), fenced.acted);
        }
        let geometry = &self.robot.geometry;
        let range = meeting_range(geometry, separation);
        let primitive = separate(
            obs.robot,
            obs.pose,
            &fenced.preferred,
            geometry,
            separation,
            &nearby(obs, range, heard),
        );
        let mut acted = fenced.acted;
        if primitive != fenced.choice() {
            acted.insert(Rule::Separation);
        }
        (primitive, acted)
    }
}

/// Every robot of a team through the geometric rules, each having heard the intents of its
/// peers ([`Steering::intent_peers`]): what a team of robot-nodes flies for the policies'
/// choices `chosen` (with their scores `logits`) when no message is lost.
pub fn steer_team(
    steering: Steering<'_>,
    observations: &[Observation],
    chosen: &[Primitive],
    logits: Option<&[[f32; Primitive::COUNT]]>,
) -> Vec<(Primitive, Rules)> {
    let fenced: Vec<Fenced> = observations
        .iter()
        .zip(chosen)
        .enumerate()
        .map(|(i, (obs, &choice))| steering.fence(obs, choice, logits.map(|l| &l[i])))
        .collect();
    let intents: HashMap<_, _> = observations
        .iter()
        .zip(&fenced)
        .map(|(obs, f)| (obs.robot, steering.intent(obs, f)))
        .collect();
    observations
        .iter()
        .zip(&fenced)
        .map(|(obs, f)| {
            let heard: Vec<IntentMessage> = steering
                .intent_peers(obs)
                .iter()
                .filter_map(|id| intents.get(id).copied())
                .collect();
            steering.separate(obs, f, &heard)
        })
        .collect()
}

/// The robots `obs` senses (the policy's and the proximity sensor's) within `range`, each
/// at its cell, with its intent if it is in `heard`.
fn nearby(obs: &Observation, range: f32, heard: &[IntentMessage]) -> Vec<Nearby> {
    obs.robots
        .iter()
        .chain(&obs.far)
        .filter(|r| r.offset.norm() <= range)
        .map(|r| Nearby {
            id: r.id,
            at: Cell::new(
                obs.pose.x + r.offset.x.round() as i32,
                obs.pose.y + r.offset.y.round() as i32,
            ),
            intent: heard
                .iter()
                .find(|m| m.sender == r.id && m.step == obs.step)
                .map(|m| Path {
                    from: m.from,
                    to: m.endpoint,
                }),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SensedRobot;
    use crate::safety::separation::could_meet;
    use nalgebra::Vector2;

    /// Robots 0 and 1, 40 cells apart head on, both steered at the cell between them.
    fn head_on() -> (Vec<Observation>, [Primitive; 2]) {
        let observe = |robot, x, dx: f32| Observation {
            step: 3,
            robot,
            pose: Cell::new(x, 50),
            far: vec![SensedRobot {
                id: 1 - robot,
                offset: Vector2::new(dx, 0.0),
            }],
            ..Observation::default()
        };
        let team = vec![observe(0, 30, 40.0), observe(1, 70, -40.0)];
        (team, [Primitive::Right, Primitive::Left])
    }

    /// The paper's robots with radios reaching `communication_range`.
    fn radios(communication_range: f32) -> RobotConfig {
        RobotConfig {
            communication_range,
            ..RobotConfig::PAPER
        }
    }

    static PAPER: SafetyConfig = SafetyConfig::PAPER;

    fn every_rule(robot: &RobotConfig) -> Steering<'_> {
        Steering {
            rules: Rules::ALL,
            config: &PAPER,
            robot,
        }
    }

    fn flown(communication_range: f32) -> Vec<(Primitive, Rules)> {
        let (team, chosen) = head_on();
        steer_team(
            every_rule(&radios(communication_range)),
            &team,
            &chosen,
            None,
        )
    }

    #[test]
    fn robots_that_hear_each_others_intent_keep_the_lower_ids_choice() {
        let talking = flown(45.0);
        assert_eq!(talking[0], (Primitive::Right, Rules::NONE));
        assert_eq!(talking[1].1, Rules::from_iter([Rule::Separation]));
        // Out of radio range each judges the other by its whole reach: neither keeps.
        let silent = flown(10.0);
        assert!(
            silent
                .iter()
                .all(|(_, acted)| acted.contains(Rule::Separation))
        );
    }

    #[test]
    fn only_robots_that_could_meet_are_peers_and_a_choice_needs_them_only_if_they_help() {
        let robot = radios(45.0);
        let steering = every_rule(&robot);
        let (team, chosen) = head_on();
        assert_eq!(steering.intent_peers(&team[0]), vec![1]);
        let fenced = steering.fence(&team[0], chosen[0], None);
        assert!(steering.needs_intents(&team[0], &fenced, &[1]));
        assert!(!steering.needs_intents(&team[0], &fenced, &[]));
        let staying = steering.fence(&team[0], Primitive::Stay, None);
        assert!(!steering.needs_intents(&team[0], &staying, &[1]));
        // Robots on a line may meet head on (40 apart) or one flying through the other's
        // cell (10 apart); beyond two moves and the separation they cannot; off the axes and
        // the diagonals' crossings they need to be near.
        let g = RobotConfig::PAPER.geometry;
        let a = Cell::new(50, 50);
        let meet = |dx, dy| {
            let b = Cell::new(50 + dx, 50 + dy);
            let both = could_meet(&g, 2, a, b);
            assert_eq!(both, could_meet(&g, 2, b, a), "{b:?}");
            both
        };
        assert!(meet(40, 0) && meet(10, 0) && meet(20, 20) && meet(10, 10));
        assert!(!meet(43, 0) && !meet(30, 5) && !meet(13, 31));
    }
}
