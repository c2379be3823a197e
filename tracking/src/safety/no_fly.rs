//! No-fly zones: polygons inside the area that no robot's move may enter, for the geofence.
//!
//! Corners are cells and moves are straight segments between cells, so every test here is
//! exact integer arithmetic: two robots, or a robot and the simulator's truth, never judge a
//! move differently.

use crate::Cell;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// A polygon no robot may fly into or across: its corners in cells, in order (either way
/// round), at least three, its edges not all on one line. Its boundary belongs to it.
///
/// In a scenario: `[safety] no_fly = [[[x, y], [x, y], [x, y]], ...]`; on a robot's command
/// line: `--no-fly x,y:x,y:x,y`, once per zone (no spaces, so a shell's word splitting of a
/// flags variable keeps it whole).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "Vec<[i32; 2]>", into = "Vec<[i32; 2]>")]
pub struct NoFlyZone {
    corners: Vec<Cell>,
}

/// Why a list of corners is not a [`NoFlyZone`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum BadZone {
    #[error("a no-fly zone needs at least 3 corners, not {0}")]
    TooFewCorners(usize),
    #[error("a no-fly zone's corners all lie on one line")]
    Flat,
    #[error("a no-fly zone's corner `{0}` is not `x,y` in whole cells")]
    NotACorner(String),
}

impl NoFlyZone {
    /// The zone with these corners.
    pub fn new(corners: Vec<Cell>) -> Result<NoFlyZone, BadZone> {
        if corners.len() < 3 {
            return Err(BadZone::TooFewCorners(corners.len()));
        }
        let a = corners[0];
        if corners.windows(2).all(|w| orientation(a, w[0], w[1]) == 0) {
            return Err(BadZone::Flat);
        }
        Ok(NoFlyZone { corners })
    }

    pub fn corners(&self) -> &[Cell] {
        &self.corners
    }

    fn edges(&self) -> impl Iterator<Item = (Cell, Cell)> + '_ {
        let next = self.corners.iter().cycle().skip(1);
        self.corners.iter().copied().zip(next.copied())
    }

    /// Whether `cell` is inside the zone or on its boundary.
    pub fn contains(&self, cell: Cell) -> bool {
        if self.edges().any(|(a, b)| on_segment(a, b, cell)) {
            return true;
        }
        // A ray from `cell` towards +x crosses the boundary an odd number of times.
        let (px, py) = (i128::from(cell.x), i128::from(cell.y));
        let crossings = self.edges().filter(|&(a, b)| {
            let (ax, ay, bx, by) = (
                i128::from(a.x),
                i128::from(a.y),
                i128::from(b.x),
                i128::from(b.y),
            );
            if (ay > py) == (by > py) {
                return false;
            }
            // px < the edge's x at height py, without dividing.
            let lhs = (px - ax) * (by - ay);
            let rhs = (py - ay) * (bx - ax);
            if by > ay { lhs < rhs } else { lhs > rhs }
        });
        crossings.count() % 2 == 1
    }

    /// Whether a straight move from `from` to `to` enters the zone or runs along its edge.
    pub fn crossed_by(&self, from: Cell, to: Cell) -> bool {
        self.contains(from)
            || self.contains(to)
            || self.edges().any(|(a, b)| segments_meet(from, to, a, b))
    }
}

impl TryFrom<Vec<[i32; 2]>> for NoFlyZone {
    type Error = BadZone;

    fn try_from(corners: Vec<[i32; 2]>) -> Result<NoFlyZone, BadZone> {
        NoFlyZone::new(corners.into_iter().map(|[x, y]| Cell::new(x, y)).collect())
    }
}

impl From<NoFlyZone> for Vec<[i32; 2]> {
    fn from(zone: NoFlyZone) -> Vec<[i32; 2]> {
        zone.corners.into_iter().map(|c| [c.x, c.y]).collect()
    }
}

impl std::str::FromStr for NoFlyZone {
    type Err = BadZone;

    /// Corners `x,y` separated by spaces: `"40,40:60,40:60,60:40,60"`.
    fn from_str(text: &str) -> Result<NoFlyZone, BadZone> {
        let corner = |c: &str| {
            let bad = || BadZone::NotACorner(c.to_owned());
            let (x, y) = c.split_once(',').ok_or_else(bad)?;
            let x = x.trim().parse().map_err(|_| bad())?;
            let y = y.trim().parse().map_err(|_| bad())?;
            Ok(Cell::new(x, y))
        };
        NoFlyZone::new(text.split(':').map(corner).collect::<Result<_, _>>()?)
    }
}

impl std::fmt::Display for NoFlyZone {
    /// The form [`str::parse`] reads.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let corners: Vec<String> = self
            .corners
            .iter()
            .map(|c| format!("{},{}", c.x, c.y))
            .collect();
        f.write_str(&corners.join(":"))
    }
}

impl schemars::JsonSchema for NoFlyZone {
    fn schema_name() -> Cow<'static, str> {
        "NoFlyZone".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let mut schema = <Vec<[i32; 2]>>::json_schema(generator);
        schema.insert("minItems".into(), 3.into());
        schema.insert(
            "description".into(),
            "A polygon no robot may fly into or across: its corners [x, y] in cells, in order."
                .into(),
        );
        schema
    }
}

/// The sign of the turn `a -> b -> c`: positive counter-clockwise, 0 on one line.
fn orientation(a: Cell, b: Cell, c: Cell) -> i128 {
    let d = |u: i32, v: i32| i128::from(v) - i128::from(u);
    let (abx, aby) = (d(a.x, b.x), d(a.y, b.y));
    let (acx, acy) = (d(a.x, c.x), d(a.y, c.y));
    (abx * acy - aby * acx).signum()
}

/// Whether `p` lies on the segment `a`-`b`.
fn on_segment(a: Cell, b: Cell, p: Cell) -> bool {
    orientation(a, b, p) == 0
        && p.x >= a.x.min(b.x)
        && p.x <= a.x.max(b.x)
        && p.y >= a.y.min(b.y)
        && p.y <= a.y.max(b.y)
}

/// Whether the segments `p`-`q` and `a`-`b` have a point in common.
fn segments_meet(p: Cell, q: Cell, a: Cell, b: Cell) -> bool {
    let (o1, o2) = (orientation(p, q, a), orientation(p, q, b));
    let (o3, o4) = (orientation(a, b, p), orientation(a, b, q));
    (o1 != o2 && o3 != o4)
        || on_segment(p, q, a)
        || on_segment(p, q, b)
        || on_segment(a, b, p)
        || on_segment(a, b, q)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> NoFlyZone {
        "40,40:60,40:60,60:40,60".parse().unwrap()
    }

    #[test]
    fn a_zone_holds_its_inside_and_boundary_and_stops_moves_across_it() {
        let zone = square();
        assert!(zone.contains(Cell::new(50, 50)) && zone.contains(Cell::new(40, 45)));
        assert!(!zone.contains(Cell::new(39, 50)) && !zone.contains(Cell::new(61, 61)));
        // Across the square, into it, along its edge, and past it.
        assert!(zone.crossed_by(Cell::new(30, 50), Cell::new(70, 50)));
        assert!(zone.crossed_by(Cell::new(30, 50), Cell::new(45, 50)));
        assert!(zone.crossed_by(Cell::new(40, 30), Cell::new(40, 70)));
        assert!(!zone.crossed_by(Cell::new(30, 30), Cell::new(70, 30)));
        assert!(!zone.crossed_by(Cell::new(39, 30), Cell::new(39, 70)));
        // A concave zone: the notch of a U is outside it.
        let u: NoFlyZone = "0,0:30,0:30,30:20,30:20,10:10,10:10,30:0,30"
            .parse()
            .unwrap();
        assert!(!u.contains(Cell::new(15, 20)) && u.contains(Cell::new(5, 20)));
        assert!(u.crossed_by(Cell::new(15, 20), Cell::new(35, 20)));
        assert!(!u.crossed_by(Cell::new(15, 20), Cell::new(15, 11)));
    }

    #[test]
    fn corners_are_read_checked_and_written_back() {
        let zone = square();
        assert_eq!(zone.to_string().parse::<NoFlyZone>().unwrap(), zone);
        assert_eq!(
            "1,1:2,2".parse::<NoFlyZone>(),
            Err(BadZone::TooFewCorners(2))
        );
        assert_eq!("0,0:1,1:2,2".parse::<NoFlyZone>(), Err(BadZone::Flat));
        assert!(matches!(
            "0,0:1;1:2,0".parse::<NoFlyZone>(),
            Err(BadZone::NotACorner(_))
        ));
        let toml: Vec<[i32; 2]> = zone.clone().into();
        assert_eq!(NoFlyZone::try_from(toml).unwrap(), zone);
        // Corners at the ends of i32 neither overflow nor misjudge: below the diagonal.
        let (lo, hi) = (i32::MIN, i32::MAX);
        let huge: NoFlyZone = format!("{lo},{lo}:{hi},{lo}:{hi},{hi}").parse().unwrap();
        assert!(huge.contains(Cell::new(0, 0)) && huge.contains(Cell::new(hi, 0)));
        assert!(!huge.contains(Cell::new(lo, hi)));
        assert!(huge.crossed_by(Cell::new(lo, hi), Cell::new(hi, lo)));
    }
}
