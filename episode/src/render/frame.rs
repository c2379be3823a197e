//! Drawing a [`Scene`] into an RGB image with plotters: the map with its cells scaled to
//! whole pixels, a caption above it, and the layout that says where a cell lands.

use super::Scene;
use plotters::prelude::*;
use tracking::{Cell, Grid, Rect};

/// Page outside the map.
pub const BACKGROUND: RGBColor = RGBColor(0xff, 0xff, 0xff);
/// The map's floor.
pub const MAP: RGBColor = RGBColor(0xf3, 0xf1, 0xea);
/// A target some executed primitive covers this step.
pub const COVERED: RGBColor = RGBColor(0x1a, 0x9e, 0x3f);
/// A target no executed primitive covers this step.
pub const UNCOVERED: RGBColor = RGBColor(0xd6, 0x27, 0x28);
/// Robots, and the outline of their sweeps.
pub const ROBOT: RGBColor = RGBColor(0x1f, 0x4e, 0xb4);
/// Communication links.
pub const LINK: RGBColor = RGBColor(0x80, 0x80, 0x80);
/// Text and the map's border.
pub const INK: RGBColor = RGBColor(0x20, 0x20, 0x20);

/// The colours drawn as they are (not blended): a picture's palette must hold them exactly.
pub const SOLID_COLOURS: [RGBColor; 7] = [BACKGROUND, MAP, COVERED, UNCOVERED, ROBOT, LINK, INK];

const MARGIN: u32 = 10;
const CAPTION: u32 = 58;
const MIN_WIDTH: u32 = 760;

/// Where things land in a frame: cell `(x, y)` covers pixels `origin + s * (x, y)` to
/// `origin + s * (x + 1, y + 1) - 1`, row 0 at the top, for the scale `s` in pixels per cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameLayout {
    pub grid: Grid,
    /// Pixels per cell.
    pub scale: u32,
    /// Pixel of the top-left corner of cell (0, 0).
    pub origin: (u32, u32),
    /// Image width and height in pixels.
    pub size: (u32, u32),
}

impl FrameLayout {
    /// The layout that fits `grid` into about `map_px` pixels on its longer side (at least one
    /// pixel per cell).
    pub fn new(grid: Grid, map_px: u32) -> FrameLayout {
        let scale = (map_px / grid.width.max(grid.height)).clamp(1, 32);
        let map = (grid.width * scale, grid.height * scale);
        let width = (map.0 + 2 * MARGIN).max(MIN_WIDTH);
        FrameLayout {
            grid,
            scale,
            origin: ((width - map.0) / 2, CAPTION),
            size: (width, CAPTION + map.1 + MARGIN),
        }
    }

    /// The pixel at the centre of `cell`.
    pub fn centre(&self, cell: Cell) -> (i32, i32) {
        let s = self.scale as i32;
        (
            self.origin.0 as i32 + cell.x * s + s / 2,
            self.origin.1 as i32 + cell.y * s + s / 2,
        )
    }

    /// The top-left and bottom-right pixels of a rectangle of cells.
    fn corners(&self, rect: &Rect) -> [(i32, i32); 2] {
        let s = self.scale as i32;
        let (ox, oy) = (self.origin.0 as i32, self.origin.1 as i32);
        [
            (ox + rect.x0 * s, oy + rect.y0 * s),
            (ox + (rect.x1 + 1) * s - 1, oy + (rect.y1 + 1) * s - 1),
        ]
    }

    /// Side of a target's square, odd so that it has a centre pixel.
    fn target_side(&self) -> i32 {
        ((self.scale * 3 / 4).max(3) | 1) as i32
    }

    fn robot_radius(&self) -> i32 {
        self.scale.clamp(5, 14) as i32
    }

    /// Bytes of one RGB frame.
    pub fn buffer_len(&self) -> usize {
        self.size.0 as usize * self.size.1 as usize * 3
    }
}

/// Draws `scene` into `rgb` (`layout.buffer_len()` bytes): map, sweeps, links, targets and
/// robots, in that order, and the caption.
pub fn draw(scene: &Scene, layout: &FrameLayout, rgb: &mut [u8]) -> Result<(), String> {
    let fail = |e: &dyn std::fmt::Display| e.to_string();
    let root = BitMapBackend::with_buffer(rgb, layout.size).into_drawing_area();
    root.fill(&BACKGROUND).map_err(|e| fail(&e))?;
    let whole = Rect {
        x0: 0,
        y0: 0,
        x1: layout.grid.width as i32 - 1,
        y1: layout.grid.height as i32 - 1,
    };
    let [a, b] = layout.corners(&whole);
    root.draw(&Rectangle::new([a, b], MAP.filled()))
        .map_err(|e| fail(&e))?;
    root.draw(&Rectangle::new(
        [(a.0 - 1, a.1 - 1), (b.0 + 1, b.1 + 1)],
        INK,
    ))
    .map_err(|e| fail(&e))?;
    for sweep in &scene.sweeps {
        let [a, b] = layout.corners(sweep);
        root.draw(&Rectangle::new([a, b], ROBOT.mix(0.10).filled()))
            .map_err(|e| fail(&e))?;
        root.draw(&Rectangle::new([a, b], ROBOT.mix(0.55)))
            .map_err(|e| fail(&e))?;
    }
    for &(i, j) in &scene.links {
        let path = vec![
            layout.centre(scene.robots[i]),
            layout.centre(scene.robots[j]),
        ];
        root.draw(&PathElement::new(path, LINK))
            .map_err(|e| fail(&e))?;
    }
    let half = layout.target_side() / 2;
    for (&target, &covered) in scene.targets.iter().zip(&scene.covered) {
        let (x, y) = layout.centre(target);
        let colour = if covered { COVERED } else { UNCOVERED };
        root.draw(&Rectangle::new(
            [(x - half, y - half), (x + half, y + half)],
            colour.filled(),
        ))
        .map_err(|e| fail(&e))?;
    }
    let radius = layout.robot_radius();
    for &robot in &scene.robots {
        let c = layout.centre(robot);
        root.draw(&Circle::new(c, radius, ROBOT.filled()))
            .map_err(|e| fail(&e))?;
        root.draw(&Circle::new(c, radius, BACKGROUND))
            .map_err(|e| fail(&e))?;
    }
    draw_caption(&root, scene, layout).map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))?;
    Ok(())
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;
type DrawResult<'a> =
    Result<(), DrawingAreaErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>>;

/// Two lines: the step and its coverage against greedy; then the legend and the team.
fn draw_caption<'a>(root: &Area<'a>, scene: &Scene, layout: &FrameLayout) -> DrawResult<'a> {
    let ratio = |r: Option<f64>| r.map_or("n/a".to_owned(), |r| format!("{r:.3}"));
    let title = format!(
        "step {}    covered {} / greedy {} = {}    episode so far {}",
        scene.step,
        scene.covered_count,
        scene.greedy_covered,
        ratio(scene.step_ratio()),
        ratio(scene.episode_ratio),
    );
    let x0 = MARGIN as i32;
    root.draw(&Text::new(
        title,
        (x0, 6),
        ("sans-serif", 20)
            .into_font()
            .style(FontStyle::Bold)
            .color(&INK),
    ))?;
    let small = ("sans-serif", 14).into_font().color(&INK);
    let y = 36;
    let mut x = x0;
    let mut key = |label: String, swatch: &dyn Fn(&Area<'a>, i32) -> DrawResult<'a>| {
        swatch(root, x)?;
        root.draw(&Text::new(label.clone(), (x + 16, y), small.clone()))?;
        let (w, _) = root.estimate_text_size(&label, &small)?;
        x += 16 + w as i32 + 18;
        Ok::<(), DrawingAreaErrorKind<_>>(())
    };
    for (label, colour) in [("covered target", COVERED), ("not covered", UNCOVERED)] {
        key(label.to_owned(), &|r: &Area<'a>, x| {
            r.draw(&Rectangle::new(
                [(x, y + 3), (x + 9, y + 12)],
                colour.filled(),
            ))
        })?;
    }
    key("robot".to_owned(), &|r: &Area<'a>, x| {
        r.draw(&Circle::new((x + 5, y + 8), 5, ROBOT.filled()))
    })?;
    key("sweep of its primitive".to_owned(), &|r: &Area<'a>, x| {
        r.draw(&Rectangle::new(
            [(x, y + 2), (x + 11, y + 13)],
            ROBOT.mix(0.10).filled(),
        ))?;
        r.draw(&Rectangle::new(
            [(x, y + 2), (x + 11, y + 13)],
            ROBOT.mix(0.55),
        ))
    })?;
    key(
        format!("link (r_c = {})", scene.communication_range),
        &|r: &Area<'a>, x| r.draw(&PathElement::new(vec![(x, y + 8), (x + 11, y + 8)], LINK)),
    )?;
    let team = format!(
        "{} robots, {} targets, {} x {} map",
        scene.robots.len(),
        scene.targets.len(),
        layout.grid.width,
        layout.grid.height
    );
    let (w, _) = root.estimate_text_size(&team, &small)?;
    let right = layout.size.0 as i32 - MARGIN as i32 - w as i32;
    if right > x {
        root.draw(&Text::new(team, (right, y), small))?;
    }
    Ok(())
}
