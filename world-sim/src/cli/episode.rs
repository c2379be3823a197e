//! `world-sim serve`, `play`, `render` and `mcap`: episodes and their records.

use super::{CliError, progress_bar};
use crate::Scenario;
use crate::serve::{Episode, ServeArgs};
use episode::recording;
use episode::render::{Outputs, RenderOptions, StepRange};
use std::path::Path;

/// Serves an episode to robot processes and prints its summary.
pub(super) fn serve(args: &ServeArgs) -> Result<(), CliError> {
    let summary = crate::serve::run_serve(args)?;
    println!(
        "{}",
        serde_json::json!({
            "steps": summary.steps,
            "covered": summary.covered,
            "greedy_covered": summary.greedy_covered,
            "coverage_ratio": summary.ratio(),
            "missing": summary.missing,
        })
    );
    Ok(())
}

/// Plays an episode with the centralized greedy as the team and writes its record.
pub(super) fn play(
    scenario: &str,
    robots: usize,
    steps: u64,
    seed: u64,
    record: &Path,
) -> Result<(), CliError> {
    let s = Scenario::resolve(scenario)?;
    let mut episode = Episode::new(&s, robots, seed).ok_or_else(|| CliError::NoInstance {
        scenario: scenario.to_owned(),
        robots,
    })?;
    let lines = crate::serve::greedy_record(&mut episode, steps)?;
    if recording::is_mcap_path(record) {
        recording::write_mcap(&lines, record)?;
    } else {
        let mut text = String::new();
        for line in &lines {
            text.push_str(&serde_json::to_string(line)?);
            text.push('\n');
        }
        support::write_atomically(record, text.as_bytes())?;
    }
    let covered: usize = lines.iter().map(|l| l.covered).sum();
    let greedy: usize = lines.iter().map(|l| l.greedy_covered).sum();
    println!(
        "{}",
        serde_json::json!({"steps": lines.len(), "covered": covered, "greedy_covered": greedy, "record": record.display().to_string()})
    );
    Ok(())
}

/// Draws the record's frames and prints what was written.
pub(super) fn render(
    record: &Path,
    outputs: Outputs<'_>,
    frames: StepRange,
    options: RenderOptions,
) -> Result<(), CliError> {
    let steps = recording::read(record)?;
    let bar = progress_bar(0, "frames");
    let rendered = episode::render::render(&steps, frames, outputs, options, |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();
    let rendered = rendered.map_err(|source| CliError::Render {
        path: record.display().to_string(),
        source,
    })?;
    println!(
        "{}",
        serde_json::json!({
            "frames": rendered.frames,
            "width": rendered.size.0,
            "height": rendered.size.1,
            "gif": outputs.gif.map(|p| p.display().to_string()),
            "png": rendered.pngs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        })
    );
    Ok(())
}

/// Writes the record as MCAP and prints what was written.
pub(super) fn mcap(record: &Path, out: &Path) -> Result<(), CliError> {
    let steps = recording::read(record)?;
    recording::write_mcap(&steps, out)?;
    println!(
        "{}",
        serde_json::json!({"steps": steps.len(), "out": out.display().to_string()})
    );
    Ok(())
}
