//! `world-sim render`: an episode record drawn as an animated GIF and/or one PNG per step.
//!
//! Each frame shows the map, every target (covered this step or not), every robot with the
//! sweep rectangle of its executed primitive, the communication links within `r_c`, and a
//! caption with the step and its coverage against the centralized greedy. Everything is
//! computed from the record's own world state ([`crate::WorldSnapshot`]) by the
//! domain's code, so a record of a real team draws the same way.

mod font;
mod frame;
mod gif_file;
mod png_file;
mod scene;

pub use font::register_fonts;
pub use frame::{
    BACKGROUND, COVERED, FrameLayout, INK, LINK, MAP, ROBOT, SOLID_COLOURS, UNCOVERED, draw,
};
pub use gif_file::{GifEncoder, Palette};
pub use png_file::{encode_png, write_png};
pub use scene::Scene;

use crate::StepRecord;
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use tracking::Grid;

/// Why an episode could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(
        "step {step} has no world state (the record was written before robot and target positions were recorded): nothing to draw"
    )]
    NoWorld { step: u64 },
    #[error("step {step}: {message}")]
    Inconsistent { step: u64, message: String },
    #[error("no step of the record is in --frames {range} (it has steps {first} to {last})")]
    NoFrames {
        range: StepRange,
        first: u64,
        last: u64,
    },
    #[error("the record has no step")]
    Empty,
    #[error("cannot draw step {step}: {message}")]
    Draw { step: u64, message: String },
    #[error("cannot encode {path}: {message}")]
    Encode { path: String, message: String },
    #[error("cannot write {path}: {source}")]
    Write {
        path: String,
        source: std::io::Error,
    },
}

/// The steps to draw: `a..b` (b excluded), `a..=b`, `a..`, `..b`, or one step `a`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StepRange {
    pub first: u64,
    /// Last step drawn, included; `None`: to the end.
    pub last: Option<u64>,
}

impl StepRange {
    /// Every step.
    pub const ALL: StepRange = StepRange {
        first: 0,
        last: None,
    };

    pub fn contains(&self, step: u64) -> bool {
        step >= self.first && self.last.is_none_or(|l| step <= l)
    }
}

impl fmt::Display for StepRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.last {
            Some(l) => write!(f, "{}..={l}", self.first),
            None => write!(f, "{}..", self.first),
        }
    }
}

impl FromStr for StepRange {
    type Err = String;

    fn from_str(s: &str) -> Result<StepRange, String> {
        let number = |t: &str| {
            t.trim()
                .parse::<u64>()
                .map_err(|_| format!("`{s}` is not a step range (a..b, a..=b, a.., ..b or a)"))
        };
        let Some((a, b)) = s.split_once("..") else {
            let step = number(s)?;
            return Ok(StepRange {
                first: step,
                last: Some(step),
            });
        };
        let first = if a.trim().is_empty() { 0 } else { number(a)? };
        let last = if let Some(b) = b.strip_prefix('=') {
            Some(number(b)?)
        } else if b.trim().is_empty() {
            None
        } else {
            let end = number(b)?;
            if end == 0 {
                return Err(format!("`{s}` holds no step"));
            }
            Some(end - 1)
        };
        if last.is_some_and(|l| l < first) {
            return Err(format!("`{s}` holds no step"));
        }
        Ok(StepRange { first, last })
    }
}

/// How frames look and play.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RenderOptions {
    /// About how many pixels the map's longer side takes.
    pub map_px: u32,
    /// How long a GIF frame shows, in milliseconds.
    pub frame_ms: u32,
}

impl Default for RenderOptions {
    fn default() -> RenderOptions {
        RenderOptions {
            map_px: 900,
            frame_ms: 120,
        }
    }
}

/// Where frames go: an animated GIF, a directory of PNGs (`step-00042.png`), or both.
#[derive(Clone, Copy, Debug, Default)]
pub struct Outputs<'a> {
    pub gif: Option<&'a Path>,
    pub png_dir: Option<&'a Path>,
}

/// What was rendered.
#[derive(Clone, Debug, PartialEq)]
pub struct Rendered {
    pub frames: usize,
    /// Image width and height in pixels.
    pub size: (u32, u32),
    pub pngs: Vec<PathBuf>,
}

/// The PNG file of `step` in `dir`.
pub fn png_path(dir: &Path, step: u64) -> PathBuf {
    dir.join(format!("step-{step:05}.png"))
}

/// Draws the steps of `records` in `range` into `outputs`, calling `progress(done, total)`
/// after each frame. The GIF is written only when every frame is drawn, by a rename, so a
/// failure leaves any earlier file as it was.
pub fn render(
    records: &[StepRecord],
    range: StepRange,
    outputs: Outputs<'_>,
    options: RenderOptions,
    mut progress: impl FnMut(usize, usize),
) -> Result<Rendered, RenderError> {
    register_fonts();
    let chosen = choose(records, range)?;
    let head = chosen[0].0;
    let grid = head
        .world
        .as_ref()
        .ok_or(RenderError::NoWorld { step: head.step })?
        .geometry()
        .grid;
    let layout = FrameLayout::new(grid, options.map_px);
    let encode_error = |path: &Path, e: &dyn fmt::Display| RenderError::Encode {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let mut gif = match outputs.gif {
        Some(path) => Some(
            GifEncoder::new(layout.size, options.frame_ms, Palette::new(&SOLID_COLOURS))
                .map_err(|e| encode_error(path, &e))?,
        ),
        None => None,
    };
    if let Some(dir) = outputs.png_dir {
        std::fs::create_dir_all(dir).map_err(write_error(dir))?;
    }
    let mut rgb = vec![0u8; layout.buffer_len()];
    let mut pngs = Vec::new();
    for (done, &(record, episode)) in chosen.iter().enumerate() {
        let step = draw_step(record, episode, (head.step, grid), &layout, &mut rgb)?;
        if let (Some(gif), Some(path)) = (gif.as_mut(), outputs.gif) {
            gif.push(&rgb).map_err(|e| encode_error(path, &e))?;
        }
        if let Some(dir) = outputs.png_dir {
            let path = png_path(dir, step);
            write_png(&path, &rgb, layout.size).map_err(write_error(&path))?;
            pngs.push(path);
        }
        progress(done + 1, chosen.len());
    }
    if let (Some(gif), Some(path)) = (gif, outputs.gif) {
        let bytes = gif.finish().map_err(|e| encode_error(path, &e))?;
        support::write_atomically(path, &bytes).map_err(|e| write_error(path)(e.into()))?;
    }
    Ok(Rendered {
        frames: chosen.len(),
        size: layout.size,
        pngs,
    })
}

/// A record to draw and the episode's running totals (covered, greedy's covered) up to and
/// including it.
type Chosen<'a> = (&'a StepRecord, (u64, u64));

/// The records in `range`, with their running totals.
fn choose(records: &[StepRecord], range: StepRange) -> Result<Vec<Chosen<'_>>, RenderError> {
    let (first, last) = match (records.first(), records.last()) {
        (Some(f), Some(l)) => (f.step, l.step),
        _ => return Err(RenderError::Empty),
    };
    let mut totals = (0u64, 0u64);
    let mut chosen = Vec::new();
    for record in records {
        totals.0 += record.covered as u64;
        totals.1 += record.greedy_covered as u64;
        if range.contains(record.step) {
            chosen.push((record, totals));
        }
    }
    if chosen.is_empty() {
        return Err(RenderError::NoFrames { range, first, last });
    }
    Ok(chosen)
}

/// Draws `record`'s frame into `rgb` and returns its step; `(head, grid)`: the first frame's
/// step and map, which every frame of one animation shares.
fn draw_step(
    record: &StepRecord,
    episode: (u64, u64),
    (head, grid): (u64, Grid),
    layout: &FrameLayout,
    rgb: &mut [u8],
) -> Result<u64, RenderError> {
    let scene = Scene::of(record, episode)?;
    if scene.grid != grid {
        return Err(RenderError::Inconsistent {
            step: scene.step,
            message: format!(
                "the map is {} x {} but step {}'s is {} x {}: one animation needs one map",
                scene.grid.width, scene.grid.height, head, grid.width, grid.height
            ),
        });
    }
    draw(&scene, layout, rgb).map_err(|message| RenderError::Draw {
        step: scene.step,
        message,
    })?;
    Ok(scene.step)
}

fn write_error(path: &Path) -> impl FnOnce(std::io::Error) -> RenderError + '_ {
    move |source| RenderError::Write {
        path: path.display().to_string(),
        source,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_ranges_parse() {
        let r = |s: &str| s.parse::<StepRange>();
        assert_eq!(
            r("3..7"),
            Ok(StepRange {
                first: 3,
                last: Some(6)
            })
        );
        assert_eq!(
            r("3..=7"),
            Ok(StepRange {
                first: 3,
                last: Some(7)
            })
        );
        assert_eq!(
            r("3.."),
            Ok(StepRange {
                first: 3,
                last: None
            })
        );
        assert_eq!(
            r("..2"),
            Ok(StepRange {
                first: 0,
                last: Some(1)
            })
        );
        assert_eq!(
            r("5"),
            Ok(StepRange {
                first: 5,
                last: Some(5)
            })
        );
        assert!(r("7..3").is_err());
        assert!(r("3..3").is_err());
        assert!(r("..0").is_err());
        assert!(r("a..b").unwrap_err().contains("a..b"));
        let all = StepRange::ALL;
        assert!(all.contains(0) && all.contains(u64::MAX));
        assert_eq!(r("3..7").unwrap().to_string(), "3..=6");
    }
}
