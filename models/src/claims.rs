//! The claims round: after the graph filters, robots tell their neighbours what they mean to
//! take, and each corrects its choice by what the others will cover.
//!
//! The filters' messages are learned vectors: nothing ties their values to *which* targets a
//! neighbour will see, and a robot cannot tell whether a neighbour's likely move duplicates
//! its own. Decentralized greedy can, because its robots send their coverage sets. The claims
//! round gives the network the same information, softly and in one more exchange:
//!
//! 1. The head's logits are the *provisional* choice; `p = softmax(logits)`.
//! 2. A robot sends `p` and the targets it could cover, each as `(id, primitive mask)`:
//!    the vector `[p_0 .. p_4, id_0, mask_0, id_1, mask_1, ..]`, ids ascending (target ids and
//!    masks are small integers, exact in `f32` below 2^24).
//! 3. For each of its primitives `a`, a robot sums what its neighbours expect to cover of
//!    the same targets, `sum_j sum_c p_j(c) |T_i(a) ∩ T_j(c)|`, separately over neighbours of
//!    lower and of higher id (so that two robots after the same targets can learn to leave
//!    them to one, as decentralized greedy's id order does).
//! 4. A second head reads the last filter's output, the provisional logits, its own
//!    per-primitive target counts and the two expected overlaps ([`SIGNALS`] values), and
//!    adds its output to the provisional logits.
//!
//! A claim is provisional, part of the decision; `tracking::IntentMessage`, the move a robot
//! has *decided* to fly, is what the safety layer exchanges after it. A claims message is a
//! [`tracking::GnnMessage`] like the filters' (tagged with layer = number of filters, hop 1).
//!
//! Everything a robot uses is its own observation and what its neighbours within `r_c` send,
//! so the team's processes still compute one batched forward: the batched form takes the
//! same counts as dense `[N x 5, N x 5]` matrices (see [`TeamClaims`]).

use crate::ACTIONS;
use tracking::graph::CommGraph;
use tracking::{Observation, RobotId, SensedTarget, TargetId};

/// Values the claims head reads besides the last filter's output: provisional logits, own
/// target counts, expected overlap with lower-id and with higher-id neighbours, 5 each.
pub const SIGNALS: usize = 4 * ACTIONS;

/// Target counts enter the network divided by this (as in the features).
pub const COUNT_SCALE: f32 = 10.0;

/// `softmax(logits)`, computed as both paths compute it.
pub fn probabilities(logits: &[f32; ACTIONS]) -> [f32; ACTIONS] {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut p = logits.map(|l| (l - max).exp());
    let total: f32 = p.iter().sum();
    for v in &mut p {
        *v /= total;
    }
    p
}

/// `(id, mask)` of each target in `targets`, ascending by id.
pub fn sorted_targets(targets: &[SensedTarget], out: &mut Vec<(TargetId, u8)>) {
    out.clear();
    out.extend(targets.iter().map(|t| (t.id, t.primitives)));
    out.sort_unstable();
}

/// The claims message's vector: `p`, then each `(id, mask)` of `targets` (ascending by id).
pub fn encode(p: &[f32; ACTIONS], targets: &[(TargetId, u8)], out: &mut Vec<f32>) {
    out.clear();
    out.extend_from_slice(p);
    for &(id, mask) in targets {
        out.push(id as f32);
        out.push(f32::from(mask));
    }
}

/// A neighbour's claims message, checked: its probabilities and its `[id, mask]` pairs.
#[derive(Clone, Copy, Debug)]
pub struct Claims<'a> {
    pub probabilities: [f32; ACTIONS],
    pairs: &'a [[f32; 2]],
}

impl<'a> Claims<'a> {
    /// Reads a claims vector; `None` if it is not one (too short, odd, non-finite or
    /// non-integer pairs, ids not ascending).
    pub fn decode(vector: &'a [f32]) -> Option<Claims<'a>> {
        let (p, rest) = vector.split_at_checked(ACTIONS)?;
        let (pairs, odd) = rest.as_chunks::<2>();
        let integral = |v: f32| v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v < 16_777_216.0;
        let valid = p.iter().all(|v| v.is_finite())
            && odd.is_empty()
            && pairs
                .iter()
                .all(|&[id, mask]| integral(id) && integral(mask) && mask < 32.0)
            && pairs.windows(2).all(|w| w[0][0] < w[1][0]);
        valid.then(|| Claims {
            probabilities: p.try_into().expect("ACTIONS values"),
            pairs,
        })
    }

    /// The mask the sender gave target `id`, if it sent it.
    fn mask_of(&self, id: TargetId) -> Option<u8> {
        self.pairs
            .binary_search_by_key(&id, |&[t, _]| t as TargetId)
            .ok()
            .map(|k| self.pairs[k][1] as u8)
    }
}

/// Targets each primitive of a robot covers (its `(id, mask)` pairs), `/ COUNT_SCALE`.
pub fn cover(own: &[(TargetId, u8)]) -> [f32; ACTIONS] {
    std::array::from_fn(|a| {
        own.iter().filter(|(_, mask)| mask >> a & 1 == 1).count() as f32 / COUNT_SCALE
    })
}

/// `counts[a][c] = |T_own(a) ∩ T_other(c)|`: how many targets primitive `a` of one robot and
/// primitive `c` of another would both cover.
pub fn overlap_counts(
    own: &[(TargetId, u8)],
    mut other_mask: impl FnMut(TargetId) -> Option<u8>,
) -> [[u8; ACTIONS]; ACTIONS] {
    let mut counts = [[0u8; ACTIONS]; ACTIONS];
    for &(id, mine) in own {
        let Some(theirs) = other_mask(id) else {
            continue;
        };
        for (a, row) in counts.iter_mut().enumerate() {
            if mine >> a & 1 == 0 {
                continue;
            }
            for (c, n) in row.iter_mut().enumerate() {
                *n = n.saturating_add(theirs >> c & 1);
            }
        }
    }
    counts
}

/// The claims head's signals for one robot, from its provisional logits, its own targets and
/// its neighbours' claims (`(sender, claims)`, any order): what the staged path feeds the
/// claims head.
pub fn signals<'a>(
    robot: RobotId,
    logits: &[f32; ACTIONS],
    own: &[(TargetId, u8)],
    neighbours: impl Iterator<Item = (RobotId, Claims<'a>)>,
) -> [f32; SIGNALS] {
    let mut s = [0.0; SIGNALS];
    s[..ACTIONS].copy_from_slice(logits);
    s[ACTIONS..2 * ACTIONS].copy_from_slice(&cover(own));
    for (sender, claims) in neighbours {
        let counts = overlap_counts(own, |id| claims.mask_of(id));
        let offset = if sender < robot { 2 } else { 3 } * ACTIONS;
        for (a, row) in counts.iter().enumerate() {
            let expected: f32 = row
                .iter()
                .zip(&claims.probabilities)
                .map(|(&n, p)| f32::from(n) * p)
                .sum();
            s[offset + a] += expected / COUNT_SCALE;
        }
    }
    s
}

/// A team's claims inputs for the batched forward: each robot's target counts and the
/// overlap counts of each linked pair, from the robots' own observations.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TeamClaims {
    /// `[N, 5]`: targets each robot's primitives cover, `/ COUNT_SCALE`.
    pub cover: Vec<f32>,
    /// `(i, j, counts)` for each robot `i` and neighbour `j`: `counts[a][c]` as in
    /// [`overlap_counts`].
    pub edges: Vec<(u32, u32, [[u8; ACTIONS]; ACTIONS])>,
}

impl TeamClaims {
    /// The claims inputs of the team that observed `observations`, linked by `graph`.
    pub fn of(observations: &[Observation], graph: &CommGraph) -> TeamClaims {
        let sorted: Vec<Vec<(TargetId, u8)>> = observations
            .iter()
            .map(|o| {
                let mut v = Vec::new();
                sorted_targets(&o.targets, &mut v);
                v
            })
            .collect();
        let mut team = TeamClaims::default();
        for own in &sorted {
            team.cover.extend(cover(own));
        }
        for (i, own) in sorted.iter().enumerate() {
            for &j in graph.neighbours(i) {
                let other = &sorted[j as usize];
                let counts = overlap_counts(own, |id| {
                    other
                        .binary_search_by_key(&id, |t| t.0)
                        .ok()
                        .map(|k| other[k].1)
                });
                team.edges.push((i as u32, j, counts));
            }
        }
        team
    }

    /// The dense overlap matrices `[5N, 5N]` (row `5i + a`, column `5j + c`), over
    /// neighbours of lower id and of higher id: the batched form of [`signals`]'s sums.
    pub fn dense(&self, robots: usize) -> (Vec<f32>, Vec<f32>) {
        let side = robots * ACTIONS;
        let (mut lower, mut higher) = (vec![0.0; side * side], vec![0.0; side * side]);
        for &(i, j, counts) in &self.edges {
            let m = if j < i { &mut lower } else { &mut higher };
            for (a, row) in counts.iter().enumerate() {
                for (c, &n) in row.iter().enumerate() {
                    let at = (i as usize * ACTIONS + a) * side + j as usize * ACTIONS + c;
                    m[at] = f32::from(n) / COUNT_SCALE;
                }
            }
        }
        (lower, higher)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    fn target(id: TargetId, primitives: u8) -> SensedTarget {
        SensedTarget {
            id,
            offset: Vector2::zeros(),
            primitives,
        }
    }

    #[test]
    fn a_message_round_trips_and_counts_shared_targets_per_primitive_pair() {
        let mut mine = Vec::new();
        sorted_targets(&[target(9, 0b00011), target(2, 0b00001)], &mut mine);
        let mut theirs = Vec::new();
        sorted_targets(&[target(9, 0b00100), target(4, 0b11111)], &mut theirs);
        let mut vector = Vec::new();
        let p = [0.5, 0.0, 0.5, 0.0, 0.0];
        encode(&p, &theirs, &mut vector);
        assert_eq!(vector, [0.5, 0.0, 0.5, 0.0, 0.0, 4.0, 31.0, 9.0, 4.0]);
        let claims = Claims::decode(&vector).unwrap();
        let counts = overlap_counts(&mine, |id| claims.mask_of(id));
        // Target 9: my primitives 0 and 1, their primitive 2.
        assert_eq!(counts[0], [0, 0, 1, 0, 0]);
        assert_eq!(counts[1], [0, 0, 1, 0, 0]);
        assert_eq!(counts[2], [0; 5]);
        let logits = [1.0, 2.0, 3.0, 4.0, 5.0];
        let lower = signals(7, &logits, &mine, [(3, claims)].into_iter());
        assert_eq!(&lower[..5], &logits);
        assert_eq!(&lower[5..10], &[0.2, 0.1, 0.0, 0.0, 0.0]);
        assert_eq!(&lower[10..15], &[0.05, 0.05, 0.0, 0.0, 0.0]);
        assert_eq!(&lower[15..], &[0.0; 5]);
        let higher = signals(1, &logits, &mine, [(3, claims)].into_iter());
        assert_eq!(&higher[10..15], &[0.0; 5]);
        assert_eq!(&higher[15..], &[0.05, 0.05, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn malformed_claims_are_refused() {
        assert!(Claims::decode(&[0.2; 4]).is_none());
        assert!(Claims::decode(&[0.2, 0.2, 0.2, 0.2, 0.2, 3.0]).is_none());
        assert!(Claims::decode(&[0.2, 0.2, 0.2, f32::NAN, 0.2]).is_none());
        assert!(Claims::decode(&[0.2, 0.2, 0.2, 0.2, 0.2, 3.5, 1.0]).is_none());
        assert!(Claims::decode(&[0.2, 0.2, 0.2, 0.2, 0.2, 3.0, 40.0]).is_none());
        let unsorted = [0.2, 0.2, 0.2, 0.2, 0.2, 5.0, 1.0, 3.0, 1.0];
        assert!(Claims::decode(&unsorted).is_none());
        assert!(Claims::decode(&[0.2; 5]).is_some());
    }

    #[test]
    fn probabilities_sum_to_one() {
        let p = probabilities(&[0.0, 1.0, -3.0, 100.0, 2.0]);
        assert!((p.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert!(p[3] > 0.99);
    }
}
