//! The team's coverage as a loss: what the network's choices are worth, not only how close
//! they are to the expert's.
//!
//! Imitation scores every robot's row alone, so a network that cannot copy greedy (about
//! 0.59 of its labels at the paper's range) is not told which of its mistakes cost targets.
//! This term is the *multilinear extension* of the coverage function, the standard
//! continuous relaxation of a submodular objective: if each robot `i` drew its primitive
//! from `p_i = softmax(logits_i)` independently, target `t` would be covered with
//! probability `1 - prod_i (1 - q_it)`, `q_it = sum_a p_i(a) [t in T_i(a)]`. The expected
//! number covered is differentiable in the logits, and at one-hot `p` it is exactly the
//! targets the argmax choices cover. Divided by greedy's coverage of the same teams, it is
//! the ratio the network is scored by.

use burn::prelude::*;
use tracking::{Observation, Primitive, TargetId};

/// Which robots' primitives cover which targets, for one team: the targets any robot
/// observes, numbered densely, and one entry per (target, robot) with the observation's bit
/// mask of that robot's primitives that cover it.
#[derive(Clone, Debug)]
pub(crate) struct TeamIncidence {
    targets: usize,
    entries: Vec<Entry>,
    /// The targets greedy's choices cover.
    pub greedy: usize,
}

#[derive(Clone, Copy, Debug)]
struct Entry {
    target: u32,
    robot: u32,
    primitives: u8,
}

impl TeamIncidence {
    /// The incidence of a team whose robots observe `observations` (in robot order), with
    /// `greedy` the targets greedy's choices cover.
    pub fn of(observations: &[Observation], greedy: usize) -> TeamIncidence {
        let mut dense = std::collections::HashMap::<TargetId, u32>::new();
        let mut entries = Vec::new();
        for (robot, observation) in observations.iter().enumerate() {
            for t in &observation.targets {
                let next = dense.len() as u32;
                entries.push(Entry {
                    target: *dense.entry(t.id).or_insert(next),
                    robot: robot as u32,
                    primitives: t.primitives,
                });
            }
        }
        TeamIncidence {
            targets: dense.len(),
            entries,
            greedy,
        }
    }
}

/// A batch's incidence `[B, M, N, 5]` (1 where robot `n`'s primitive `a` covers target `m`,
/// M the most targets of any team, padded with zeros) and greedy's coverage summed.
pub(crate) struct IncidenceTensor {
    pub incidence: Tensor<4>,
    pub greedy: usize,
}

impl IncidenceTensor {
    /// The tensor of `teams`, each of `robots` robots, on `device`.
    pub fn of(teams: &[&TeamIncidence], robots: usize, device: &Device) -> IncidenceTensor {
        let k = Primitive::COUNT;
        let m = teams.iter().map(|t| t.targets).max().unwrap_or(0).max(1);
        let mut dense = vec![0f32; teams.len() * m * robots * k];
        for (b, team) in teams.iter().enumerate() {
            for e in &team.entries {
                let row = ((b * m + e.target as usize) * robots + e.robot as usize) * k;
                for (a, cell) in dense[row..row + k].iter_mut().enumerate() {
                    *cell = f32::from(e.primitives >> a & 1);
                }
            }
        }
        IncidenceTensor {
            incidence: Tensor::from_data(
                TensorData::new(dense, [teams.len(), m, robots, k]),
                device,
            ),
            greedy: teams.iter().map(|t| t.greedy).sum(),
        }
    }
}

/// The expected targets covered, summed over the batch, when every robot draws from the
/// softmax of its `logits: [B, N, 5]`.
pub(crate) fn expected_coverage(logits: Tensor<3>, incidence: &Tensor<4>) -> Tensor<1> {
    let [b, m, n, k] = incidence.dims();
    let p = burn::tensor::activation::softmax(logits, 2)
        .unsqueeze_dim::<4>(1)
        .expand([b, m, n, k]);
    // q[b, m, n]: the chance robot n covers target m; the log of each miss, summed over
    // robots, is the log of the chance no robot does.
    let missed = (incidence.clone() * p)
        .sum_dim(3)
        .neg()
        .add_scalar(1.0)
        .clamp_min(1e-6)
        .log()
        .sum_dim(2)
        .exp();
    missed.neg().add_scalar(1.0).sum().reshape([1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use tracking::SensedTarget;

    /// Robot 0 covers {0, 1} staying and {2} moving up; robot 1 covers {1} staying.
    fn team() -> TeamIncidence {
        let seen = |targets: &[(TargetId, u8)]| Observation {
            targets: targets
                .iter()
                .map(|&(id, primitives)| SensedTarget {
                    id,
                    offset: Default::default(),
                    primitives,
                })
                .collect(),
            ..Observation::default()
        };
        TeamIncidence::of(
            &[seen(&[(0, 0b1), (1, 0b1), (2, 0b10)]), seen(&[(1, 0b1)])],
            2,
        )
    }

    fn coverage(logits: [[f32; 5]; 2]) -> f32 {
        let device = Device::flex();
        let team = team();
        let tensor = IncidenceTensor::of(&[&team], 2, &device);
        let logits = Tensor::<3>::from_data(TensorData::new(logits.concat(), [1, 2, 5]), &device);
        expected_coverage(logits, &tensor.incidence).into_scalar::<f32>()
    }

    #[test]
    fn at_near_one_hot_choices_it_counts_the_targets_they_cover() {
        let (hi, lo) = (40.0, -40.0);
        // Both stay: targets 0 and 1.
        assert!((coverage([[hi, lo, lo, lo, lo], [hi, lo, lo, lo, lo]]) - 2.0).abs() < 1e-4);
        // Robot 0 up, robot 1 stays: targets 2 and 1.
        assert!((coverage([[lo, hi, lo, lo, lo], [hi, lo, lo, lo, lo]]) - 2.0).abs() < 1e-4);
        // Robot 0 up, robot 1 away: target 2 only.
        assert!((coverage([[lo, hi, lo, lo, lo], [lo, hi, lo, lo, lo]]) - 1.0).abs() < 1e-4);
    }

    #[test]
    fn on_a_drawn_team_one_hot_choices_count_what_the_coverage_table_counts() {
        use rand::{RngExt, SeedableRng};
        let scenario = world_sim::Scenario::resolve("paper").unwrap();
        let world = world_sim::compare::draw_instance(&scenario, 7, 20, 0).unwrap();
        let (table, observations) = (world.coverage_table(), world.observations(0));
        let team = TeamIncidence::of(&observations, 0);
        let device = Device::flex();
        let tensor = IncidenceTensor::of(&[&team], 20, &device);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..20 {
            let actions: Vec<Primitive> = (0..20)
                .map(|_| Primitive::ALL[rng.random_range(0..Primitive::COUNT)])
                .collect();
            let logits: Vec<f32> = actions
                .iter()
                .flat_map(|a| Primitive::ALL.map(|p| if p == *a { 40.0 } else { -40.0 }))
                .collect();
            let logits = Tensor::<3>::from_data(TensorData::new(logits, [1, 20, 5]), &device);
            let expected = expected_coverage(logits, &tensor.incidence).into_scalar::<f32>();
            let covered = table.objective(&actions) as f32;
            assert!(
                (expected - covered).abs() < 1e-3,
                "{expected} against {covered}"
            );
        }
    }

    #[test]
    fn uniform_choices_give_each_target_its_chance_of_being_covered() {
        // Robot 0 takes each primitive with 1/5: target 0 and 2 covered with 1/5 each;
        // target 1 missed by both with (4/5)^2.
        let expected = 0.2 + 0.2 + (1.0 - 0.64);
        assert!((coverage([[0.0; 5]; 2]) - expected).abs() < 1e-5);
    }

    #[test]
    fn its_gradient_favours_the_primitives_that_add_targets() {
        let device = Device::flex().autodiff();
        let team = team();
        let tensor = IncidenceTensor::of(&[&team], 2, &device);
        let logits = Tensor::<3>::zeros([1, 2, 5], &device).require_grad();
        let grads = expected_coverage(logits.clone(), &tensor.incidence).backward();
        let g: Vec<f32> = logits
            .grad(&grads)
            .expect("logits take part")
            .into_data()
            .try_into_vec_as::<f32>()
            .expect("f32");
        // Robot 0: staying reaches two targets, up one, the rest none.
        assert!(g[0] > g[1] && g[1] > 0.0, "{g:?}");
        assert!(g[2..5].iter().all(|&v| v < 0.0), "{g:?}");
        // Robot 1: staying reaches target 1, which robot 0 may take too; still worth it.
        assert!(g[5] > 0.0 && g[6..10].iter().all(|&v| v < 0.0), "{g:?}");
    }
}
