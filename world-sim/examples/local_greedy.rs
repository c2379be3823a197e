//! What a robot could decide from everything it might be told: the centralized greedy run by
//! each robot over what it knows, its own choice kept.
//!
//! Robot `i` knows the coverage sets of the robots within `k` hops of it on the
//! communication graph (unbounded messages over `k` exchanges) and, with `--sensed`, the
//! positions of every robot those robots sense, whose sets it can compute only over the
//! targets it was told of. It runs greedy over them and executes its own primitive. The
//! ratios to the centralized greedy bound what the learned policy's messages could be worth
//! if they carried everything, and show what it learns beyond them.
//!
//! `cargo run --release --example local_greedy -- [--sensed] [SCENARIO] [TRIALS]`

use std::collections::HashSet;
use tracking::graph::CommGraph;
use tracking::planner::{decent, greedy};
use tracking::{CoverageTable, Primitive};
use world_sim::Scenario;
use world_sim::compare::draw_instance;

/// The comparisons' held-out seed (`docs/results.md`, "The shipped default bundle").
const SEED: u64 = 4_200_017;
/// Exchanges a robot may be told over; 100 reaches every robot of its component.
const HOPS: [usize; 5] = [0, 1, 2, 3, 100];

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let sensed = args.iter().any(|a| a == "--sensed");
    args.retain(|a| a != "--sensed");
    let scenario = args.first().map_or("paper", String::as_str);
    let trials: usize = args
        .get(1)
        .map_or(Ok(300), |t| t.parse())
        .unwrap_or_else(|e| {
            eprintln!("local_greedy: TRIALS: {e}");
            std::process::exit(2)
        });
    let scenario = Scenario::resolve(scenario).unwrap_or_else(|e| {
        eprintln!("local_greedy: {e}");
        std::process::exit(2)
    });
    println!("ratio to greedy, {trials} instances a team size (seed {SEED}); sensed = {sensed}");
    println!("   N  decent  k = 0  k = 1  k = 2  k = 3  component");
    for robots in [20, 50, 100] {
        let (mut greedy_total, mut decent_total) = (0usize, 0usize);
        let mut local = [0usize; HOPS.len()];
        for trial in 0..trials {
            let world = draw_instance(&scenario, SEED, robots, trial).unwrap_or_else(|e| {
                eprintln!("local_greedy: {e}");
                std::process::exit(2)
            });
            let table = world.coverage_table();
            let graph = world.graph();
            let sensing = CommGraph::new(&world.robots, world.robot.sensing_range);
            greedy_total += table.objective(&greedy(&table));
            decent_total += table.objective(&decent(&table, &graph));
            for (total, hops) in local.iter_mut().zip(HOPS) {
                let actions: Vec<Primitive> = (0..robots)
                    .map(|i| {
                        let told = within_hops(&graph, i, hops);
                        local_choice(&table, &told, sensed.then_some(&sensing), i)
                    })
                    .collect();
                *total += table.objective(&actions);
            }
        }
        let ratio = |covered: usize| covered as f64 / greedy_total.max(1) as f64;
        print!("{robots:>4}  {:>6.3}", ratio(decent_total));
        for covered in local {
            print!("  {:>5.3}", ratio(covered));
        }
        println!();
    }
}

/// Robot `robot` and every robot at most `hops` links from it.
fn within_hops(graph: &CommGraph, robot: usize, hops: usize) -> Vec<usize> {
    let mut seen = vec![false; graph.len()];
    seen[robot] = true;
    let (mut all, mut front) = (vec![robot], vec![robot]);
    for _ in 0..hops {
        let mut next = Vec::new();
        for &r in &front {
            for &j in graph.neighbours(r) {
                if !std::mem::replace(&mut seen[j as usize], true) {
                    next.push(j as usize);
                }
            }
        }
        all.extend_from_slice(&next);
        front = next;
    }
    all
}

/// Greedy over the robots `told` (and those they sense), each robot's sets cut to the
/// targets the told robots see; `robot`'s own choice.
fn local_choice(
    table: &CoverageTable,
    told: &[usize],
    sensing: Option<&CommGraph>,
    robot: usize,
) -> Primitive {
    let known: HashSet<u32> = told
        .iter()
        .flat_map(|&r| Primitive::ALL.map(|p| table.set(r, p).members().to_vec()))
        .flatten()
        .collect();
    let mut robots = told.to_vec();
    if let Some(sensing) = sensing {
        for &r in told {
            robots.extend(sensing.neighbours(r).iter().map(|&j| j as usize));
        }
    }
    robots.sort_unstable();
    robots.dedup();
    let local = CoverageTable::from_sets(robots.iter().map(|&r| {
        Primitive::ALL.map(|p| {
            let set = table.set(r, p).members().iter();
            set.copied()
                .filter(|t| known.contains(t))
                .collect::<Vec<u32>>()
        })
    }));
    let me = robots
        .binary_search(&robot)
        .expect("the robot knows itself");
    greedy(&local)[me]
}
