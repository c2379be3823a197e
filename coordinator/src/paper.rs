//! `coordinator figures`: the paper's Fig. 4 from fresh comparisons and its Table I from
//! bundles trained on each team size, written as JSON, SVG and Markdown.

use crate::eval::{EvalError, GnnSetup, compare_with_gnn, load_bundle};
use crate::figures::{self, FigureError};
use crate::{WriteFileError, write_file};
use models::{Bundle, BundleError};
use std::path::{Path, PathBuf};
use tracking::PolicyKind;
use world_sim::compare::Report;

/// The paper's figures could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PaperError {
    #[error("creating {}", path.display())]
    CreateDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Eval(#[from] EvalError),
    #[error(transparent)]
    Figure(#[from] FigureError),
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    #[error(transparent)]
    Write(#[from] WriteFileError),
    #[error("--table entry `{entry}` is not N=FILE")]
    TableEntry { entry: String },
    #[error("--table entry `{entry}`: `{size}` is not a team size")]
    TableSize {
        entry: String,
        size: String,
        #[source]
        source: std::num::ParseIntError,
    },
    #[error("reading {}", path.display())]
    ReadReport {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{} is not a comparison report: {source}", path.display())]
    BadReport {
        path: PathBuf,
        source: serde_json::Error,
    },
    #[error("--table entry `{entry}`")]
    TableBundle {
        entry: String,
        #[source]
        source: BundleError,
    },
}

/// `coordinator figures`: Fig. 4 from fresh comparisons, and Table I from per-size bundles.
pub fn figures(
    out: &Path,
    weights: Option<&Path>,
    trials: usize,
    seed: u64,
    table: &[String],
) -> Result<(), PaperError> {
    std::fs::create_dir_all(out).map_err(|source| PaperError::CreateDir {
        path: out.to_path_buf(),
        source,
    })?;
    let bundle = load_bundle(weights, "paper")?;
    fig4(out, &bundle, trials, seed)?;
    if !table.is_empty() {
        table_one(out, trials, seed, table)?;
    }
    Ok(())
}

/// Redraws Fig. 4 from the reports a run of [`figures`] left in `out`, without computing
/// them again: for a change of how the figure looks.
pub fn redraw_fig4(out: &Path) -> Result<(), PaperError> {
    let read = |name: &str| {
        let path = out.join(name);
        let text = std::fs::read_to_string(&path).map_err(|source| PaperError::ReadReport {
            path: path.clone(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|source| PaperError::BadReport { path, source })
    };
    let (small, large) = (read("fig4-small.json")?, read("fig4-large.json")?);
    for path in figures::draw_fig4(&small, &large, out)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// Fig. 4: small teams (with the optimum) and large teams, the GNN against the classical planners.
fn fig4(out: &Path, bundle: &Bundle, trials: usize, seed: u64) -> Result<(), PaperError> {
    let gnn = [(PolicyKind::Gnn.name(), bundle)];
    let small = compare_with_gnn(
        "paper",
        &[4, 6, 8, 10],
        trials,
        seed,
        &[
            PolicyKind::Optimum,
            PolicyKind::Greedy,
            PolicyKind::Decent,
            PolicyKind::Random,
        ],
        &gnn,
        GnnSetup::default(),
    )?;
    let large = compare_with_gnn(
        "paper",
        &[20, 30, 40, 50, 100],
        trials,
        seed,
        &[PolicyKind::Greedy, PolicyKind::Decent, PolicyKind::Random],
        &gnn,
        GnnSetup::default(),
    )?;
    for (name, report) in [("fig4-small.json", &small), ("fig4-large.json", &large)] {
        let text = serde_json::to_string_pretty(report)?;
        write_file(&out.join(name), text.as_bytes())?;
    }
    for path in figures::draw_fig4(&small, &large, out)? {
        println!("wrote {}", path.display());
    }
    print!("{}{}", small.table(), large.table());
    Ok(())
}

/// Table I: each `N=FILE` bundle's ratio to greedy at every listed team size.
fn table_one(out: &Path, trials: usize, seed: u64, table: &[String]) -> Result<(), PaperError> {
    let mut sizes = Vec::new();
    let mut bundles = Vec::new();
    for entry in table {
        let (n, bundle) = table_entry(entry)?;
        sizes.push(n);
        bundles.push(bundle);
    }
    let mut cells = Vec::new();
    for bundle in &bundles {
        let report = compare_with_gnn(
            "paper",
            &sizes,
            trials,
            seed,
            &[],
            &[(PolicyKind::Gnn.name(), bundle)],
            GnnSetup::default(),
        )?;
        cells.push(gnn_ratios(&report, &sizes));
    }
    let markdown = figures::table_one(&sizes, &cells);
    let path = out.join("table1.md");
    write_file(&path, markdown.as_bytes())?;
    print!("{markdown}");
    println!("wrote {}", path.display());
    Ok(())
}

/// A `--table` entry `N=FILE`: the team size and its bundle.
fn table_entry(entry: &str) -> Result<(usize, Bundle), PaperError> {
    let (n, file) = entry
        .split_once('=')
        .ok_or_else(|| PaperError::TableEntry {
            entry: entry.to_owned(),
        })?;
    let n: usize = n.parse().map_err(|source| PaperError::TableSize {
        entry: entry.to_owned(),
        size: n.to_owned(),
        source,
    })?;
    let bundle = Bundle::load(file).map_err(|source| PaperError::TableBundle {
        entry: entry.to_owned(),
        source,
    })?;
    Ok((n, bundle))
}

/// The GNN row's ratio to greedy at each of `sizes` (NaN where it has none).
fn gnn_ratios(report: &Report, sizes: &[usize]) -> Vec<f64> {
    sizes
        .iter()
        .map(|&n| {
            report
                .rows
                .iter()
                .find(|r| r.robots == n && r.planner == PolicyKind::Gnn.name())
                .map_or(f64::NAN, |r| r.ratio_to_greedy)
        })
        .collect()
}
