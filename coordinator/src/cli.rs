//! The coordinator's evaluation and figure commands, as library functions.

use crate::eval::GnnPolicy;
use crate::figures;
use anyhow::Context;
use models::Bundle;
use std::path::{Path, PathBuf};
use tracking::planner::Planner;
use world_sim::Scenario;
use world_sim::compare::{Classical, CompareSpec, Policy, Report, compare};

/// What `coordinator eval` compares.
#[derive(Clone, Debug)]
pub struct EvalSpec {
    pub weights: Option<PathBuf>,
    pub scenario: String,
    pub robots: Vec<usize>,
    pub trials: usize,
    pub seed: u64,
    pub planners: Vec<Planner>,
    pub json: Option<PathBuf>,
}

/// The planners compared by default: opt joins when every team is small enough for it.
pub fn default_planners(robots: &[usize]) -> Vec<Planner> {
    let mut planners = Vec::new();
    if robots.iter().all(|&n| n <= 10) {
        planners.push(Planner::Opt);
    }
    planners.extend([
        Planner::Greedy,
        Planner::Decent,
        Planner::Myopic,
        Planner::Random,
    ]);
    planners
}

/// The bundle at `path`, or the shipped default.
pub fn load_bundle(path: Option<&Path>) -> anyhow::Result<Bundle> {
    match path {
        Some(p) => Bundle::load(p).with_context(|| format!("loading the weights {}", p.display())),
        None => Ok(models::default_bundle()),
    }
}

fn run_compare(
    scenario: &str,
    robots: &[usize],
    trials: usize,
    seed: u64,
    planners: &[Planner],
    gnn: &[(&str, &Bundle)],
) -> anyhow::Result<Report> {
    anyhow::ensure!(trials >= 1, "--trials must be at least 1");
    anyhow::ensure!(
        !robots.is_empty() && robots.iter().all(|&n| n >= 1),
        "--robots needs team sizes of at least 1"
    );
    let spec = CompareSpec {
        scenario: Scenario::resolve(scenario)?,
        scenario_name: scenario.to_owned(),
        robots: robots.to_vec(),
        trials,
        seed,
    };
    let mut classical: Vec<Classical> = planners.iter().map(|&p| Classical(p)).collect();
    let mut learned: Vec<GnnPolicy> = gnn
        .iter()
        .map(|(name, b)| GnnPolicy::new(*name, b))
        .collect();
    let mut policies: Vec<&mut dyn Policy> = Vec::new();
    // The GNN row right after greedy's, as in the paper's plots.
    let mut learned_iter = learned.iter_mut();
    for c in classical.iter_mut() {
        let is_greedy = c.0 == Planner::Greedy;
        policies.push(c);
        if is_greedy {
            for l in learned_iter.by_ref() {
                policies.push(l);
            }
        }
    }
    for l in learned_iter {
        policies.push(l);
    }
    let total = robots.len() * trials;
    let progress = indicatif::ProgressBar::new(total as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "comparing [{bar:40}] {pos}/{len} instances, eta {eta}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    let report = compare(&spec, &mut policies, |done, _| {
        progress.set_position(done as u64)
    })?;
    progress.finish_and_clear();
    Ok(report)
}

/// `coordinator eval`: the GNN against the classical planners.
pub fn eval(spec: &EvalSpec) -> anyhow::Result<Report> {
    let bundle = load_bundle(spec.weights.as_deref())?;
    let report = run_compare(
        &spec.scenario,
        &spec.robots,
        spec.trials,
        spec.seed,
        &spec.planners,
        &[("gnn", &bundle)],
    )?;
    if let Some(path) = &spec.json {
        let text = serde_json::to_string_pretty(&report)?;
        world_sim::instance::write_atomically(path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(report)
}

/// `coordinator figures`: Fig. 4 from fresh comparisons, and Table I from per-size bundles.
pub fn figures(
    out: &Path,
    weights: Option<&Path>,
    trials: usize,
    seed: u64,
    table: &[String],
) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let bundle = load_bundle(weights)?;
    let gnn = [("gnn", &bundle)];
    let small = run_compare(
        "paper",
        &[4, 6, 8, 10],
        trials,
        seed,
        &[
            Planner::Opt,
            Planner::Greedy,
            Planner::Decent,
            Planner::Random,
        ],
        &gnn,
    )?;
    let large = run_compare(
        "paper",
        &[20, 30, 40, 50, 100],
        trials,
        seed,
        &[Planner::Greedy, Planner::Decent, Planner::Random],
        &gnn,
    )?;
    for (name, report) in [("fig4-small.json", &small), ("fig4-large.json", &large)] {
        let path = out.join(name);
        let text = serde_json::to_string_pretty(report)?;
        world_sim::instance::write_atomically(&path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    for path in figures::draw_fig4(&small, &large, out)? {
        println!("wrote {}", path.display());
    }
    print!("{}{}", small.table(), large.table());
    if !table.is_empty() {
        let mut sizes = Vec::new();
        let mut bundles = Vec::new();
        for entry in table {
            let (n, file) = entry
                .split_once('=')
                .with_context(|| format!("--table entry `{entry}` is not N=FILE"))?;
            let n: usize = n
                .parse()
                .with_context(|| format!("--table entry `{entry}`: `{n}` is not a team size"))?;
            sizes.push(n);
            bundles.push(Bundle::load(file).with_context(|| format!("--table entry `{entry}`"))?);
        }
        let mut cells = Vec::new();
        for bundle in &bundles {
            let report = run_compare("paper", &sizes, trials, seed, &[], &[("gnn", bundle)])?;
            cells.push(
                sizes
                    .iter()
                    .map(|&n| {
                        report
                            .rows
                            .iter()
                            .find(|r| r.robots == n && r.planner == "gnn")
                            .map_or(f64::NAN, |r| r.ratio_to_greedy)
                    })
                    .collect::<Vec<f64>>(),
            );
        }
        let markdown = figures::table_one(&sizes, &cells);
        let path = out.join("table1.md");
        world_sim::instance::write_atomically(&path, markdown.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        print!("{markdown}");
        println!("wrote {}", path.display());
    }
    Ok(())
}
