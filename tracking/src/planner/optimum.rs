//! The exact optimum over all 5^N joint choices, by branch and bound.
//!
//! Three facts keep it fast while exact:
//! - a primitive whose set is inside another primitive's set of the same robot never does
//!   better (the objective is monotone), so it is dropped; staying is inside every move,
//!   which leaves at most four candidates per robot;
//! - robots whose candidate sets share no target do not interact, so each connected
//!   component of the "shares a target" graph is solved on its own and the optima add up;
//! - at a node, the covered count plus each remaining robot's best marginal gain bounds every
//!   completion (submodularity); nodes whose bound cannot beat the incumbent are cut. The
//!   greedy solution is the first incumbent.

use super::greedy;
use crate::Primitive;
use crate::coverage::{CoverCounts, CoverageTable};

/// A joint choice maximizing the objective. Among several optima, the first found.
pub fn optimum(table: &CoverageTable) -> Vec<Primitive> {
    let mut actions = greedy(table);
    let candidates: Vec<Vec<Primitive>> =
        (0..table.robots()).map(|r| undominated(table, r)).collect();
    let mut counts = CoverCounts::new(table.target_bound());
    for component in components(table, &candidates) {
        let incumbent: Vec<Primitive> = component.iter().map(|&r| actions[r]).collect();
        let best = Search::new(table, &candidates, component.clone(), &mut counts).run(incumbent);
        for (&r, p) in component.iter().zip(best) {
            actions[r] = p;
        }
    }
    actions
}

/// Robot `robot`'s primitives whose set is not inside another's (of equal sets, the lowest).
fn undominated(table: &CoverageTable, robot: usize) -> Vec<Primitive> {
    let sets = Primitive::ALL.map(|p| table.set(robot, p));
    Primitive::ALL
        .into_iter()
        .filter(|&p| {
            let s = sets[p.index()];
            !Primitive::ALL.into_iter().any(|q| {
                let t = sets[q.index()];
                q != p && s.is_subset_of(t) && (t.len() > s.len() || q < p)
            })
        })
        .collect()
}

/// Groups of robots whose candidate sets are linked by shared targets.
fn components(table: &CoverageTable, candidates: &[Vec<Primitive>]) -> Vec<Vec<usize>> {
    let n = table.robots();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let mut owner = vec![usize::MAX; table.target_bound()];
    for (r, prims) in candidates.iter().enumerate() {
        for &p in prims {
            for &t in table.set(r, p).members() {
                let o = owner[t as usize];
                if o == usize::MAX {
                    owner[t as usize] = r;
                } else {
                    let (a, b) = (root(&mut parent, o), root(&mut parent, r));
                    parent[a] = b;
                }
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = vec![Vec::new(); n];
    for r in 0..n {
        let g = root(&mut parent, r);
        groups[g].push(r);
    }
    groups.retain(|g| !g.is_empty());
    groups
}

/// Depth-first branch and bound over one component.
struct Search<'a> {
    table: &'a CoverageTable,
    candidates: &'a [Vec<Primitive>],
    /// The component's robots, in search order.
    robots: Vec<usize>,
    /// How many chosen sets hold each target (all zero between searches).
    counts: &'a mut CoverCounts,
    /// `static_bound[d]`: the largest set sizes of robots `d..` summed.
    static_bound: Vec<usize>,
    chosen: Vec<Primitive>,
    best_value: usize,
    best: Vec<Primitive>,
}

impl<'a> Search<'a> {
    fn new(
        table: &'a CoverageTable,
        candidates: &'a [Vec<Primitive>],
        mut robots: Vec<usize>,
        counts: &'a mut CoverCounts,
    ) -> Search<'a> {
        let largest = |r: usize| {
            candidates[r]
                .iter()
                .map(|&p| table.set(r, p).len())
                .max()
                .unwrap_or(0)
        };
        // Robots with big sets first: their choices decide most and tighten bounds early.
        robots.sort_by_key(|&r| (std::cmp::Reverse(largest(r)), r));
        let mut static_bound = vec![0; robots.len() + 1];
        for d in (0..robots.len()).rev() {
            static_bound[d] = static_bound[d + 1] + largest(robots[d]);
        }
        Search {
            table,
            candidates,
            robots,
            counts,
            static_bound,
            chosen: Vec::new(),
            best_value: 0,
            best: Vec::new(),
        }
    }

    /// The component's optimum; `incumbent` is a feasible choice in the caller's robot
    /// order (ascending), returned when nothing beats it.
    fn run(mut self, incumbent: Vec<Primitive>) -> Vec<Primitive> {
        let mut ascending = self.robots.clone();
        ascending.sort_unstable();
        for (&r, &p) in ascending.iter().zip(&incumbent) {
            self.counts.add(self.table.set(r, p));
        }
        self.best_value = self.counts.covered();
        for (&r, &p) in ascending.iter().zip(&incumbent) {
            self.counts.remove(self.table.set(r, p));
        }
        let mut best_by_robot: Vec<(usize, Primitive)> =
            ascending.iter().copied().zip(incumbent).collect();
        self.descend(0, 0);
        if !self.best.is_empty() {
            best_by_robot = self.robots.iter().copied().zip(self.best).collect();
            best_by_robot.sort_unstable_by_key(|&(r, _)| r);
        }
        best_by_robot.into_iter().map(|(_, p)| p).collect()
    }

    fn descend(&mut self, depth: usize, value: usize) {
        if depth == self.robots.len() {
            if value > self.best_value {
                self.best_value = value;
                self.best = self.chosen.clone();
            }
            return;
        }
        if value + self.static_bound[depth] <= self.best_value {
            return;
        }
        let (table, candidates) = (self.table, self.candidates);
        let remaining_best: usize = self.robots[depth..]
            .iter()
            .map(|&r| {
                candidates[r]
                    .iter()
                    .map(|&p| self.counts.gain(table.set(r, p)))
                    .max()
                    .unwrap_or(0)
            })
            .sum();
        if value + remaining_best <= self.best_value {
            return;
        }
        let robot = self.robots[depth];
        let mut options: Vec<(usize, Primitive)> = candidates[robot]
            .iter()
            .map(|&p| (self.counts.gain(table.set(robot, p)), p))
            .collect();
        options.sort_by_key(|&(g, p)| (std::cmp::Reverse(g), p));
        for (_, p) in options {
            let set = table.set(robot, p);
            let gained = self.counts.add(set);
            self.chosen.push(p);
            self.descend(depth + 1, value + gained);
            self.chosen.pop();
            self.counts.remove(set);
        }
    }
}
