//! The paper's 60 features (see the [module docs](super)).

use super::FeatureConfig;
use super::nearest::{Entry, Nearest};
use tracking::{Observation, Primitive};

const TARGETS: usize = 20;
const ROBOTS: usize = 10;
pub(super) const LEN: usize = 2 * TARGETS + 2 * ROBOTS;

impl FeatureConfig {
    pub(super) fn paper_features(&self, obs: &Observation, out: &mut [f32]) {
        out.fill(-1.0);
        let stay = 1u8 << Primitive::Stay.index();
        let coverable = obs
            .targets
            .iter()
            .filter(|t| t.primitives & !stay != 0 && t.primitives & stay == 0)
            .map(|t| Entry::new(t.id, t.offset.x, t.offset.y, [0.0; 2]));
        let targets = Nearest::<TARGETS>::of(coverable);
        let scale = self.target_scale();
        for (slot, e) in out[..2 * TARGETS]
            .chunks_exact_mut(2)
            .zip(targets.as_slice())
        {
            slot[0] = e.dx / scale;
            slot[1] = e.dy / scale;
        }

        let range = self.communication_range;
        let neighbours = obs
            .neighbours(range)
            .map(|r| Entry::new(r.id, r.offset.x, r.offset.y, [0.0; 2]));
        let robots = Nearest::<ROBOTS>::of(neighbours);
        for (slot, e) in out[2 * TARGETS..]
            .chunks_exact_mut(2)
            .zip(robots.as_slice())
        {
            slot[0] = e.dx / range;
            slot[1] = e.dy / range;
        }
    }
}
