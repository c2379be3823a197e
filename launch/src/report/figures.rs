//! `launch report`: the figures of launch reports, each written as SVG and PNG.
//!
//! - `latency`: for each report (one per team size N), the distribution of every robot's
//!   decision latency on a log scale (bars per log bin), each robot's median as a dot, and
//!   the p50 and p99 of all decisions marked.
//! - `coverage`: for each report, the targets the policy covered at each step against what
//!   the centralized greedy covers on the same state.

use crate::report::Report;
use crate::report::log_histogram::LogHistogram;
use crate::report::summary::StepCoverage;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

/// A figure that could not be made, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    #[error("cannot read report {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("report {path}: {message}")]
    Invalid { path: String, message: String },
    #[error("cannot draw {path}: {message}")]
    Draw { path: String, message: String },
    #[error("cannot write {path}: {source}")]
    Write {
        path: String,
        source: std::io::Error,
    },
}

impl FigureError {
    /// Whether the reports given were at fault (rather than the output).
    pub fn is_bad_input(&self) -> bool {
        matches!(self, FigureError::Read { .. } | FigureError::Invalid { .. })
    }
}

/// What the figures show of one report.
#[derive(Clone, Debug, PartialEq)]
pub struct ReportFigures {
    pub robots: u32,
    pub policy: String,
    pub steps: u64,
    pub coverage_ratio: Option<f64>,
    pub histogram: LogHistogram,
    pub p50_us: f64,
    pub p99_us: f64,
    /// Each robot's median decision latency, by id.
    pub robot_p50_us: Vec<f64>,
    pub per_step: Vec<StepCoverage>,
}

impl ReportFigures {
    /// The figures' data of `report`, or why it has none; `path` names it in errors.
    pub fn of(report: &Report, path: &str) -> Result<ReportFigures, FigureError> {
        let invalid = |message: &str| FigureError::Invalid {
            path: path.to_owned(),
            message: message.to_owned(),
        };
        let older = "(a report of an older launch, or of a run with no step): run the launch again";
        let histogram = report
            .summary
            .decision_histogram_us
            .clone()
            .ok_or_else(|| invalid(&format!("has no decision latency distribution {older}")))?;
        let latency = report
            .summary
            .decision_us
            .ok_or_else(|| invalid(&format!("has no decision latency {older}")))?;
        if report.summary.per_step.is_empty() {
            return Err(invalid(&format!("has no per-step coverage {older}")));
        }
        Ok(ReportFigures {
            robots: report.robots,
            policy: report.policies.join("+"),
            steps: report.summary.steps,
            coverage_ratio: report.summary.coverage_ratio,
            histogram,
            p50_us: latency.p50,
            p99_us: latency.p99,
            robot_p50_us: report
                .per_robot
                .iter()
                .filter_map(|r| r.figures.decision_p50_us)
                .collect(),
            per_step: report.summary.per_step.clone(),
        })
    }

    /// Reads the report at `path`.
    pub fn load(path: &Path) -> Result<ReportFigures, FigureError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| FigureError::Read {
            path: shown.clone(),
            source,
        })?;
        let report: Report = serde_json::from_str(&text).map_err(|e| FigureError::Invalid {
            path: shown.clone(),
            message: format!("not a launch report: {e}"),
        })?;
        ReportFigures::of(&report, &shown)
    }
}

const BLUE: RGBColor = RGBColor(0x1f, 0x77, 0xb4);
const RED: RGBColor = RGBColor(0xd6, 0x27, 0x28);
const INK: RGBColor = RGBColor(0x20, 0x20, 0x20);
const TITLE: u32 = 56;

/// One of the figures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Figure {
    Latency,
    Coverage,
}

impl Figure {
    pub const ALL: [Figure; 2] = [Figure::Latency, Figure::Coverage];

    /// The file name without extension.
    pub fn name(self) -> &'static str {
        match self {
            Figure::Latency => "latency",
            Figure::Coverage => "coverage",
        }
    }

    /// Width and height in pixels for `reports` reports.
    pub fn size(self, reports: usize) -> (u32, u32) {
        match self {
            Figure::Latency => (960, 580),
            Figure::Coverage => (960, TITLE + 250 * reports as u32),
        }
    }

    fn draw<DB: DrawingBackend>(
        self,
        root: &DrawingArea<DB, Shift>,
        reports: &[ReportFigures],
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        root.fill(&WHITE)?;
        let (top, body) = root.split_vertically(TITLE);
        let (title, note) = match self {
            Figure::Latency => (
                "Decision latency per robot (observation received to action sent)",
                "bars: all decisions of all robots per log bin; dots: each robot's median, by id; lines: p50 (black) and p99 (red)",
            ),
            Figure::Coverage => (
                "Targets covered per step: the policy against the centralized greedy",
                "greedy is computed on the same state at every step; the ratio is over the whole episode",
            ),
        };
        top.draw(&Text::new(
            title,
            (14, 8),
            ("sans-serif", 19)
                .into_font()
                .style(FontStyle::Bold)
                .color(&INK),
        ))?;
        top.draw(&Text::new(
            note,
            (14, 34),
            ("sans-serif", 13).into_font().color(&INK),
        ))?;
        match self {
            Figure::Latency => draw_latency(&body, reports),
            Figure::Coverage => draw_coverage(&body, reports),
        }
    }
}

/// A report's name on an axis or a panel: its team size, and its policy when the reports
/// differ in policy.
fn label(r: &ReportFigures, reports: &[ReportFigures]) -> String {
    if reports.iter().all(|o| o.policy == r.policy) {
        format!("N = {}", r.robots)
    } else {
        format!("N = {}, {}", r.robots, r.policy)
    }
}

/// A duration in microseconds, in the unit that reads best.
fn format_us(us: f64) -> String {
    if us < 10.0 {
        format!("{us:.1} µs")
    } else if us < 1000.0 {
        format!("{us:.0} µs")
    } else if us < 100_000.0 {
        format!("{:.1} ms", us / 1000.0)
    } else if us < 1_000_000.0 {
        format!("{:.0} ms", us / 1000.0)
    } else {
        format!("{:.2} s", us / 1e6)
    }
}

fn draw_latency<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    reports: &[ReportFigures],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let k = reports.len();
    let lo = reports
        .iter()
        .map(|r| r.histogram.edges(0).0)
        .fold(f64::INFINITY, f64::min);
    let hi = reports
        .iter()
        .map(|r| r.histogram.edges(r.histogram.counts.len() - 1).1)
        .fold(0.0, f64::max);
    let labels: Vec<String> = reports.iter().map(|r| label(r, reports)).collect();
    let mut chart = ChartBuilder::on(area)
        .margin(14)
        .x_label_area_size(36)
        .y_label_area_size(80)
        .build_cartesian_2d(
            -0.6..(k as f64 - 0.25),
            ((lo / 1.6)..(hi * 1.6)).log_scale(),
        )?;
    let category = |x: &f64| {
        let i = x.round();
        if (x - i).abs() < 1e-9 && i >= 0.0 && (i as usize) < k {
            labels[i as usize].clone()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(k + 1)
        .x_label_formatter(&category)
        .y_label_formatter(&|v| format_us(*v))
        .y_desc("decision latency")
        .label_style(("sans-serif", 14))
        .draw()?;
    for (i, r) in reports.iter().enumerate() {
        let x = i as f64;
        let h = &r.histogram;
        let most = h.counts.iter().copied().max().unwrap_or(1).max(1) as f64;
        chart.draw_series(h.counts.iter().enumerate().filter(|&(_, &c)| c > 0).map(
            |(b, &c)| {
                let (y0, y1) = h.edges(b);
                let w = 0.3 * c as f64 / most;
                Rectangle::new([(x - w, y0), (x + w, y1)], BLUE.mix(0.55).filled())
            },
        ))?;
        let n = r.robot_p50_us.len().max(1) as f64;
        chart.draw_series(r.robot_p50_us.iter().enumerate().map(|(j, &v)| {
            let at = x - 0.3 + 0.6 * (j as f64 + 0.5) / n;
            Circle::new((at, v), 2, INK.mix(0.7).filled())
        }))?;
        for (name, value, colour) in [("p50", r.p50_us, INK), ("p99", r.p99_us, RED)] {
            chart.draw_series(LineSeries::new(
                [(x - 0.34, value), (x + 0.34, value)],
                colour.stroke_width(2),
            ))?;
            chart.draw_series(std::iter::once(Text::new(
                format!("{name} {}", format_us(value)),
                (x + 0.36, value),
                ("sans-serif", 13)
                    .into_font()
                    .color(&colour)
                    .pos(Pos::new(HPos::Left, VPos::Center)),
            )))?;
        }
    }
    Ok(())
}

fn draw_coverage<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    reports: &[ReportFigures],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let panels = area.split_evenly((reports.len(), 1));
    for (panel, r) in panels.iter().zip(reports) {
        let last = r.per_step.iter().map(|s| s.step).max().unwrap_or(0);
        let top = r
            .per_step
            .iter()
            .map(|s| s.greedy_covered.max(s.covered))
            .max()
            .unwrap_or(1)
            .max(1);
        let ratio = r
            .coverage_ratio
            .map_or("n/a".to_owned(), |v| format!("{v:.3}"));
        let caption = format!(
            "{}, {}: {} of greedy over {} steps",
            label(r, reports),
            r.policy,
            ratio,
            r.steps
        );
        let mut chart = ChartBuilder::on(panel)
            .caption(caption, ("sans-serif", 15))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(0u64..last + 1, 0u64..top + top / 10 + 1)?;
        chart
            .configure_mesh()
            .x_desc("step")
            .y_desc("targets covered")
            .label_style(("sans-serif", 13))
            .draw()?;
        for (name, colour, value) in [
            (
                tracking::PolicyKind::Greedy.name(),
                INK,
                (|s: &StepCoverage| s.greedy_covered) as fn(&StepCoverage) -> u64,
            ),
            (r.policy.as_str(), BLUE, |s: &StepCoverage| s.covered),
        ] {
            chart
                .draw_series(LineSeries::new(
                    r.per_step.iter().map(|s| (s.step, value(s))),
                    colour.stroke_width(2),
                ))?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(INK)
            .label_font(("sans-serif", 13))
            .draw()?;
    }
    Ok(())
}

/// Draws every figure of `reports` (sorted by team size, then policy) into `dir` as SVG and
/// PNG, each through a temporary file and a rename, and returns the files written.
pub fn draw_figures(reports: &[ReportFigures], dir: &Path) -> Result<Vec<PathBuf>, FigureError> {
    episode::render::register_fonts();
    let mut sorted = reports.to_vec();
    sorted.sort_by(|a, b| (a.robots, &a.policy).cmp(&(b.robots, &b.policy)));
    std::fs::create_dir_all(dir).map_err(|source| FigureError::Write {
        path: dir.display().to_string(),
        source,
    })?;
    let mut written = Vec::new();
    for figure in Figure::ALL {
        let size = figure.size(sorted.len());
        let svg_path = dir.join(format!("{}.svg", figure.name()));
        let png_path = dir.join(format!("{}.png", figure.name()));
        let draw_error = |path: &Path, message: String| FigureError::Draw {
            path: path.display().to_string(),
            message,
        };
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
            figure
                .draw(&root, &sorted)
                .and_then(|()| root.present())
                .map_err(|e| draw_error(&svg_path, e.to_string()))?;
        }
        let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
            figure
                .draw(&root, &sorted)
                .and_then(|()| root.present())
                .map_err(|e| draw_error(&png_path, e.to_string()))?;
        }
        let write_error = |path: &Path| {
            let path = path.display().to_string();
            move |source| FigureError::Write { path, source }
        };
        support::write_atomically(&svg_path, svg.as_bytes())
            .map_err(|e| write_error(&svg_path)(e.into()))?;
        episode::render::write_png(&png_path, &rgb, size).map_err(write_error(&png_path))?;
        written.extend([svg_path, png_path]);
    }
    Ok(written)
}
