//! Separation: no two robots closer than the minimum at any time of a step, agreed without a
//! centre.
//!
//! A step's moves are flown together: each robot straight from its cell to its endpoint, at
//! constant speed, in the step's time ([`Path`]). Two moves are clear of each other when
//! the robots flying them stay at least the minimum apart all along ([`Path::clear_of`]),
//! which covers their endpoints and paths that cross. Each robot decides, then tells the
//! neighbours it can talk to where its choice would take it (its intent), and applies
//! [`separate`] to what it heard:
//!
//! 1. it keeps its choice if the move is clear of every nearby robot staying, of every
//!    heard intent of a robot with a lower id (a higher id gives way), and of every move a
//!    robot it did not hear from could fly this step;
//! 2. otherwise it takes its most preferred move clear of every move any nearby robot
//!    could fly this step;
//! 3. otherwise it stays.
//!
//! Why any two robots `a` and `b` stay apart, if their cells were apart when the step began
//! and each senses every robot that could meet it: if both kept their choices, each checked
//! the other's intent or its whole reach (a conflict of two heard intents makes the higher
//! id give way); if one kept and the other stayed, the keeper checked the stayer staying;
//! if one took a fallback move, it checked every move of the other, which holds whatever
//! the other flies; if both stayed, their cells were apart. Distances are exact (integer
//! cells, the closest approach as a fraction), and the same for both robots of a pair, so
//! two robots judge a pair alike.

use crate::geometry::Geometry;
use crate::{Cell, Primitive, RobotId};

/// A robot's move in one step: straight from `from` to `to` at constant speed, in the
/// step's time, as every robot of the team flies its own.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Path {
    pub from: Cell,
    pub to: Cell,
}

impl Path {
    /// Staying at `at` all step.
    pub fn stay(at: Cell) -> Path {
        Path { from: at, to: at }
    }

    /// The squared distance between robots flying `self` and `other` at their closest, as
    /// an exact fraction `(numerator, denominator)`, the denominator positive. The same
    /// either way round.
    fn closest_squared(self, other: Path) -> (i128, i128) {
        let (fx, fy) = (
            i128::from(self.from.x - other.from.x),
            i128::from(self.from.y - other.from.y),
        );
        // Where they are relative to each other: from + t d for t in [0, 1].
        let dx = i128::from((self.to.x - self.from.x) - (other.to.x - other.from.x));
        let dy = i128::from((self.to.y - self.from.y) - (other.to.y - other.from.y));
        let (start, speed) = (fx * fx + fy * fy, dx * dx + dy * dy);
        let closing = -(fx * dx + fy * dy);
        if speed == 0 || closing <= 0 {
            (start, 1)
        } else if closing >= speed {
            ((fx + dx).pow(2) + (fy + dy).pow(2), 1)
        } else {
            (start * speed - closing * closing, speed)
        }
    }

    /// Whether robots flying `self` and `other` stay at least `min_separation` apart all
    /// step.
    pub fn clear_of(self, other: Path, min_separation: u32) -> bool {
        // Most pairs are told apart by one coordinate that stays beyond the separation.
        let m = i64::from(min_separation);
        let beyond = |from: i32, to: i32, other_from: i32, other_to: i32| {
            let (a, b) = (
                i64::from(from) - i64::from(other_from),
                i64::from(to) - i64::from(other_to),
            );
            (a >= m && b >= m) || (a <= -m && b <= -m)
        };
        let (s, o) = (self, other);
        if beyond(s.from.x, s.to.x, o.from.x, o.to.x) || beyond(s.from.y, s.to.y, o.from.y, o.to.y)
        {
            return true;
        }
        let (num, den) = self.closest_squared(other);
        num >= i128::from(min_separation).pow(2) * den
    }

    /// The distance between robots flying `self` and `other` at their closest, in cells.
    pub fn closest(self, other: Path) -> f64 {
        let (num, den) = self.closest_squared(other);
        (num as f64 / den as f64).sqrt()
    }
}

/// A robot near enough to meet this one this step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Nearby {
    pub id: RobotId,
    /// Its cell, as it said or as this robot senses it.
    pub at: Cell,
    /// The endpoint of its choice, if it said this step.
    /// The move it said it means to fly this step, if it said.
    pub intent: Option<Path>,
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

/// Every move a robot at `from` can fly this step.
pub fn moves(geometry: &Geometry, from: Cell) -> [Path; Primitive::COUNT] {
    reach(geometry, from).map(|to| Path { from, to })
}

/// Whether robots at `a` and `b` could come closer than `min_separation` this step:
/// whether either could need the other's intent. The same both ways, so two robots agree.
pub fn could_meet(geometry: &Geometry, min_separation: u32, a: Cell, b: Cell) -> bool {
    let theirs = moves(geometry, b);
    moves(geometry, a)
        .iter()
        .any(|x| theirs.iter().any(|&y| !x.clear_of(y, min_separation)))
}

/// The primitive robot `me` at `at` flies: `preferred[0]` (its choice) if it is clear,
/// else the first of `preferred` whose move is clear of every move of every nearby robot,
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
    let flying = |p: Primitive| Path {
        from: at,
        to: geometry.destination(at, p),
    };
    let clear = |mine: Path, theirs: Path| mine.clear_of(theirs, min_separation);
    // Every move of a robot at `c` stays within a move of it on both axes: a robot whose
    // square is the separation away from a path on one axis is clear of it, whatever it
    // flies. Most nearby robots are told apart so, before any move is checked.
    let reach = i64::from(geometry.move_length);
    let out_of_reach = |mine: Path, c: Cell| {
        let apart = |a: i32, b: i32, c: i32| {
            let (lo, hi) = (i64::from(a.min(b)), i64::from(a.max(b)));
            let c = i64::from(c);
            lo - (c + reach) >= i64::from(min_separation)
                || (c - reach) - hi >= i64::from(min_separation)
        };
        apart(mine.from.x, mine.to.x, c.x) || apart(mine.from.y, mine.to.y, c.y)
    };
    let clear_of_reach = |mine: Path, other: &Nearby| {
        out_of_reach(mine, other.at)
            || moves(geometry, other.at)
                .iter()
                .all(|&theirs| clear(mine, theirs))
    };
    if choice == Primitive::Stay {
        return Primitive::Stay;
    }
    let mine = flying(choice);
    let keeps = nearby.iter().all(|o| {
        // A heard move is judged as its robot said it, from the cell it knows itself at.
        let by_intent = match o.intent {
            Some(theirs) => o.id > me || clear(mine, theirs),
            None => clear_of_reach(mine, o),
        };
        by_intent && (out_of_reach(mine, o.at) || clear(mine, Path::stay(o.at)))
    });
    if keeps {
        return choice;
    }
    preferred[1..]
        .iter()
        .copied()
        .filter(|&p| p != Primitive::Stay)
        .find(|&p| nearby.iter().all(|o| clear_of_reach(flying(p), o)))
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
            intent: Some(Path { from: b, to: meet }),
        }];
        let seen_by_b = [Nearby {
            id: 0,
            at: a,
            intent: Some(Path { from: a, to: meet }),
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

    /// The closest approach of two robots flying `a` and `b` together, in floating point:
    /// a check of [`Path::clear_of`]'s exact arithmetic.
    fn closest_in_floats(a: Path, b: Path) -> f64 {
        let at = |p: Path, t: f64| {
            let lerp = |u: i32, v: i32| f64::from(u) + t * f64::from(v - u);
            (lerp(p.from.x, p.to.x), lerp(p.from.y, p.to.y))
        };
        let gap = |t: f64| {
            let ((ax, ay), (bx, by)) = (at(a, t), at(b, t));
            (ax - bx).hypot(ay - by)
        };
        let (r, v) = (
            gap(0.0),
            (at(a, 1.0).0 - at(b, 1.0).0, at(a, 1.0).1 - at(b, 1.0).1),
        );
        let r0 = (at(a, 0.0).0 - at(b, 0.0).0, at(a, 0.0).1 - at(b, 0.0).1);
        let d = (v.0 - r0.0, v.1 - r0.1);
        let speed = d.0 * d.0 + d.1 * d.1;
        let t = match speed {
            0.0 => 0.0,
            _ => (-(r0.0 * d.0 + r0.1 * d.1) / speed).clamp(0.0, 1.0),
        };
        r.min(gap(t)).min(gap(1.0))
    }

    #[test]
    fn paths_that_cross_are_not_clear_even_with_their_ends_apart() {
        // One flies right through (40, 50) as the other flies down through it.
        let across = Path {
            from: Cell::new(30, 50),
            to: Cell::new(50, 50),
        };
        let down = Path {
            from: Cell::new(40, 40),
            to: Cell::new(40, 60),
        };
        assert!(!across.clear_of(down, 2) && !down.clear_of(across, 2));
        assert_eq!(across.closest(down), 0.0);
        // The other 10 cells further back: they pass 7.07 cells apart.
        let later = Path {
            from: Cell::new(40, 30),
            to: Cell::new(40, 50),
        };
        assert!(across.clear_of(later, 2));
        assert!((across.closest(later) - closest_in_floats(across, later)).abs() < 1e-9);
        assert_eq!(
            Path::stay(Cell::new(0, 0)).closest(Path::stay(Cell::new(3, 4))),
            5.0
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        /// After the geofence and separation, no endpoint leaves the area and no two robots
        /// come closer than the minimum at any time of the step, whatever the policies chose
        /// and whichever intents were lost.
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
            let intents: Vec<Path> = cells
                .iter()
                .zip(&preferred)
                .map(|(&at, p)| Path { from: at, to: g.destination(at, p[0]) })
                .collect();
            let range2 = meeting_range(&g, min_separation).powi(2);
            let n = cells.len();
            let heard = |i: usize, j: usize| heard[i * drawn.len() + j];
            let paths: Vec<Path> = (0..n)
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
                    Path { from: cells[i], to: g.destination(cells[i], p) }
                })
                .collect();
            for (i, a) in paths.iter().enumerate() {
                prop_assert!(area.contains(a.to), "robot {i} ends outside the fence at {:?}", a.to);
                for (j, b) in paths.iter().enumerate().skip(i + 1) {
                    let closest = closest_in_floats(*a, *b);
                    prop_assert!(
                        closest >= f64::from(min_separation) - 1e-9,
                        "robots {i} and {j} fly {a:?} and {b:?}, {closest} apart at their \
                         closest, under {min_separation}"
                    );
                }
            }
        }
    }
}
