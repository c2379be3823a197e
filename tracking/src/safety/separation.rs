//! Separation: no two robots' endpoints closer than the minimum, agreed without a centre.
//!
//! Each robot decides, then tells the neighbours it can talk to where it is and where its
//! choice would take it (its intent), and applies [`separate`] to what it heard:
//!
//! 1. it keeps its choice if the endpoint is clear of every nearby robot's cell, of every
//!    heard intent of a robot with a lower id (a higher id gives way), and of every cell a
//!    robot it did not hear from could reach this step;
//! 2. otherwise it takes its most preferred move whose endpoint is clear of every cell any
//!    nearby robot could reach this step;
//! 3. otherwise it stays.
//!
//! Why any two robots `a` and `b` end apart, if their cells were apart when the step began
//! and each senses every robot that could meet it: if both kept their choices, each checked
//! the other's intent or its whole reach (a conflict of two heard intents makes the higher
//! id give way); if one kept and the other stayed, the keeper checked the stayer's cell; if
//! one took a fallback move, it checked the other's whole reach, which holds wherever the
//! other ends; if both stayed, their cells were apart. Distances are exact (integer cells),
//! so two robots judge a pair alike.

use crate::geometry::Geometry;
use crate::{Cell, Primitive, RobotId};

/// A robot near enough to meet this one this step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Nearby {
    pub id: RobotId,
    /// Its cell, as it said or as this robot senses it.
    pub at: Cell,
    /// The endpoint of its choice, if it said this step.
    pub intent: Option<Cell>,
}

/// How far apart two robots may start a step and still meet within `min_separation`: each
/// flies at most one move.
pub fn meeting_range(geometry: &Geometry, min_separation: u32) -> f32 {
    2.0 * geometry.move_length as f32 + min_separation as f32
}

/// Where a robot at `from` can be after this step: the endpoint of each primitive.
pub fn reach(geometry: &Geometry, from: Cell) -> [Cell; Primitive::COUNT] {
    Primitive::ALL.map(|p| geometry.destination(from, p))
}

/// Whether robots at `a` and `b` could end this step closer than `min_separation`: whether
/// either could need the other's intent. The same both ways, so two robots agree on it.
pub fn could_meet(geometry: &Geometry, min_separation: u32, a: Cell, b: Cell) -> bool {
    let min2 = i64::from(min_separation) * i64::from(min_separation);
    let theirs = reach(geometry, b);
    reach(geometry, a)
        .iter()
        .any(|&x| theirs.iter().any(|&y| x.distance_squared(y) < min2))
}

/// The primitive robot `me` at `at` flies: `preferred[0]` (its choice) if it is clear,
/// else the first of `preferred` whose endpoint is clear of every nearby robot's reach,
/// else [`Primitive::Stay`] (the module's rule). `preferred` holds the moves the robot may
/// fly (those the geofence allows), most preferred first.
pub fn separate(
    me: RobotId,
    at: Cell,
    preferred: &[Primitive],
    geometry: &Geometry,
    min_separation: u32,
    nearby: &[Nearby],
) -> Primitive {
    let Some(&choice) = preferred.first() else {
        return Primitive::Stay;
    };
    let min2 = i64::from(min_separation) * i64::from(min_separation);
    let apart = |a: Cell, b: Cell| a.distance_squared(b) >= min2;
    let clear_of_reach =
        |end: Cell, other: &Nearby| reach(geometry, other.at).iter().all(|&c| apart(end, c));
    if choice == Primitive::Stay {
        return Primitive::Stay;
    }
    let end = geometry.destination(at, choice);
    let keeps = nearby.iter().all(|o| {
        apart(end, o.at)
            && match o.intent {
                Some(theirs) => o.id > me || apart(end, theirs),
                None => clear_of_reach(end, o),
            }
    });
    if keeps {
        return choice;
    }
    preferred[1..]
        .iter()
        .copied()
        .filter(|&p| p != Primitive::Stay)
        .find(|&p| {
            let end = geometry.destination(at, p);
            nearby.iter().all(|o| clear_of_reach(end, o))
        })
        .unwrap_or(Primitive::Stay)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Grid;
    use crate::safety::{fence, keeps_to_fence};
    use proptest::prelude::*;

    fn geometry(side: u32) -> Geometry {
        Geometry {
            grid: Grid::new(side, side),
            move_length: 20,
            half_width: 6,
        }
    }

    #[test]
    fn the_higher_id_gives_way_to_a_heard_intent() {
        let g = geometry(100);
        // Robots 40 cells apart, head on, both mean to fly to the cell between them.
        let (a, b) = (Cell::new(30, 50), Cell::new(70, 50));
        let meet = Cell::new(50, 50);
        let to_b = [Primitive::Right, Primitive::Up, Primitive::Stay];
        let to_a = [Primitive::Left, Primitive::Down, Primitive::Stay];
        let seen_by_a = [Nearby {
            id: 1,
            at: b,
            intent: Some(meet),
        }];
        let seen_by_b = [Nearby {
            id: 0,
            at: a,
            intent: Some(meet),
        }];
        assert_eq!(separate(0, a, &to_b, &g, 2, &seen_by_a), Primitive::Right);
        // Robot 1's fallback, down, ends clear of every cell robot 0 can reach.
        assert_eq!(separate(1, b, &to_a, &g, 2, &seen_by_b), Primitive::Down);
    }

    #[test]
    fn an_unheard_robot_is_kept_clear_of_by_its_whole_reach() {
        let g = geometry(100);
        // 40 cells apart head on: unheard, robot 0 cannot fly right (robot 1 may fly left).
        let nearby = [Nearby {
            id: 1,
            at: Cell::new(70, 50),
            intent: None,
        }];
        let choice = [Primitive::Right, Primitive::Stay];
        assert_eq!(
            separate(0, Cell::new(30, 50), &choice, &g, 2, &nearby),
            Primitive::Stay
        );
        // Far enough, nothing changes.
        let far = [Nearby {
            at: Cell::new(80, 50),
            ..nearby[0]
        }];
        assert_eq!(
            separate(0, Cell::new(30, 50), &choice, &g, 2, &far),
            Primitive::Right
        );
    }

    /// Up to `n` robots' cells, each robot's order of preference, and for every ordered
    /// pair whether the first heard the second.
    fn team(
        n: usize,
        side: i32,
    ) -> impl Strategy<Value = (Vec<Cell>, Vec<[Primitive; 5]>, Vec<bool>)> {
        let cells = proptest::collection::vec((0..side, 0..side), n);
        let orders = proptest::collection::vec(Just(Primitive::ALL).prop_shuffle(), n);
        let heard = proptest::collection::vec(any::<bool>(), n * n);
        (cells, orders, heard).prop_map(|(cells, orders, heard)| {
            let cells = cells.into_iter().map(|(x, y)| Cell::new(x, y)).collect();
            (cells, orders, heard)
        })
    }

    /// `cells` moved into `area`, less those too close to an earlier one: a team whose
    /// cells are apart, as the rule expects at the start of a step.
    fn apart_inside(cells: &[Cell], area: crate::Rect, min2: i64) -> Vec<Cell> {
        let mut kept: Vec<Cell> = Vec::new();
        for c in cells {
            let c = Cell::new(c.x.clamp(area.x0, area.x1), c.y.clamp(area.y0, area.y1));
            if kept.iter().all(|k| k.distance_squared(c) >= min2) {
                kept.push(c);
            }
        }
        kept
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        /// After the geofence and separation, no endpoint leaves the area and no two
        /// endpoints are closer than the minimum, whatever the policies chose and whichever
        /// intents were lost.
        #[test]
        fn no_endpoint_outside_and_no_two_too_close(
            (drawn, orders, heard) in team(14, 60),
            min_separation in 1u32..6,
            margin in 0u32..8,
        ) {
            let g = geometry(60);
            let min2 = i64::from(min_separation).pow(2);
            let area = fence(&g, margin);
            let cells = apart_inside(&drawn, area, min2);
            let preferred: Vec<Vec<Primitive>> = cells
                .iter()
                .zip(&orders)
                .map(|(&at, order)| {
                    order.iter().copied().filter(|&p| keeps_to_fence(&g, area, at, p)).collect()
                })
                .collect();
            let intents: Vec<Cell> = cells
                .iter()
                .zip(&preferred)
                .map(|(&at, p)| g.destination(at, p[0]))
                .collect();
            let range2 = meeting_range(&g, min_separation).powi(2);
            let n = cells.len();
            let heard = |i: usize, j: usize| heard[i * drawn.len() + j];
            let ends: Vec<Cell> = (0..n)
                .map(|i| {
                    let nearby: Vec<Nearby> = (0..n)
                        .filter(|&j| j != i && (cells[i].distance_squared(cells[j]) as f32) <= range2)
                        .map(|j| Nearby {
                            id: j as RobotId,
                            at: cells[j],
                            intent: heard(i, j).then_some(intents[j]),
                        })
                        .collect();
                    let p = separate(i as RobotId, cells[i], &preferred[i], &g, min_separation, &nearby);
                    g.destination(cells[i], p)
                })
                .collect();
            for (i, a) in ends.iter().enumerate() {
                prop_assert!(area.contains(*a), "robot {i} ends outside the fence at {a:?}");
                for (j, b) in ends.iter().enumerate().skip(i + 1) {
                    prop_assert!(
                        a.distance_squared(*b) >= min2,
                        "robots {i} and {j} end at {a:?} and {b:?}, closer than {min_separation}"
                    );
                }
            }
        }
    }
}
