//! The five motion primitives and the order that breaks ties between them.

use serde::{Deserialize, Serialize};
use std::fmt;

/// One of the five motion primitives a robot can execute in a step.
///
/// The discriminant is the primitive's index in every file, wire message and network output,
/// and the order in which ties are broken (lower index wins), as in the paper's code.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[repr(u8)]
pub enum Primitive {
    /// Stay in place (the paper's "idle").
    Stay = 0,
    /// Move to `y - d_m` (towards row 0).
    Up = 1,
    /// Move to `y + d_m`.
    Down = 2,
    /// Move to `x - d_m` (towards column 0).
    Left = 3,
    /// Move to `x + d_m`.
    Right = 4,
}

/// An action is the primitive a robot chose.
pub type Action = Primitive;

impl Primitive {
    /// Number of primitives.
    pub const COUNT: usize = 5;

    /// All primitives in index order.
    pub const ALL: [Primitive; 5] = [
        Primitive::Stay,
        Primitive::Up,
        Primitive::Down,
        Primitive::Left,
        Primitive::Right,
    ];

    /// The four primitives that move (what the random baseline draws from).
    pub const MOVES: [Primitive; 4] = [
        Primitive::Up,
        Primitive::Down,
        Primitive::Left,
        Primitive::Right,
    ];

    /// The primitive's index, `0..5`.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The primitive with index `i`, if `i < 5`.
    pub fn from_index(i: usize) -> Option<Primitive> {
        Primitive::ALL.get(i).copied()
    }

    /// Unit displacement `(dx, dy)` of the primitive, `x` the column and `y` the row.
    pub fn direction(self) -> (i32, i32) {
        match self {
            Primitive::Stay => (0, 0),
            Primitive::Up => (0, -1),
            Primitive::Down => (0, 1),
            Primitive::Left => (-1, 0),
            Primitive::Right => (1, 0),
        }
    }

    /// Lower-case name, as used on command lines and in files.
    pub fn name(self) -> &'static str {
        match self {
            Primitive::Stay => "stay",
            Primitive::Up => "up",
            Primitive::Down => "down",
            Primitive::Left => "left",
            Primitive::Right => "right",
        }
    }
}

impl fmt::Display for Primitive {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_round_trips() {
        for p in Primitive::ALL {
            assert_eq!(Primitive::from_index(p.index()), Some(p));
        }
        assert_eq!(Primitive::from_index(5), None);
    }
}
