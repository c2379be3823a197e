//! Rendering speed: 200 steps of a team of 100 on `paper` (a 223 x 223 map with about a
//! thousand targets) drawn into an animated GIF, as `world-sim render --out` does.
//!
//! The record is the centralized greedy's episode, played in-process (`world-sim play`).

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use episode::render::{Outputs, RenderOptions, StepRange, render};
use std::time::Duration;
use world_sim::Scenario;
use world_sim::serve::{Episode, greedy_record};

fn rendering(c: &mut Criterion) {
    let scenario = Scenario::resolve("paper").expect("the paper preset");
    let mut episode = Episode::new(&scenario, 100, 0).expect("a linked instance");
    let records = greedy_record(&mut episode, 200).expect("an in-process episode");
    let dir = tempfile::tempdir().expect("a scratch directory");
    let gif = dir.path().join("episode.gif");
    let mut group = c.benchmark_group("render");
    // One render is seconds long: ten samples of one render each.
    group.sample_size(10);
    group.sampling_mode(SamplingMode::Flat);
    group.measurement_time(Duration::from_secs(40));
    group.bench_function("gif/N=100/200 steps", |b| {
        b.iter(|| {
            render(
                &records,
                StepRange::ALL,
                Outputs {
                    gif: Some(&gif),
                    png_dir: None,
                },
                RenderOptions::default(),
                |_, _| {},
            )
            .expect("rendered")
        })
    });
    group.finish();
}

criterion_group!(benches, rendering);
criterion_main!(benches);
