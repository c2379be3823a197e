//! Soft labels: what the network learns towards, robot by robot, when not the expert's one
//! label.
//!
//! The expert's label says which primitive greedy chose for a robot, and nothing of how much
//! worse the other four would have been. Often several are exactly as good (a robot that
//! sees no target anywhere), and cross-entropy against one of them spends the network's
//! capacity on greedy's tie-breaking. A soft label instead spreads the robot's mass over
//! its primitives by what each adds to the team's coverage with every other robot held at
//! the expert's choice: `q(a) ∝ exp((f(a, g₋ᵢ) − f(g)) / T)`. Ties share the mass; a
//! primitive that loses a target gets `e^(−1/T)` of the weight of the best.

use tracking::{CoverCounts, CoverageTable, Primitive};

/// The soft labels of every robot of one team, `Primitive::COUNT` values a robot, rows
/// summing to 1. `expert` holds the expert's choice of each of the table's robots;
/// `temperature` is above zero.
pub fn soft_labels(table: &CoverageTable, expert: &[Primitive], temperature: f32) -> Vec<f32> {
    debug_assert_eq!(expert.len(), table.robots());
    // The targets the expert's choices cover, with how many robots hold each.
    let mut cover = CoverCounts::new(table.target_bound());
    for (robot, &p) in expert.iter().enumerate() {
        cover.add(table.set(robot, p));
    }
    let mut q = Vec::with_capacity(expert.len() * Primitive::COUNT);
    for (robot, &p) in expert.iter().enumerate() {
        cover.remove(table.set(robot, p));
        let gains = Primitive::ALL.map(|a| cover.gain(table.set(robot, a)) as f32);
        cover.add(table.set(robot, p));
        let best = gains.iter().copied().fold(f32::MIN, f32::max);
        let weights = gains.map(|g| ((g - best) / temperature).exp());
        let total: f32 = weights.iter().sum();
        q.extend(weights.iter().map(|w| w / total));
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Robot 0 covers targets {0, 1, 3} staying and {2} moving up; robot 1 covers {1}
    /// staying, nothing else.
    fn table() -> CoverageTable {
        let empty: &[u32] = &[];
        CoverageTable::from_sets([
            [&[0u32, 1, 3][..], &[2], empty, empty, empty],
            [&[1u32][..], empty, empty, empty, empty],
        ])
    }

    #[test]
    fn mass_follows_what_each_primitive_adds_with_the_others_held() {
        let q = soft_labels(&table(), &[Primitive::Stay, Primitive::Stay], 1.0);
        // Robot 0: Stay adds 2 (target 1 is robot 1's too), Up 1, the rest 0.
        let z = 1.0 + (-1.0f32).exp() + 3.0 * (-2.0f32).exp();
        assert!((q[0] - 1.0 / z).abs() < 1e-6);
        assert!((q[1] - (-1.0f32).exp() / z).abs() < 1e-6);
        // Robot 1: its target is robot 0's too, so every primitive adds nothing: a tie.
        for &v in &q[5..10] {
            assert!((v - 0.2).abs() < 1e-6);
        }
        for row in q.chunks(5) {
            assert!((row.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        }
    }
}
