//! Coverage sets: which targets each (robot, primitive) pair would see, and the objective.
//!
//! The objective `f(U)` is the number of distinct targets in the union of the chosen
//! primitives' sets: monotone and submodular, so greedy is a 1/2-approximation. Sets are
//! small (about nine targets on the paper's map) while maps hold thousands of targets, so a
//! set is a sorted list of dense target indices and the running union a bitset over them:
//! a marginal gain costs one bit test per member, independent of the map's size.

use crate::geometry::{Cell, Geometry, Rect};
use crate::{Primitive, TargetId};

/// The targets one (robot, primitive) pair would cover, as sorted dense indices.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CoverageSet<'a>(&'a [u32]);

impl<'a> CoverageSet<'a> {
    /// Dense indices of the covered targets, ascending.
    pub fn members(&self) -> &'a [u32] {
        self.0
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Whether every member of `self` is a member of `other`.
    pub fn is_subset_of(&self, other: CoverageSet<'_>) -> bool {
        let mut rest = other.0;
        self.0.iter().all(|t| match rest.binary_search(t) {
            Ok(i) => {
                rest = &rest[i + 1..];
                true
            }
            Err(_) => false,
        })
    }
}

/// Targets bucketed by row, for rectangle queries in time proportional to the answer.
#[derive(Clone, Debug)]
pub struct TargetIndex {
    /// `(x, id)` sorted by row, then column.
    entries: Vec<(i32, TargetId)>,
    /// `row_start[y]..row_start[y + 1]` are the entries of row `y`.
    row_start: Vec<u32>,
}

impl TargetIndex {
    /// Indexes `targets` on a map of `height` rows; target `i` gets id `i`.
    ///
    /// Targets outside rows `0..height` are never returned by a query.
    pub fn new(targets: &[Cell], height: u32) -> TargetIndex {
        let mut order: Vec<(i32, i32, TargetId)> = targets
            .iter()
            .enumerate()
            .filter(|(_, c)| c.y >= 0 && (c.y as u32) < height)
            .map(|(i, c)| (c.y, c.x, i as TargetId))
            .collect();
        order.sort_unstable();
        let mut row_start = vec![0u32; height as usize + 1];
        for &(y, _, _) in &order {
            row_start[y as usize + 1] += 1;
        }
        for y in 0..height as usize {
            row_start[y + 1] += row_start[y];
        }
        TargetIndex {
            entries: order.into_iter().map(|(_, x, id)| (x, id)).collect(),
            row_start,
        }
    }

    /// Calls `found` with the id of every indexed target inside `rect` (edges included).
    pub fn query(&self, rect: &Rect, mut found: impl FnMut(TargetId)) {
        let rows = self.row_start.len() as i32 - 1;
        for y in rect.y0.max(0)..=rect.y1.min(rows - 1) {
            let row = &self.entries
                [self.row_start[y as usize] as usize..self.row_start[y as usize + 1] as usize];
            let first = row.partition_point(|&(x, _)| x < rect.x0);
            for &(x, id) in &row[first..] {
                if x > rect.x1 {
                    break;
                }
                found(id);
            }
        }
    }
}

/// The coverage sets of a team: five per robot, in primitive order.
///
/// Target indices are dense (`0..target_bound()`), so a [`CoveredTargets`] bitset can track
/// a union. A table built from a world uses the world's target ids; one built from observed
/// sets ([`CoverageTable::from_sets`]) renumbers the ids it sees.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CoverageTable {
    robots: usize,
    target_bound: usize,
    /// `offsets[5 r + p]..offsets[5 r + p + 1]` index the members of set (r, p) in `members`.
    offsets: Vec<u32>,
    members: Vec<u32>,
}

impl CoverageTable {
    /// The coverage sets of robots at `robots` over the targets in `targets`, of which there
    /// are `target_count`.
    pub fn build(
        geometry: &Geometry,
        robots: &[Cell],
        targets: &TargetIndex,
        target_count: usize,
    ) -> CoverageTable {
        let mut offsets = Vec::with_capacity(robots.len() * Primitive::COUNT + 1);
        let mut members = Vec::with_capacity(robots.len() * Primitive::COUNT * 12);
        offsets.push(0);
        for &robot in robots {
            for primitive in Primitive::ALL {
                let start = members.len();
                targets.query(&geometry.sweep(robot, primitive), |id| members.push(id));
                members[start..].sort_unstable();
                offsets.push(members.len() as u32);
            }
        }
        CoverageTable {
            robots: robots.len(),
            target_bound: target_count,
            offsets,
            members,
        }
    }

    /// A table from explicit per-robot sets, as a robot assembles from its own camera and its
    /// neighbours' messages. Ids may be any values; they are renumbered densely.
    pub fn from_sets<'s, I, S>(sets: I) -> CoverageTable
    where
        I: IntoIterator<Item = [S; Primitive::COUNT]>,
        S: AsRef<[TargetId]> + 's,
    {
        let mut dense = std::collections::HashMap::<TargetId, u32>::new();
        let mut offsets = vec![0u32];
        let mut members = Vec::new();
        let mut robots = 0;
        for robot_sets in sets {
            robots += 1;
            for set in robot_sets {
                let mut ids: Vec<u32> = set
                    .as_ref()
                    .iter()
                    .map(|&id| {
                        let next = dense.len() as u32;
                        *dense.entry(id).or_insert(next)
                    })
                    .collect();
                ids.sort_unstable();
                // A sensor may report one target twice; a set holds it once.
                ids.dedup();
                members.extend_from_slice(&ids);
                offsets.push(members.len() as u32);
            }
        }
        CoverageTable {
            robots,
            target_bound: dense.len(),
            offsets,
            members,
        }
    }

    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.robots
    }

    /// One more than the largest target index a set may hold.
    pub fn target_bound(&self) -> usize {
        self.target_bound
    }

    /// The set robot `robot` covers with `primitive`.
    pub fn set(&self, robot: usize, primitive: Primitive) -> CoverageSet<'_> {
        let k = robot * Primitive::COUNT + primitive.index();
        CoverageSet(&self.members[self.offsets[k] as usize..self.offsets[k + 1] as usize])
    }

    /// The objective `f(U)`: distinct targets covered when robot `i` executes `actions[i]`.
    pub fn objective(&self, actions: &[Primitive]) -> usize {
        self.covered(actions).count()
    }

    /// The targets covered when robot `i` executes `actions[i]`: which ones, not only how
    /// many (what a picture of the step colours).
    pub fn covered(&self, actions: &[Primitive]) -> CoveredTargets {
        let mut covered = CoveredTargets::new(self.target_bound);
        for (robot, &action) in actions.iter().enumerate() {
            covered.insert(self.set(robot, action));
        }
        covered
    }
}

/// A union of coverage sets under construction, as a bitset over dense target indices.
#[derive(Clone, Debug)]
pub struct CoveredTargets {
    words: Vec<u64>,
    count: usize,
}

impl CoveredTargets {
    /// An empty union over target indices `0..bound`.
    pub fn new(bound: usize) -> CoveredTargets {
        CoveredTargets {
            words: vec![0; bound.div_ceil(64)],
            count: 0,
        }
    }

    fn has(&self, t: u32) -> bool {
        self.words[(t / 64) as usize] >> (t % 64) & 1 == 1
    }

    /// Whether target index `t` is covered (`false` beyond the bound).
    pub fn contains(&self, t: u32) -> bool {
        (t as usize) < self.words.len() * 64 && self.has(t)
    }

    /// How many members of `set` are not yet covered: the marginal gain of adding it.
    pub fn gain(&self, set: CoverageSet<'_>) -> usize {
        set.members().iter().filter(|&&t| !self.has(t)).count()
    }

    /// Adds the members of `set` and returns the gain.
    pub fn insert(&mut self, set: CoverageSet<'_>) -> usize {
        let mut gained = 0;
        for &t in set.members() {
            let word = &mut self.words[(t / 64) as usize];
            let bit = 1u64 << (t % 64);
            if *word & bit == 0 {
                *word |= bit;
                gained += 1;
            }
        }
        self.count += gained;
        gained
    }

    /// Number of distinct targets covered.
    pub fn count(&self) -> usize {
        self.count
    }
}

/// How many chosen sets hold each target: a union that can also give a set back, for a
/// search over joint choices (the optimum) or a robot's gain with the others held (soft
/// labels).
#[derive(Clone, Debug)]
pub struct CoverCounts {
    counts: Vec<u16>,
}

impl CoverCounts {
    /// No set chosen, over target indices `0..bound`.
    pub fn new(bound: usize) -> CoverCounts {
        CoverCounts {
            counts: vec![0; bound],
        }
    }

    /// Distinct targets held by some chosen set.
    pub fn covered(&self) -> usize {
        self.counts.iter().filter(|&&c| c > 0).count()
    }

    /// How many members of `set` no chosen set holds: the marginal gain of adding it.
    pub fn gain(&self, set: CoverageSet<'_>) -> usize {
        set.members()
            .iter()
            .filter(|&&t| self.counts[t as usize] == 0)
            .count()
    }

    /// Chooses `set` and returns its gain.
    pub fn add(&mut self, set: CoverageSet<'_>) -> usize {
        let mut gained = 0;
        for &t in set.members() {
            let c = &mut self.counts[t as usize];
            gained += usize::from(*c == 0);
            *c += 1;
        }
        gained
    }

    /// Gives back `set`, which must have been added.
    pub fn remove(&mut self, set: CoverageSet<'_>) {
        for &t in set.members() {
            self.counts[t as usize] -= 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Grid;

    fn paper(side: u32) -> Geometry {
        Geometry {
            grid: Grid::new(side, side),
            move_length: 20,
            half_width: 6,
        }
    }

    #[test]
    fn targets_on_rectangle_edges_are_covered() {
        let g = paper(100);
        let robot = Cell::new(50, 50);
        // Stay square is x, y in 44..=56: corners and edges in, one step outside out.
        let targets = [
            Cell::new(44, 44),
            Cell::new(56, 56),
            Cell::new(44, 56),
            Cell::new(50, 43),
            Cell::new(57, 50),
            Cell::new(50, 24), // top edge of the Up strip
            Cell::new(50, 23), // just outside it
        ];
        let index = TargetIndex::new(&targets, 100);
        let table = CoverageTable::build(&g, &[robot], &index, targets.len());
        assert_eq!(table.set(0, Primitive::Stay).members(), &[0, 1, 2]);
        assert_eq!(table.set(0, Primitive::Up).members(), &[0, 1, 2, 3, 5]);
        assert_eq!(table.set(0, Primitive::Right).members(), &[0, 1, 2, 4]);
    }

    #[test]
    fn sets_are_exactly_the_targets_inside_each_sweep() {
        // A deterministic scatter of targets (some on shared cells) and robots near borders.
        let g = paper(60);
        let targets: Vec<Cell> = (0..400)
            .map(|i: i32| Cell::new((i * 37 + i / 7) % 60, (i * 11 + i * i) % 60))
            .collect();
        let robots: Vec<Cell> = (0..30)
            .map(|i: i32| Cell::new((i * 23) % 60, (i * 41 + 3) % 60))
            .collect();
        let index = TargetIndex::new(&targets, 60);
        let table = CoverageTable::build(&g, &robots, &index, targets.len());
        for (r, &robot) in robots.iter().enumerate() {
            for p in Primitive::ALL {
                let rect = g.sweep(robot, p);
                let expected: Vec<u32> = (0..targets.len() as u32)
                    .filter(|&t| rect.contains(targets[t as usize]))
                    .collect();
                assert_eq!(table.set(r, p).members(), &expected[..], "robot {r} {p}");
            }
        }
    }

    #[test]
    fn objective_counts_distinct_targets() {
        let table = CoverageTable::from_sets([
            [vec![], vec![1, 2], vec![], vec![], vec![]],
            [vec![2, 3], vec![], vec![], vec![], vec![9]],
        ]);
        assert_eq!(table.objective(&[Primitive::Up, Primitive::Stay]), 3);
        assert_eq!(table.objective(&[Primitive::Up, Primitive::Right]), 3);
        assert_eq!(table.objective(&[Primitive::Stay, Primitive::Right]), 1);
    }

    #[test]
    fn covered_names_the_targets_the_objective_counts() {
        let table = CoverageTable::from_sets([
            [vec![], vec![1, 2], vec![], vec![], vec![]],
            [vec![2, 3], vec![], vec![], vec![], vec![9]],
        ]);
        // Dense ids in order of appearance: 1 -> 0, 2 -> 1, 3 -> 2, 9 -> 3.
        let covered = table.covered(&[Primitive::Up, Primitive::Right]);
        assert_eq!(covered.count(), 3);
        let members: Vec<u32> = (0..6).filter(|&t| covered.contains(t)).collect();
        assert_eq!(members, [0, 1, 3]);
        assert!(!covered.contains(1000));
    }

    #[test]
    fn from_sets_removes_repeated_ids() {
        let table = CoverageTable::from_sets([[vec![7, 7, 3], vec![], vec![], vec![], vec![]]]);
        assert_eq!(table.set(0, Primitive::Stay).len(), 2);
        assert_eq!(table.target_bound(), 2);
    }

    #[test]
    fn subset_test() {
        let a = CoverageSet(&[1, 4, 9]);
        let b = CoverageSet(&[0, 1, 2, 4, 8, 9]);
        assert!(a.is_subset_of(b));
        assert!(!b.is_subset_of(a));
        assert!(CoverageSet(&[]).is_subset_of(a));
    }
}
