//! A step's [`Scene`] as a `foxglove.SceneUpdate`, in the `world` frame: one metre per cell,
//! the map on `z = 0` from `(0, 0)` to `(width, height)`. The record's `y` grows down the map
//! (primitive "up" is `y - d_m`), the frame's `y` up it, as Foxglove draws it: cell `(x, y)`
//! is the square whose centre is `(x + 0.5, height - y - 0.5)`, so the scene looks like the
//! PNG frames.
//!
//! One entity per kind of thing, each replaced by the next step's: `area`, `targets`,
//! `sweeps`, `links` and `robots`, so that every step's message is the whole picture and a
//! viewer that connects mid-episode sees it at once.

use crate::render::Scene;
use foxglove::messages::{
    Color, CubePrimitive, KeyValuePair, LinePrimitive, Point3, Pose, Quaternion, SceneEntity,
    SceneUpdate, SpherePrimitive, TextPrimitive, Timestamp, Vector3, line_primitive,
};
use tracking::{Cell, Rect};

/// The frame every entity is drawn in.
pub const FRAME: &str = "world";

const GROUND: Color = rgba(0.16, 0.17, 0.19, 1.0);
const BORDER: Color = rgba(0.75, 0.75, 0.75, 1.0);
const COVERED: Color = rgba(0.20, 0.80, 0.35, 1.0);
const MISSED: Color = rgba(0.90, 0.30, 0.25, 1.0);
const SWEEP: Color = rgba(0.30, 0.55, 0.95, 0.25);
const LINK: Color = rgba(0.95, 0.85, 0.40, 0.8);
const ROBOT: Color = rgba(0.98, 0.75, 0.15, 1.0);
const LABEL: Color = rgba(1.0, 1.0, 1.0, 1.0);

/// The scene update of `scene`, stamped `time_ns` (nanoseconds since the Unix epoch).
pub fn scene_update(scene: &Scene, time_ns: u64) -> SceneUpdate {
    let entity = |id: &str| SceneEntity {
        timestamp: Some(timestamp(time_ns)),
        frame_id: FRAME.to_owned(),
        id: id.to_owned(),
        metadata: vec![KeyValuePair {
            key: "step".to_owned(),
            value: scene.step.to_string(),
        }],
        ..Default::default()
    };
    let height = scene.grid.height as f64;
    let targets = SceneEntity {
        cubes: scene
            .targets
            .iter()
            .zip(&scene.covered)
            .map(|(&t, &covered)| {
                let colour = if covered { COVERED } else { MISSED };
                cube(centre(t, height, 0.4), (0.8, 0.8, 0.8), colour)
            })
            .collect(),
        ..entity("targets")
    };
    let sweeps = SceneEntity {
        cubes: scene.sweeps.iter().map(|s| sweep(s, height)).collect(),
        ..entity("sweeps")
    };
    let links = SceneEntity {
        lines: vec![LinePrimitive {
            r#type: line_primitive::Type::LineList as i32,
            pose: Some(identity()),
            thickness: 0.25,
            points: scene
                .links
                .iter()
                .flat_map(|&(i, j)| [scene.robots[i], scene.robots[j]])
                .map(|r| centre(r, height, 1.0))
                .collect(),
            color: Some(LINK),
            ..Default::default()
        }],
        ..entity("links")
    };
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![
            area(scene, entity("area")),
            sweeps,
            targets,
            links,
            robots(scene, entity("robots")),
        ],
    }
}

/// The map: its ground and its border, in `base`.
fn area(scene: &Scene, base: SceneEntity) -> SceneEntity {
    let (width, height) = (scene.grid.width as f64, scene.grid.height as f64);
    SceneEntity {
        cubes: vec![cube(
            point(width / 2.0, height / 2.0, -0.05),
            (width, height, 0.1),
            GROUND,
        )],
        lines: vec![LinePrimitive {
            r#type: line_primitive::Type::LineLoop as i32,
            pose: Some(identity()),
            thickness: 2.0,
            scale_invariant: true,
            points: vec![
                point(0.0, 0.0, 0.0),
                point(width, 0.0, 0.0),
                point(width, height, 0.0),
                point(0.0, height, 0.0),
            ],
            color: Some(BORDER),
            ..Default::default()
        }],
        ..base
    }
}

/// The robots, a sphere and its id each, in `base`.
fn robots(scene: &Scene, base: SceneEntity) -> SceneEntity {
    let height = scene.grid.height as f64;
    SceneEntity {
        spheres: scene
            .robots
            .iter()
            .map(|&r| SpherePrimitive {
                pose: Some(pose(centre(r, height, 1.0))),
                size: Some(vector(2.0, 2.0, 2.0)),
                color: Some(ROBOT),
            })
            .collect(),
        texts: scene
            .robots
            .iter()
            .enumerate()
            .map(|(id, &r)| TextPrimitive {
                pose: Some(pose(centre(r, height, 3.0))),
                billboard: true,
                font_size: 14.0,
                scale_invariant: true,
                color: Some(LABEL),
                text: id.to_string(),
            })
            .collect(),
        ..base
    }
}

/// A protobuf timestamp of `ns` nanoseconds since the Unix epoch.
pub fn timestamp(ns: u64) -> Timestamp {
    const NS: u64 = 1_000_000_000;
    Timestamp::new(u32::try_from(ns / NS).unwrap_or(u32::MAX), (ns % NS) as u32)
}

/// The flat box a sweep covers: its cells' squares, edges included, on a map `height` high.
fn sweep(rect: &Rect, height: f64) -> CubePrimitive {
    let (x0, x1) = (rect.x0 as f64, rect.x1 as f64 + 1.0);
    let (y0, y1) = (height - rect.y1 as f64 - 1.0, height - rect.y0 as f64);
    cube(
        point((x0 + x1) / 2.0, (y0 + y1) / 2.0, 0.02),
        (x1 - x0, y1 - y0, 0.04),
        SWEEP,
    )
}

/// The middle of `cell`'s square on a map `height` high, `z` above the map.
fn centre(cell: Cell, height: f64, z: f64) -> Point3 {
    point(cell.x as f64 + 0.5, height - cell.y as f64 - 0.5, z)
}

fn cube(at: Point3, (x, y, z): (f64, f64, f64), color: Color) -> CubePrimitive {
    CubePrimitive {
        pose: Some(pose(at)),
        size: Some(vector(x, y, z)),
        color: Some(color),
    }
}

fn pose(at: Point3) -> Pose {
    Pose {
        position: Some(vector(at.x, at.y, at.z)),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    }
}

fn identity() -> Pose {
    pose(point(0.0, 0.0, 0.0))
}

fn point(x: f64, y: f64, z: f64) -> Point3 {
    Point3 { x, y, z }
}

fn vector(x: f64, y: f64, z: f64) -> Vector3 {
    Vector3 { x, y, z }
}

const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}
