//! Properties of the objective and the planners on random coverage tables.

use proptest::prelude::*;
use tracking::coverage::{CoverageTable, CoveredTargets};
use tracking::graph::CommGraph;
use tracking::planner::{decent_choice, greedy, optimum, polished, sequential_greedy};
use tracking::{Primitive, RobotId};

/// Five sets per robot over a small universe, so that sets overlap often.
fn sets(
    robots: std::ops::Range<usize>,
    universe: u32,
) -> impl Strategy<Value = Vec<[Vec<u32>; 5]>> {
    let set = || prop::collection::vec(0..universe, 0..8);
    prop::collection::vec([set(), set(), set(), set(), set()], robots)
}

fn table(sets: &[[Vec<u32>; 5]]) -> CoverageTable {
    CoverageTable::from_sets(sets.iter().cloned())
}

/// The textbook greedy: N rounds, each scanning every unassigned (robot, primitive) in
/// order and keeping the first strictly larger gain (ties to the lowest robot, then the
/// lowest primitive).
fn plain_greedy(table: &CoverageTable) -> Vec<Primitive> {
    let n = table.robots();
    let mut covered = CoveredTargets::new(table.target_bound());
    let mut actions: Vec<Option<Primitive>> = vec![None; n];
    for _ in 0..n {
        let mut best: Option<(usize, usize, Primitive)> = None;
        for (r, action) in actions.iter().enumerate() {
            if action.is_some() {
                continue;
            }
            for p in Primitive::ALL {
                let g = covered.gain(table.set(r, p));
                if best.is_none_or(|(bg, _, _)| g > bg) {
                    best = Some((g, r, p));
                }
            }
        }
        let (_, r, p) = best.expect("an unassigned robot is left");
        covered.insert(table.set(r, p));
        actions[r] = Some(p);
    }
    actions.into_iter().map(|a| a.expect("assigned")).collect()
}

/// The best objective over all 5^N joint choices.
fn brute_force(table: &CoverageTable) -> usize {
    let n = table.robots();
    let mut best = 0;
    let mut actions = vec![Primitive::Stay; n];
    for code in 0..5usize.pow(n as u32) {
        let mut c = code;
        for a in &mut actions {
            *a = Primitive::ALL[c % 5];
            c /= 5;
        }
        best = best.max(table.objective(&actions));
    }
    best
}

/// `f` of an arbitrary set of (robot, primitive) elements.
fn f(table: &CoverageTable, elements: &[(usize, Primitive)]) -> usize {
    let mut covered = CoveredTargets::new(table.target_bound());
    for &(r, p) in elements {
        covered.insert(table.set(r, p));
    }
    covered.count()
}

proptest! {
    #[test]
    fn lazy_greedy_equals_plain_greedy(sets in sets(1..25, 40)) {
        let t = table(&sets);
        prop_assert_eq!(greedy(&t), plain_greedy(&t));
    }

    #[test]
    fn lazy_greedy_equals_plain_greedy_with_many_ties(sets in sets(1..25, 6)) {
        let t = table(&sets);
        prop_assert_eq!(greedy(&t), plain_greedy(&t));
    }

    #[test]
    fn opt_is_at_least_greedy_and_greedy_at_least_half_of_opt(sets in sets(1..10, 30)) {
        let t = table(&sets);
        let opt = t.objective(&optimum(&t));
        let gre = t.objective(&greedy(&t));
        prop_assert!(opt >= gre, "opt {} < greedy {}", opt, gre);
        prop_assert!(2 * gre >= opt, "greedy {} < opt {} / 2", gre, opt);
    }

    #[test]
    fn polished_is_between_greedy_and_opt_and_no_robot_alone_improves_it(sets in sets(1..10, 30)) {
        let t = table(&sets);
        let actions = polished(&t);
        let (pol, gre) = (t.objective(&actions), t.objective(&greedy(&t)));
        prop_assert!(gre <= pol && pol <= t.objective(&optimum(&t)));
        for robot in 0..t.robots() {
            for p in Primitive::ALL {
                let mut other = actions.clone();
                other[robot] = p;
                prop_assert!(t.objective(&other) <= pol, "robot {} gains by {:?}", robot, p);
            }
        }
    }

    #[test]
    fn opt_equals_brute_force(sets in sets(1..7, 25)) {
        let t = table(&sets);
        let actions = optimum(&t);
        prop_assert_eq!(actions.len(), t.robots());
        prop_assert_eq!(t.objective(&actions), brute_force(&t));
    }

    #[test]
    fn objective_is_monotone_and_submodular(
        sets in sets(1..8, 30),
        picks in prop::collection::vec((any::<prop::sample::Index>(), 0..5usize, any::<bool>()), 0..12),
        extra in (any::<prop::sample::Index>(), 0..5usize),
    ) {
        let t = table(&sets);
        let n = t.robots();
        // B is every pick, A the picks flagged true: A ⊆ B.
        let b: Vec<(usize, Primitive)> =
            picks.iter().map(|(r, p, _)| (r.index(n), Primitive::ALL[*p])).collect();
        let a: Vec<(usize, Primitive)> = picks
            .iter()
            .filter(|(_, _, in_a)| *in_a)
            .map(|(r, p, _)| (r.index(n), Primitive::ALL[*p]))
            .collect();
        let e = (extra.0.index(n), Primitive::ALL[extra.1]);
        let with = |s: &[(usize, Primitive)]| [s, &[e]].concat();
        prop_assert!(f(&t, &a) <= f(&t, &b));
        prop_assert!(f(&t, &with(&a)) - f(&t, &a) >= f(&t, &with(&b)) - f(&t, &b));
    }

    #[test]
    fn decent_choice_ignores_non_neighbours(
        sets in sets(2..12, 30),
        edges in prop::collection::vec((any::<prop::sample::Index>(), any::<prop::sample::Index>()), 0..20),
        robot in any::<prop::sample::Index>(),
        replacement in sets(12..13, 30),
    ) {
        let n = sets.len();
        let mut lists = vec![Vec::<RobotId>::new(); n];
        for (i, j) in &edges {
            let (i, j) = (i.index(n), j.index(n));
            if i != j {
                lists[i].push(j as RobotId);
                lists[j].push(i as RobotId);
            }
        }
        let graph = CommGraph::from_neighbours(lists);
        let r = robot.index(n);
        let before = decent_choice(&table(&sets), &graph, r);
        let mut changed = sets.clone();
        for (k, robot_sets) in changed.iter_mut().enumerate() {
            if k != r && !graph.neighbours(r).contains(&(k as RobotId)) {
                *robot_sets = replacement[k].clone();
            }
        }
        prop_assert_eq!(decent_choice(&table(&changed), &graph, r), before);
    }

    #[test]
    fn decent_choice_is_the_last_step_of_a_sequential_greedy_over_the_neighbourhood(
        sets in sets(1..12, 30),
    ) {
        // With everyone linked, robot r's order is all other robots ascending, then r.
        let n = sets.len();
        let t = table(&sets);
        let graph = CommGraph::from_neighbours(
            (0..n).map(|i| (0..n).filter(|&j| j != i).map(|j| j as RobotId).collect()).collect(),
        );
        for r in 0..n {
            let mut order: Vec<usize> = (0..n).filter(|&j| j != r).collect();
            order.push(r);
            prop_assert_eq!(decent_choice(&t, &graph, r), *sequential_greedy(&t, &order).last().unwrap());
        }
    }
}

#[test]
fn opt_beats_greedy_where_greedy_is_fooled() {
    // Robot 0 and robot 1 both gain 2 with {1, 2}; the tie goes to robot 0, after which
    // robot 1 gains nothing. Optimal: robot 0 takes {3} (up) and leaves {1, 2} to robot 1.
    let t = CoverageTable::from_sets([
        [vec![1, 2], vec![3], vec![], vec![], vec![]],
        [vec![1, 2], vec![], vec![], vec![], vec![]],
    ]);
    assert_eq!(greedy(&t), vec![Primitive::Stay, Primitive::Stay]);
    assert_eq!(t.objective(&greedy(&t)), 2);
    assert_eq!(optimum(&t), vec![Primitive::Up, Primitive::Stay]);
    assert_eq!(t.objective(&optimum(&t)), 3);
}
