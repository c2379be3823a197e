//! Cells, the map, and the rectangle a primitive sweeps.
//!
//! Coordinates are integer cells, `x` the column and `y` the row, as in instance files. A
//! primitive moves a robot `move_length` cells (clipped to the map) and its down-facing
//! camera covers every cell within `half_width` of the segment it flies, clipped too: the
//! closed rectangle `[min(x, x') - w, max(x, x') + w] x [min(y, y') - w, max(y, y') + w]`.
//! So staying covers a `(2w + 1)²` square and a move a `(2w + 1) x (2w + 1 + d_m)` strip.

use crate::Primitive;
use serde::{Deserialize, Serialize};

/// A grid cell, `x` the column and `y` the row.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Cell {
    pub x: i32,
    pub y: i32,
}

impl Cell {
    pub const fn new(x: i32, y: i32) -> Cell {
        Cell { x, y }
    }

    /// Squared Euclidean distance to `other`, exact in integers.
    pub fn distance_squared(self, other: Cell) -> i64 {
        let dx = i64::from(other.x - self.x);
        let dy = i64::from(other.y - self.y);
        dx * dx + dy * dy
    }
}

/// The map: `width` columns by `height` rows of cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Grid {
    pub width: u32,
    pub height: u32,
}

impl Grid {
    pub const fn new(width: u32, height: u32) -> Grid {
        Grid { width, height }
    }

    /// Whether `cell` lies on the map.
    pub fn contains(self, cell: Cell) -> bool {
        cell.x >= 0 && cell.y >= 0 && (cell.x as u32) < self.width && (cell.y as u32) < self.height
    }

    /// The nearest cell of the map to `cell`.
    pub fn clip(self, cell: Cell) -> Cell {
        Cell {
            x: cell.x.clamp(0, self.width as i32 - 1),
            y: cell.y.clamp(0, self.height as i32 - 1),
        }
    }

    /// Number of cells.
    pub fn area(self) -> u64 {
        u64::from(self.width) * u64::from(self.height)
    }
}

/// A closed rectangle of cells, `x0..=x1` by `y0..=y1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rect {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
}

impl Rect {
    /// Whether `cell` lies in the rectangle (edges included).
    pub fn contains(&self, cell: Cell) -> bool {
        (self.x0..=self.x1).contains(&cell.x) && (self.y0..=self.y1).contains(&cell.y)
    }

    /// Number of cells in the rectangle.
    pub fn area(&self) -> u64 {
        let w = (self.x1 - self.x0 + 1).max(0) as u64;
        let h = (self.y1 - self.y0 + 1).max(0) as u64;
        w * h
    }
}

/// What a robot's motion and camera look like on a map: everything needed to turn a robot's
/// cell and a primitive into the rectangle it sweeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Geometry {
    pub grid: Grid,
    /// Cells flown by a moving primitive (`d_m`).
    pub move_length: u32,
    /// Cells the camera sees on each side of the flown segment (the public code's `d_o`).
    pub half_width: u32,
}

impl Geometry {
    /// Where a robot at `from` ends up after `primitive`: clipped to the map.
    pub fn destination(&self, from: Cell, primitive: Primitive) -> Cell {
        let (dx, dy) = primitive.direction();
        let d = self.move_length as i32;
        self.grid.clip(Cell::new(from.x + dx * d, from.y + dy * d))
    }

    /// The closed rectangle of cells the camera sweeps when a robot at `from` executes
    /// `primitive`, clipped to the map.
    pub fn sweep(&self, from: Cell, primitive: Primitive) -> Rect {
        let to = self.destination(from, primitive);
        let w = self.half_width as i32;
        Rect {
            x0: (from.x.min(to.x) - w).max(0),
            y0: (from.y.min(to.y) - w).max(0),
            x1: (from.x.max(to.x) + w).min(self.grid.width as i32 - 1),
            y1: (from.y.max(to.y) + w).min(self.grid.height as i32 - 1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper(side: u32) -> Geometry {
        Geometry {
            grid: Grid::new(side, side),
            move_length: 20,
            half_width: 6,
        }
    }

    #[test]
    fn stay_covers_a_13_by_13_square_inside_the_map() {
        let g = paper(100);
        let r = g.sweep(Cell::new(50, 50), Primitive::Stay);
        assert_eq!(
            r,
            Rect {
                x0: 44,
                y0: 44,
                x1: 56,
                y1: 56
            }
        );
        assert_eq!(r.area(), 169);
    }

    #[test]
    fn a_move_covers_a_13_by_33_strip() {
        let g = paper(100);
        let r = g.sweep(Cell::new(50, 50), Primitive::Up);
        assert_eq!(
            r,
            Rect {
                x0: 44,
                y0: 24,
                x1: 56,
                y1: 56
            }
        );
        assert_eq!(r.area(), 13 * 33);
        let r = g.sweep(Cell::new(50, 50), Primitive::Right);
        assert_eq!(
            r,
            Rect {
                x0: 44,
                y0: 44,
                x1: 76,
                y1: 56
            }
        );
    }

    #[test]
    fn a_move_near_the_border_is_clipped() {
        let g = paper(44);
        // Moving left from column 5 ends at column 0; the strip starts at column 0.
        assert_eq!(
            g.destination(Cell::new(5, 30), Primitive::Left),
            Cell::new(0, 30)
        );
        let r = g.sweep(Cell::new(5, 30), Primitive::Left);
        assert_eq!(
            r,
            Rect {
                x0: 0,
                y0: 24,
                x1: 11,
                y1: 36
            }
        );
        // Moving down from row 40 on a 44-row map stops at row 43, the last one.
        assert_eq!(
            g.destination(Cell::new(10, 40), Primitive::Down),
            Cell::new(10, 43)
        );
        let r = g.sweep(Cell::new(10, 40), Primitive::Down);
        assert_eq!(
            r,
            Rect {
                x0: 4,
                y0: 34,
                x1: 16,
                y1: 43
            }
        );
    }

    #[test]
    fn rectangle_edges_are_inside() {
        let r = Rect {
            x0: 2,
            y0: 3,
            x1: 8,
            y1: 9,
        };
        for c in [
            Cell::new(2, 3),
            Cell::new(8, 9),
            Cell::new(2, 9),
            Cell::new(8, 3),
        ] {
            assert!(r.contains(c));
        }
        for c in [
            Cell::new(1, 3),
            Cell::new(9, 9),
            Cell::new(5, 10),
            Cell::new(5, 2),
        ] {
            assert!(!r.contains(c));
        }
    }
}
