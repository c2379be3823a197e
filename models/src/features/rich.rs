//! The `rich` and `contest` features (see the [module docs](super)): one extraction, two
//! layouts. `contest` splits every "contested" of `rich` into contested by a robot within
//! `r_c`, which the exchange can coordinate with, and by one sensed beyond it, which it
//! cannot; and tells for each sensed robot how many of the observer's targets it could take.

use super::FeatureConfig;
use super::nearest::{Entry, Nearest};
use tracking::graph::in_range;
use tracking::{Observation, Primitive};

const SLOTS_PER_PRIMITIVE: usize = 4;
const ROBOTS: usize = 6;

/// Scale of target counts: a primitive covers a handful of targets.
const TARGET_COUNT_SCALE: f32 = 10.0;
/// Scale of the number of robots within `r_c` and within `r_s`.
const COMM_COUNT_SCALE: f32 = 5.0;
const SENSED_COUNT_SCALE: f32 = 10.0;

/// Where each part of a vector lives.
#[derive(Clone, Copy, Debug)]
pub(super) struct Layout {
    /// `contest`: contested split by `r_c`, and shared targets per robot.
    split: bool,
}

pub(super) const RICH: Layout = Layout { split: false };
pub(super) const CONTEST: Layout = Layout { split: true };

impl Layout {
    /// Per primitive: covered, then contested (or contested within and beyond `r_c`).
    const fn count_blocks(self) -> usize {
        if self.split { 3 } else { 2 }
    }

    /// `[present, dx, dy, contested]`, or `[present, dx, dy, within r_c, beyond r_c]`.
    const fn target_slot(self) -> usize {
        if self.split { 5 } else { 4 }
    }

    /// `[present, dx, dy, within r_c]`, and in `contest` the shared targets.
    const fn robot_slot(self) -> usize {
        if self.split { 5 } else { 4 }
    }

    const fn targets_at(self) -> usize {
        self.count_blocks() * Primitive::COUNT
    }

    const fn robot_counts_at(self) -> usize {
        self.targets_at() + Primitive::COUNT * SLOTS_PER_PRIMITIVE * self.target_slot()
    }

    const fn robots_at(self) -> usize {
        self.robot_counts_at() + 2
    }

    pub(super) const fn len(self) -> usize {
        self.robots_at() + ROBOTS * self.robot_slot()
    }
}

impl FeatureConfig {
    /// Whether another robot at `(rx, ry)` could cover a cell at `(tx, ty)` with some
    /// primitive: the cell lies in the plus-shaped union of its five rectangles.
    fn reachable_from(&self, rx: f32, ry: f32, tx: f32, ty: f32) -> bool {
        let (ux, uy) = ((tx - rx).abs(), (ty - ry).abs());
        let (w, l) = (self.half_width, self.move_length + self.half_width);
        ux <= w && uy <= l || uy <= w && ux <= l
    }

    pub(super) fn rich_features(&self, layout: Layout, obs: &Observation, out: &mut [f32]) {
        out.fill(0.0);
        let range = self.communication_range;
        let stay = 1u8 << Primitive::Stay.index();
        let linked = |r: &tracking::SensedRobot| in_range(r.offset.x, r.offset.y, range);

        // Counts and the per-primitive nearest own targets in one pass over the targets.
        let mut own: [Nearest<SLOTS_PER_PRIMITIVE>; Primitive::COUNT] =
            std::array::from_fn(|_| Nearest::default());
        let p = Primitive::COUNT;
        for t in &obs.targets {
            let (tx, ty) = (t.offset.x, t.offset.y);
            // Contested by a robot within r_c, and by one beyond it.
            let mut by = [false; 2];
            for r in &obs.robots {
                if self.reachable_from(r.offset.x, r.offset.y, tx, ty) {
                    by[usize::from(!linked(r))] = true;
                    if by == [true, true] {
                        break;
                    }
                }
            }
            let flags = if layout.split {
                [f32::from(u8::from(by[0])), f32::from(u8::from(by[1]))]
            } else {
                [f32::from(u8::from(by[0] || by[1])), 0.0]
            };
            let entry = Entry::new(t.id, tx, ty, flags);
            for prim in Primitive::ALL {
                let i = prim.index();
                if t.primitives >> i & 1 == 0 {
                    continue;
                }
                out[i] += 1.0;
                out[p + i] += flags[0];
                if layout.split {
                    out[2 * p + i] += flags[1];
                }
                let is_own = prim == Primitive::Stay || t.primitives & stay == 0;
                if is_own {
                    own[i].push(entry);
                }
            }
        }
        for v in &mut out[..layout.targets_at()] {
            *v /= TARGET_COUNT_SCALE;
        }
        let scale = self.target_scale();
        let slot_len = layout.target_slot();
        for (i, nearest) in own.iter().enumerate() {
            let start = layout.targets_at() + i * SLOTS_PER_PRIMITIVE * slot_len;
            let block = &mut out[start..start + SLOTS_PER_PRIMITIVE * slot_len];
            for (slot, e) in block.chunks_exact_mut(slot_len).zip(nearest.as_slice()) {
                slot[..4].copy_from_slice(&[1.0, e.dx / scale, e.dy / scale, e.flags[0]]);
                if layout.split {
                    slot[4] = e.flags[1];
                }
            }
        }

        self.robot_features(layout, obs, out);
    }

    /// The robots' part of the rich features: counts within r_c and r_s, then the nearest
    /// robots, each with whether it is linked and (split layouts) the targets it shares.
    fn robot_features(&self, layout: Layout, obs: &Observation, out: &mut [f32]) {
        let range = self.communication_range;
        let linked = |r: &tracking::SensedRobot| in_range(r.offset.x, r.offset.y, range);
        let mut robots = Nearest::<ROBOTS>::default();
        let mut in_comm = 0usize;
        for r in &obs.robots {
            in_comm += usize::from(linked(r));
            let flags = [f32::from(u8::from(linked(r))), 0.0];
            robots.push(Entry::new(r.id, r.offset.x, r.offset.y, flags));
        }
        out[layout.robot_counts_at()] = in_comm as f32 / COMM_COUNT_SCALE;
        out[layout.robot_counts_at() + 1] = obs.robots.len() as f32 / SENSED_COUNT_SCALE;
        let scale = self.sensing_range;
        let slot_len = layout.robot_slot();
        for (slot, e) in out[layout.robots_at()..]
            .chunks_exact_mut(slot_len)
            .zip(robots.as_slice())
        {
            slot[..4].copy_from_slice(&[1.0, e.dx / scale, e.dy / scale, e.flags[0]]);
            if layout.split {
                let shared = obs
                    .targets
                    .iter()
                    .filter(|t| self.reachable_from(e.dx, e.dy, t.offset.x, t.offset.y))
                    .count();
                slot[4] = shared as f32 / TARGET_COUNT_SCALE;
            }
        }
    }
}
