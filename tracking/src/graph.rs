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

    /// The connected components, each in breadth-first order from its lowest id, the
    /// largest first (ties by lowest id): robots without neighbours last.
    ///
    /// A host with fewer cores than robots runs them roughly in the order they are woken:
    /// woken a component at a time, robots that wait on each other's messages run together.
    pub fn components(&self) -> Vec<Vec<RobotId>> {
        let n = self.neighbours.len();
        let mut seen = vec![false; n];
        let mut components: Vec<Vec<RobotId>> = Vec::new();
        for start in 0..n {
            if seen[start] {
                continue;
            }
            seen[start] = true;
            let mut component = vec![start as RobotId];
            let mut next = 0;
            while let Some(&i) = component.get(next) {
                next += 1;
                for &j in &self.neighbours[i as usize] {
                    if !std::mem::replace(&mut seen[j as usize], true) {
                        component.push(j);
                    }
                }
            }
            components.push(component);
        }
        // Stable: components of equal size keep the order of their lowest ids.
        components.sort_by_key(|c| std::cmp::Reverse(c.len()));
        components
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

    #[test]
    fn components_in_breadth_first_order_largest_first() {
        let g = CommGraph::from_neighbours(vec![
            vec![],     // 0: alone
            vec![4],    // 1 - 4
            vec![3, 5], // 2 - 3, 2 - 5, 5 - 6
            vec![2],
            vec![1],
            vec![2, 6],
            vec![5],
            vec![], // 7: alone
        ]);
        assert_eq!(
            g.components(),
            vec![vec![2, 3, 5, 6], vec![1, 4], vec![0], vec![7]]
        );
    }
}
