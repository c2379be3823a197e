//! The communication graph: who can talk to whom.
//!
//! Robots `i` and `j` are linked when `0 < ||p_i - p_j|| <= r_c`. Two robots on the same
//! cell are not linked, as in the paper's code. The rule is a function of one relative
//! position, so a robot applies it to its own range readings and gets the same neighbours
//! the world's graph has.

use crate::{Cell, RobotId};

/// Whether a robot at relative position `(dx, dy)` is within communication range `range`.
pub fn in_range(dx: f32, dy: f32, range: f32) -> bool {
    let d2 = dx * dx + dy * dy;
    d2 > 0.0 && d2 <= range * range
}

/// Neighbour lists of a team, each ascending.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CommGraph {
    neighbours: Vec<Vec<RobotId>>,
}

impl CommGraph {
    /// The graph of robots at `positions` with communication range `range`.
    pub fn new(positions: &[Cell], range: f32) -> CommGraph {
        let neighbours = positions
            .iter()
            .map(|&p| {
                positions
                    .iter()
                    .enumerate()
                    .filter(|&(_, &q)| in_range((q.x - p.x) as f32, (q.y - p.y) as f32, range))
                    .map(|(j, _)| j as RobotId)
                    .collect()
            })
            .collect();
        CommGraph { neighbours }
    }

    /// A graph from explicit neighbour lists (each sorted on construction).
    pub fn from_neighbours(mut neighbours: Vec<Vec<RobotId>>) -> CommGraph {
        for list in &mut neighbours {
            list.sort_unstable();
            list.dedup();
        }
        CommGraph { neighbours }
    }

    /// Number of robots.
    pub fn len(&self) -> usize {
        self.neighbours.len()
    }

    pub fn is_empty(&self) -> bool {
        self.neighbours.is_empty()
    }

    /// Robot `i`'s neighbours, ascending.
    pub fn neighbours(&self, i: usize) -> &[RobotId] {
        &self.neighbours[i]
    }

    /// Number of undirected edges.
    pub fn edge_count(&self) -> usize {
        self.neighbours.iter().map(Vec::len).sum::<usize>() / 2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn links_within_range_but_not_colocated() {
        let g = CommGraph::new(
            &[
                Cell::new(0, 0),
                Cell::new(6, 8),
                Cell::new(0, 0),
                Cell::new(7, 8),
            ],
            10.0,
        );
        assert_eq!(g.neighbours(0), &[1]);
        assert_eq!(g.neighbours(1), &[0, 2, 3]);
        assert_eq!(g.neighbours(3), &[1]);
        assert_eq!(g.edge_count(), 3);
    }
}
