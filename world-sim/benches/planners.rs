//! Planner speed on the `paper` scenario, per instance.
//!
//! Each benchmark cycles through a fixed pool of instances drawn as `compare` draws them
//! (seed 0), so a sample is the mean over many different instances rather than one lucky or
//! unlucky draw. `generate+greedy/20` times what the 120,000-instance data set needs per
//! instance.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use tracking::CoverageTable;
use tracking::graph::CommGraph;
use tracking::planner::{decent_choice, greedy, optimum};
use world_sim::Scenario;
use world_sim::compare::draw_instance;

const POOL: usize = 64;

fn pool(robots: usize) -> Vec<(CoverageTable, CommGraph)> {
    let s = Scenario::resolve("paper").expect("the paper preset");
    (0..POOL)
        .map(|i| {
            let w = draw_instance(&s, 0, robots, i).expect("a linked instance");
            (w.coverage_table(), w.graph())
        })
        .collect()
}

fn planners(c: &mut Criterion) {
    let mut group = c.benchmark_group("optimum");
    group.sample_size(20);
    for n in [10, 14] {
        let tables = pool(n);
        let mut i = 0;
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                i = (i + 1) % POOL;
                black_box(optimum(&tables[i].0))
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("greedy");
    for n in [10, 20, 100] {
        let tables = pool(n);
        let mut i = 0;
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                i = (i + 1) % POOL;
                black_box(greedy(&tables[i].0))
            })
        });
    }
    group.finish();

    // One robot's Decent-gre decision (what a robot computes; robots run in parallel).
    let mut group = c.benchmark_group("decent_choice");
    for n in [20, 100] {
        let tables = pool(n);
        let mut i = 0;
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
            b.iter(|| {
                i = (i + 1) % (POOL * n);
                let (table, graph) = &tables[i / n];
                black_box(decent_choice(table, graph, i % n))
            })
        });
    }
    group.finish();

    let s = Scenario::resolve("paper").expect("the paper preset");
    let mut trial = 0;
    c.bench_function("generate+greedy/20", |b| {
        b.iter(|| {
            trial += 1;
            let w = draw_instance(&s, 0, 20, trial).expect("a linked instance");
            let table = w.coverage_table();
            black_box(table.objective(&greedy(&table)))
        })
    });
}

criterion_group!(benches, planners);
criterion_main!(benches);
