//! The safety rules that stand between a policy's choice and the motors.
//!
//! A learned policy may choose anything; the rules here decide what a robot may fly. They
//! are pure functions of what the robot knows (its cell, the robots it senses, what its
//! neighbours said they mean to do), so the robot runtime, the tests and any evaluation
//! apply the same rules:
//!
//! - [`Rule::Geofence`]: a move whose path leaves the area (less a margin) or enters a no-fly
//!   zone is replaced by the best move that keeps inside and out ([`keeps_to_geofence`]);
//! - [`Rule::Separation`]: no two robots closer than the minimum separation at any time of
//!   their moves ([`separation`]);
//! - [`Rule::Stale`]: a reading older than the bound (or from the future) makes the robot
//!   hover;
//! - [`Rule::LostLinks`]: with no neighbour heard for several steps, a robot decides alone
//!   rather than waiting out every deadline;
//! - [`Rule::Deadline`]: a decision later than the step's deadline is not flown: the robot
//!   hovers.
//!
//! Staying in place is the fallback of every rule: it never leaves the area, and as long as
//! every robot keeps to the separation rule, the cells robots stay in are apart.

mod no_fly;
mod rules;
pub mod separation;
mod steer;

pub use no_fly::{BadZone, NoFlyZone};
pub use rules::{Rule, Rules, UnknownRules};
pub use steer::{Fenced, Steering, steer_team};

use crate::geometry::{Geometry, Rect};
use crate::{Cell, Primitive};
use serde::{Deserialize, Serialize};

/// The rules' parameters, in a scenario's `[safety]` table.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SafetyConfig {
    /// Cells the geofence keeps from the area's edge (0: the area itself).
    pub geofence_margin: u32,
    /// Polygons inside the area that the geofence keeps every move out of.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub no_fly: Vec<NoFlyZone>,
    /// No two robots closer than this during their moves, in cells (0: no separation).
    pub min_separation: u32,
    /// A reading acquired more than this many steps before the step it is used for is
    /// stale.
    pub stale_steps: u64,
    /// Steps in a row with neighbours in range but none heard, after which a robot decides
    /// alone until it hears one again.
    pub lost_link_steps: u32,
}

impl SafetyConfig {
    /// The defaults of the paper's scenario: the whole area, robots two cells apart, a
    /// reading at most one step old, alone after three silent steps.
    pub const PAPER: SafetyConfig = SafetyConfig {
        geofence_margin: 0,
        no_fly: Vec::new(),
        min_separation: 2,
        stale_steps: 1,
        lost_link_steps: 3,
    };

    /// Whether a reading acquired at step `acquired` is stale for step `step`: older than
    /// the bound, or from a later step (a clock that jumped).
    pub fn is_stale(&self, acquired: u64, step: u64) -> bool {
        acquired > step || step - acquired > self.stale_steps
    }
}

impl Default for SafetyConfig {
    fn default() -> SafetyConfig {
        SafetyConfig::PAPER
    }
}

/// How many choices each rule replaced: a record's and a report's `safety` block.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
pub struct SafetyCounts {
    pub geofence: u64,
    pub separation: u64,
    pub stale: u64,
    pub lost_links: u64,
    pub deadline: u64,
}

impl SafetyCounts {
    /// Counts one step's overrides.
    pub fn add(&mut self, acted: Rules) {
        for rule in acted.iter() {
            *self.count_mut(rule) += 1;
        }
    }

    /// How many choices `rule` replaced.
    pub fn count(&self, rule: Rule) -> u64 {
        match rule {
            Rule::Geofence => self.geofence,
            Rule::Separation => self.separation,
            Rule::Stale => self.stale,
            Rule::LostLinks => self.lost_links,
            Rule::Deadline => self.deadline,
        }
    }

    fn count_mut(&mut self, rule: Rule) -> &mut u64 {
        match rule {
            Rule::Geofence => &mut self.geofence,
            Rule::Separation => &mut self.separation,
            Rule::Stale => &mut self.stale,
            Rule::LostLinks => &mut self.lost_links,
            Rule::Deadline => &mut self.deadline,
        }
    }

    /// All overrides.
    pub fn total(&self) -> u64 {
        Rule::ALL.iter().map(|&r| self.count(r)).sum()
    }
}

impl std::ops::AddAssign for SafetyCounts {
    fn add_assign(&mut self, other: SafetyCounts) {
        for rule in Rule::ALL {
            *self.count_mut(rule) += other.count(rule);
        }
    }
}

/// The geofence: the area less `margin` cells on every side (at least its centre cell).
pub fn fence(geometry: &Geometry, margin: u32) -> Rect {
    let grid = geometry.grid;
    let m = margin as i32;
    let (w, h) = (grid.width as i32, grid.height as i32);
    let x0 = m.min((w - 1) / 2);
    let y0 = m.min((h - 1) / 2);
    Rect {
        x0,
        y0,
        x1: (w - 1 - m).max(x0),
        y1: (h - 1 - m).max(y0),
    }
}

/// Whether a robot at `from` flying `primitive` keeps to `fence`: staying always does (it
/// hovers where it is), a move does when its straight path ends inside the fence, before
/// the map's edge would stop it. A move from outside the fence back into it keeps to it.
pub fn keeps_to_fence(geometry: &Geometry, fence: Rect, from: Cell, primitive: Primitive) -> bool {
    let (dx, dy) = primitive.direction();
    let d = geometry.move_length as i32;
    let to = Cell::new(from.x + dx * d, from.y + dy * d);
    primitive == Primitive::Stay || fence.contains(to)
}

/// Whether a robot at `from` flying `primitive` keeps to the geofence of `config`: inside
/// the area less its margin ([`keeps_to_fence`]) and out of every no-fly zone (a zone the
/// robot is in already, which it can only leave, excepted). Staying always keeps.
pub fn keeps_to_geofence(
    geometry: &Geometry,
    config: &SafetyConfig,
    from: Cell,
    primitive: Primitive,
) -> bool {
    let area = fence(geometry, config.geofence_margin);
    let to = geometry.destination(from, primitive);
    primitive == Primitive::Stay
        || (keeps_to_fence(geometry, area, from, primitive)
            && config
                .no_fly
                .iter()
                .all(|zone| zone.contains(from) || !zone.crossed_by(from, to)))
}

/// The primitives in the order a robot prefers them: `chosen` first, then by the policy's
/// scores if it has them, else by the targets each covers (`covered`, most first), ties by
/// index.
pub fn ranking(
    chosen: Primitive,
    logits: Option<&[f32; Primitive::COUNT]>,
    covered: [usize; Primitive::COUNT],
) -> [Primitive; Primitive::COUNT] {
    let mut order = Primitive::ALL;
    order.sort_by(|&a, &b| {
        let first = (b == chosen).cmp(&(a == chosen));
        let score = match logits {
            Some(l) => l[b.index()].total_cmp(&l[a.index()]),
            None => covered[b.index()].cmp(&covered[a.index()]),
        };
        first.then(score).then(a.index().cmp(&b.index()))
    });
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Grid;

    fn geometry() -> Geometry {
        Geometry {
            grid: Grid::new(100, 100),
            move_length: 20,
            half_width: 6,
        }
    }

    #[test]
    fn the_fence_keeps_moves_inside_and_lets_staying_be() {
        let g = geometry();
        let area = fence(&g, 0);
        assert_eq!((area.x0, area.y0, area.x1, area.y1), (0, 0, 99, 99));
        let edge = Cell::new(95, 10);
        assert!(!keeps_to_fence(&g, area, edge, Primitive::Right));
        assert!(!keeps_to_fence(&g, area, edge, Primitive::Up));
        assert!(keeps_to_fence(&g, area, edge, Primitive::Left));
        assert!(keeps_to_fence(&g, area, edge, Primitive::Stay));
        let inner = fence(&g, 10);
        assert!(!keeps_to_fence(
            &g,
            inner,
            Cell::new(50, 75),
            Primitive::Down
        ));
        assert!(keeps_to_fence(
            &g,
            inner,
            Cell::new(50, 69),
            Primitive::Down
        ));
        // Outside the fence, a move back in keeps to it.
        assert!(keeps_to_fence(
            &g,
            inner,
            Cell::new(5, 50),
            Primitive::Right
        ));
    }

    #[test]
    fn ranking_puts_the_choice_first_then_scores_or_coverage() {
        let logits = [0.1, 0.9, -1.0, 0.5, 0.5];
        assert_eq!(
            ranking(Primitive::Up, Some(&logits), [0; 5]),
            [
                Primitive::Up,
                Primitive::Left,
                Primitive::Right,
                Primitive::Stay,
                Primitive::Down
            ]
        );
        assert_eq!(
            ranking(Primitive::Stay, None, [1, 0, 4, 4, 2]),
            [
                Primitive::Stay,
                Primitive::Down,
                Primitive::Left,
                Primitive::Right,
                Primitive::Up
            ]
        );
    }

    #[test]
    fn staleness_is_age_beyond_the_bound_or_a_future_stamp() {
        let config = SafetyConfig::PAPER;
        assert!(!config.is_stale(10, 10));
        assert!(!config.is_stale(9, 10));
        assert!(config.is_stale(8, 10));
        assert!(config.is_stale(11, 10));
    }

    #[test]
    fn counts_add_by_rule() {
        let mut counts = SafetyCounts::default();
        counts.add("geofence,separation".parse().unwrap());
        counts.add("separation".parse().unwrap());
        assert_eq!(
            (counts.geofence, counts.separation, counts.total()),
            (1, 2, 3)
        );
    }
}
