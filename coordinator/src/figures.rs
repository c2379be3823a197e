//! The paper's Fig. 4 and Table I, from comparison reports.
//!
//! Fig. 4 plots, for each policy, the mean decision time (log scale) and the mean targets
//! covered against the team size, once for the small teams (where Opt runs) and once for
//! the large ones. Table I is the GNN's coverage as a percentage of greedy's, for every
//! (trained on N, tested on N) pair.

use plotters::prelude::*;
use std::path::{Path, PathBuf};
use world_sim::compare::{Report, Row};

/// A figure that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw {path}: {message}")]
pub struct FigureError {
    pub path: String,
    pub message: String,
}

/// What a panel plots against the team size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    /// Mean decision time per instance, seconds, log scale.
    Time,
    /// Mean targets covered.
    Covered,
}

const COLORS: [RGBColor; 6] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
];

/// Draws the mesh, each series as a line with its points, and the legend on `$chart`; a macro
/// because the time panel's chart (log scale) and the coverage panel's have different types.
macro_rules! draw_chart {
    ($chart:expr, $y_label:expr, $y_format:expr, $series:expr, $fail:expr) => {{
        let mut chart = $chart;
        chart
            .configure_mesh()
            .x_desc("robots")
            .x_label_formatter(&|n: &f64| format!("{}", n.round() as i64))
            .y_desc($y_label)
            .y_label_formatter($y_format)
            .draw()
            .map_err(|e| $fail(&e))?;
        for (i, (planner, points)) in $series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            chart
                .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
                .map_err(|e| $fail(&e))?
                .label(*planner)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(|e| $fail(&e))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| $fail(&e))?;
    }};
}

/// Draws one panel of Fig. 4 from `report` as an SVG file at `path`.
pub fn draw_panel(
    report: &Report,
    measure: Measure,
    title: &str,
    path: &Path,
) -> Result<(), FigureError> {
    // plotters draws text with the bundled face (its `ab_glyph` text is enabled by world-sim).
    episode::render::register_fonts();
    let fail = |e: &dyn std::fmt::Display| FigureError {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let value = |r: &Row| match measure {
        Measure::Time => r.mean_seconds.max(1e-9),
        Measure::Covered => r.mean_covered,
    };
    let sizes: Vec<f64> = report.rows.iter().map(|r| r.robots as f64).collect();
    let (x0, x1) = bounds(&sizes);
    let values: Vec<f64> = report.rows.iter().map(value).collect();
    let (y0, y1) = bounds(&values);
    let root = SVGBackend::new(path, (720, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let x_range = (x0 - 0.05 * (x1 - x0).max(1.0))..(x1 + 0.05 * (x1 - x0).max(1.0));
    let series = series(report, value);
    let y_label = match measure {
        Measure::Time => "time per decision",
        Measure::Covered => "targets covered",
    };
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70);
    match measure {
        Measure::Time => draw_chart!(
            builder
                .build_cartesian_2d(x_range, ((y0 / 2.0)..(y1 * 2.0)).log_scale())
                .map_err(|e| fail(&e))?,
            y_label,
            &|s: &f64| time_label(*s),
            series,
            fail
        ),
        Measure::Covered => {
            let pad = 0.08 * (y1 - y0).max(1.0);
            draw_chart!(
                builder
                    .build_cartesian_2d(x_range, (y0 - pad).max(0.0)..(y1 + pad))
                    .map_err(|e| fail(&e))?,
                y_label,
                &|n: &f64| format!("{n:.0}"),
                series,
                fail
            )
        }
    }
    root.present().map_err(|e| fail(&e))?;
    Ok(())
}

/// A time in seconds as a tick label: in the unit that makes it at least 1 (ns, us, ms, s),
/// to three significant digits, so that log-scale ticks read `10 us`, not `9.999999e-6`.
fn time_label(seconds: f64) -> String {
    let (value, unit) = match seconds.abs() {
        s if s >= 1.0 => (seconds, "s"),
        s if s >= 1e-3 => (seconds * 1e3, "ms"),
        s if s >= 1e-6 => (seconds * 1e6, "us"),
        _ => (seconds * 1e9, "ns"),
    };
    let digits = if value.abs() >= 100.0 {
        0
    } else if value.abs() >= 10.0 {
        1
    } else {
        2
    };
    let text = format!("{value:.digits$}");
    let text = if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.')
    } else {
        &text
    };
    format!("{text} {unit}")
}

/// One series per planner, in the order of the rows: its (team size, value) points.
fn series(report: &Report, value: impl Fn(&Row) -> f64) -> Vec<(&str, Vec<(f64, f64)>)> {
    let mut planners: Vec<&str> = Vec::new();
    for row in &report.rows {
        if !planners.contains(&row.planner.as_str()) {
            planners.push(&row.planner);
        }
    }
    planners
        .into_iter()
        .map(|planner| {
            let points = report
                .rows
                .iter()
                .filter(|r| r.planner == planner)
                .map(|r| (r.robots as f64, value(r)))
                .collect();
            (planner, points)
        })
        .collect()
}

fn bounds(values: &[f64]) -> (f64, f64) {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) }
}

/// Draws the four panels of Fig. 4 into `dir` and returns their paths.
pub fn draw_fig4(small: &Report, large: &Report, dir: &Path) -> Result<Vec<PathBuf>, FigureError> {
    let panels = [
        (
            small,
            Measure::Time,
            "(a) time, small teams",
            "fig4a-time-small.svg",
        ),
        (
            large,
            Measure::Time,
            "(b) time, large teams",
            "fig4b-time-large.svg",
        ),
        (
            small,
            Measure::Covered,
            "(c) targets covered, small teams",
            "fig4c-covered-small.svg",
        ),
        (
            large,
            Measure::Covered,
            "(d) targets covered, large teams",
            "fig4d-covered-large.svg",
        ),
    ];
    panels
        .into_iter()
        .map(|(report, measure, title, file)| {
            let path = dir.join(file);
            draw_panel(report, measure, title, &path)?;
            Ok(path)
        })
        .collect()
}

/// Table I as markdown: `cells[i][j]` is the GNN's coverage ratio to greedy when trained on
/// `sizes[i]` robots and tested on `sizes[j]`.
pub fn table_one(sizes: &[usize], cells: &[Vec<f64>]) -> String {
    let mut out = String::from("| trained on \\ tested on |");
    for n in sizes {
        out.push_str(&format!(" N = {n} |"));
    }
    out.push_str("\n|---|");
    out.push_str(&"---:|".repeat(sizes.len()));
    out.push('\n');
    for (n, row) in sizes.iter().zip(cells) {
        out.push_str(&format!("| N = {n} |"));
        for ratio in row {
            out.push_str(&format!(" {:.1} % |", 100.0 * ratio));
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_ticks_read_in_units_not_floats() {
        assert_eq!(time_label(9.999999999e-6), "10 us");
        assert_eq!(time_label(1e-5), "10 us");
        assert_eq!(time_label(2.5e-4), "250 us");
        assert_eq!(time_label(1e-3), "1 ms");
        assert_eq!(time_label(0.0315), "31.5 ms");
        assert_eq!(time_label(2.0), "2 s");
        assert_eq!(time_label(5e-8), "50 ns");
    }

    #[test]
    fn table_one_has_a_row_and_column_per_size() {
        let t = table_one(&[20, 30], &[vec![0.95, 0.944], vec![0.9, 0.91]]);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 4);
        assert!(lines[0].contains("N = 20") && lines[0].contains("N = 30"));
        assert!(lines[2].contains("95.0 %") && lines[2].contains("94.4 %"));
        assert!(lines[3].starts_with("| N = 30 |"));
    }
}
