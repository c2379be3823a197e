//! The geometric rules on one robot's choice: the geofence, then the separation. What the
//! robot runtime flies and what an in-process evaluation scores are this one function; the
//! rules that need a clock (stale readings, the deadline, lost links) are the runtime's.

use super::separation::{Nearby, meeting_range, separate};
use super::{Rule, Rules, SafetyConfig, fence, keeps_to_fence, ranking};
use crate::{Cell, Observation, Primitive, RobotConfig};

/// The primitive robot `obs.robot` flies for its policy's `chosen` (with the policy's
/// scores `logits`, if it has them), and the rules of `rules` that changed it. Nearby
/// robots are judged by their whole reach: this robot heard no intent.
pub fn steer(
    rules: Rules,
    config: &SafetyConfig,
    robot: &RobotConfig,
    obs: &Observation,
    chosen: Primitive,
    logits: Option<&[f32; Primitive::COUNT]>,
) -> (Primitive, Rules) {
    let mut acted = Rules::NONE;
    let geometry = &robot.geometry;
    let area = fence(geometry, config.geofence_margin);
    // Targets covered per primitive rank the moves only of a policy without scores.
    let covered = match logits {
        Some(_) => [0; Primitive::COUNT],
        None => Primitive::ALL.map(|p| obs.targets.iter().filter(|t| t.covered_by(p)).count()),
    };
    let preferred: Vec<Primitive> = ranking(chosen, logits, covered)
        .into_iter()
        .filter(|&p| !rules.contains(Rule::Geofence) || keeps_to_fence(geometry, area, obs.pose, p))
        .collect();
    if preferred[0] != chosen {
        acted.insert(Rule::Geofence);
    }
    if !rules.contains(Rule::Separation) || config.min_separation == 0 {
        return (preferred[0], acted);
    }
    let primitive = separate(
        obs.robot,
        obs.pose,
        &preferred,
        geometry,
        config.min_separation,
        &nearby(obs, meeting_range(geometry, config.min_separation)),
    );
    if primitive != preferred[0] {
        acted.insert(Rule::Separation);
    }
    (primitive, acted)
}

/// The robots `obs` senses (the policy's and the proximity sensor's) within `range`, each
/// at its cell.
fn nearby(obs: &Observation, range: f32) -> Vec<Nearby> {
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
            intent: None,
        })
        .collect()
}
