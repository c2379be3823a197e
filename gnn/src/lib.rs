//! The graph neural network as a burn module: the batched path that trains, and the batched
//! forward of a whole team that the robots' staged inference must match.
//!
//! It lives apart from `models`, which holds everything a robot process runs (features,
//! weights, bundles, the staged inference) without burn: a cargo feature that added burn to
//! `models` would change `models` between a build of the launcher and one of the whole
//! workspace, and every crate above it would be compiled twice.
//!
//! Per robot, an MLP (ReLU after every layer) turns features into a local vector; graph
//! filters mix vectors over the communication graph, `y = relu(b + sum_{k<K} S^k x H_k)`;
//! a linear head gives five logits. With `K = 2` taps a filter needs one exchange with the
//! neighbours, which is the paper's one hop. With the claims round
//! ([`models::claims`]), those logits are provisional: a claims head corrects them from what
//! the neighbours mean to take ([`ClaimsTensors`]).
//!
//! The module computes exactly what the per-robot [`staged`](models::staged) path computes
//! (the same order of operations up to floating-point summation order), which the tests
//! check to 1e-4.

use burn::module::Param;
use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::{leaky_relu, relu};
use models::claims::{SIGNALS, TeamClaims};
use models::gso::{ATTENTION_SLOPE, GsoRule};
use models::weights::{AttentionWeights, ClaimsWeights, Dense, GraphFilterWeights};
use models::{ACTIONS, Bundle, BundleError, GnnConfig, Manifest, Weights, WeightsError};

/// One graph filter: tap `k` is a bias-free linear map `H_k`, except tap 0 which carries `b`.
#[derive(Module, Debug)]
pub struct GraphFilter {
    taps: Vec<Linear>,
    attention: Option<EdgeAttention>,
}

/// The learned shift operator of [`GsoRule::Attention`]: two bias-free maps to one score.
#[derive(Module, Debug)]
pub struct EdgeAttention {
    own: Linear,
    neighbour: Linear,
}

impl EdgeAttention {
    fn new(width: usize, device: &Device) -> EdgeAttention {
        let score = || LinearConfig::new(width, 1).with_bias(false).init(device);
        EdgeAttention {
            own: score(),
            neighbour: score(),
        }
    }

    /// `s_ij = softmax_j(leaky_relu(a . x_i + c . x_j))` over the neighbours `mask_ij = 1`;
    /// rows without neighbours stay zero.
    fn operator(&self, x: &Tensor<3>, mask: &Tensor<3>) -> Tensor<3> {
        let own = self.own.forward(x.clone());
        let neighbour = self.neighbour.forward(x.clone()).swap_dims(1, 2);
        let scores = leaky_relu(own + neighbour, f64::from(ATTENTION_SLOPE));
        // Non-neighbours sink far below any score before the row's maximum is taken.
        let scores = scores + (mask.clone() - 1.0) * 1e9;
        let max = scores.clone().max_dim(2);
        let weights = (scores - max).exp() * mask.clone();
        let total = weights.clone().sum_dim(2).clamp_min(1e-30);
        weights / total
    }
}

impl GraphFilter {
    /// `relu(b + sum_k S^k x H_k)` for `x: [B, N, F]`, `s: [B, N, N]` (the mask of
    /// neighbours, with a learned operator).
    fn forward(&self, x: Tensor<3>, s: &Tensor<3>) -> Tensor<3> {
        let learned;
        let s = match &self.attention {
            Some(attention) => {
                learned = attention.operator(&x, s);
                &learned
            }
            None => s,
        };
        let mut z = x;
        let mut y = self.taps[0].forward(z.clone());
        for tap in &self.taps[1..] {
            z = s.clone().matmul(z);
            y = y + tap.forward(z.clone());
        }
        relu(y)
    }
}

/// The claims head: `out(relu(hidden([h, signals])))`, added to the head's logits.
#[derive(Module, Debug)]
pub struct ClaimsHead {
    hidden: Linear,
    out: Linear,
}

/// A batch's inputs to the claims round, from [`TeamClaims`]: each robot's target counts
/// `cover: [B, N, 5]` and the overlap counts with neighbours of lower and of higher id,
/// `lower`, `higher: [B, 5N, 5N]` (row `5i + a`, column `5j + c`).
#[derive(Clone, Debug)]
pub struct ClaimsTensors {
    pub cover: Tensor<3>,
    pub lower: Tensor<3>,
    pub higher: Tensor<3>,
}

impl ClaimsTensors {
    /// The tensors of `teams`, each of `robots` robots, on `device`.
    pub fn of(teams: &[&TeamClaims], robots: usize, device: &Device) -> ClaimsTensors {
        let side = robots * ACTIONS;
        let mut cover = Vec::with_capacity(teams.len() * side);
        let (mut lower, mut higher) = (Vec::new(), Vec::new());
        for team in teams {
            cover.extend_from_slice(&team.cover);
            let (l, h) = team.dense(robots);
            lower.extend(l);
            higher.extend(h);
        }
        let b = teams.len();
        let tensor =
            |v: Vec<f32>, shape: [usize; 3]| Tensor::from_data(TensorData::new(v, shape), device);
        ClaimsTensors {
            cover: tensor(cover, [b, robots, ACTIONS]),
            lower: tensor(lower, [b, side, side]),
            higher: tensor(higher, [b, side, side]),
        }
    }
}

impl ClaimsHead {
    /// The corrected logits from the provisional ones, the head's input `h: [B, N, F]` and
    /// the team's claims inputs.
    fn forward(&self, h: Tensor<3>, logits: Tensor<3>, inputs: &ClaimsTensors) -> Tensor<3> {
        let [b, n, _] = logits.dims();
        let p = burn::tensor::activation::softmax(logits.clone(), 2).reshape([b, n * ACTIONS, 1]);
        let expected =
            |overlap: &Tensor<3>| overlap.clone().matmul(p.clone()).reshape([b, n, ACTIONS]);
        let signals = Tensor::cat(
            vec![
                h,
                logits.clone(),
                inputs.cover.clone(),
                expected(&inputs.lower),
                expected(&inputs.higher),
            ],
            2,
        );
        logits + self.out.forward(relu(self.hidden.forward(signals)))
    }
}

/// The network. Create it with [`Gnn::new`] (random) or [`Gnn::from_weights`].
#[derive(Module, Debug)]
pub struct Gnn {
    mlp: Vec<Linear>,
    filters: Vec<GraphFilter>,
    head: Linear,
    claims: Option<ClaimsHead>,
}

impl Gnn {
    /// A freshly initialized network (burn's default initializers). Seed the device first
    /// (`device.seed(..)`) for reproducible weights.
    pub fn new(config: &GnnConfig, device: &Device) -> Result<Gnn, WeightsError> {
        config.validate()?;
        let mut width = config.input;
        let mut mlp = Vec::with_capacity(config.mlp.len());
        for &out in &config.mlp {
            mlp.push(LinearConfig::new(width, out).init(device));
            width = out;
        }
        let mut filters = Vec::with_capacity(config.filters.len());
        for &out in &config.filters {
            let taps = (0..config.taps)
                .map(|k| LinearConfig::new(width, out).with_bias(k == 0).init(device))
                .collect();
            let attention = config
                .gso
                .is_learned()
                .then(|| EdgeAttention::new(width, device));
            filters.push(GraphFilter { taps, attention });
            width = out;
        }
        let head = LinearConfig::new(width, ACTIONS).init(device);
        let claims = config.claims.map(|hidden| ClaimsHead {
            hidden: LinearConfig::new(width + SIGNALS, hidden).init(device),
            out: LinearConfig::new(hidden, ACTIONS).init(device),
        });
        Ok(Gnn {
            mlp,
            filters,
            head,
            claims,
        })
    }

    /// Whether the network has the claims round (its forward needs [`ClaimsTensors`]).
    pub fn has_claims(&self) -> bool {
        self.claims.is_some()
    }

    /// The network holding `bundle`'s weights, on `device`.
    pub fn from_bundle(bundle: &Bundle, device: &Device) -> Gnn {
        Gnn::from_weights(bundle.weights(), device)
    }

    /// A bundle of the network's current parameters under `manifest`.
    pub fn to_bundle(&self, manifest: Manifest) -> Result<Bundle, BundleError> {
        Bundle::new(manifest, self.to_weights())
    }

    /// The network holding `weights`, on `device` (an autodiff device makes it trainable).
    pub fn from_weights(weights: &Weights, device: &Device) -> Gnn {
        let matrix = |w: &[f32], rows: usize, cols: usize| -> Param<Tensor<2>> {
            Param::from_data(TensorData::new(w.to_vec(), [rows, cols]), device)
        };
        let vector = |b: &[f32]| -> Param<Tensor<1>> {
            Param::from_data(TensorData::new(b.to_vec(), [b.len()]), device)
        };
        let dense = |d: &Dense| Linear {
            weight: matrix(&d.weight, d.input, d.output),
            bias: Some(vector(&d.bias)),
        };
        let filters = weights
            .filters
            .iter()
            .map(|f| GraphFilter {
                taps: f
                    .taps
                    .iter()
                    .enumerate()
                    .map(|(k, h)| Linear {
                        weight: matrix(h, f.input, f.output),
                        bias: (k == 0).then(|| vector(&f.bias)),
                    })
                    .collect(),
                attention: f.attention.as_ref().map(|a| EdgeAttention {
                    own: Linear {
                        weight: matrix(&a.own, f.input, 1),
                        bias: None,
                    },
                    neighbour: Linear {
                        weight: matrix(&a.neighbour, f.input, 1),
                        bias: None,
                    },
                }),
            })
            .collect();
        Gnn {
            mlp: weights.mlp.iter().map(dense).collect(),
            filters,
            head: dense(&weights.head),
            claims: weights.claims.as_ref().map(|i| ClaimsHead {
                hidden: dense(&i.hidden),
                out: dense(&i.out),
            }),
        }
    }

    /// The parameters as plain arrays (what a [`Bundle`](crate::Bundle) stores).
    pub fn to_weights(&self) -> Weights {
        fn values<const D: usize>(p: &Param<Tensor<D>>) -> Vec<f32> {
            p.val()
                .into_data()
                .try_into_vec_as::<f32>()
                .expect("float parameters convert to f32")
        }
        let dense = |l: &Linear| {
            let [input, output] = l.weight.val().dims();
            Dense {
                input,
                output,
                weight: values(&l.weight),
                bias: l
                    .bias
                    .as_ref()
                    .map(values)
                    .unwrap_or_else(|| vec![0.0; output]),
            }
        };
        let filters = self
            .filters
            .iter()
            .map(|f| {
                let [input, output] = f.taps[0].weight.val().dims();
                GraphFilterWeights {
                    input,
                    output,
                    taps: f.taps.iter().map(|t| values(&t.weight)).collect(),
                    bias: f.taps[0]
                        .bias
                        .as_ref()
                        .map(values)
                        .unwrap_or_else(|| vec![0.0; output]),
                    attention: f.attention.as_ref().map(|a| AttentionWeights {
                        own: values(&a.own.weight),
                        neighbour: values(&a.neighbour.weight),
                    }),
                }
            })
            .collect();
        Weights {
            mlp: self.mlp.iter().map(dense).collect(),
            filters,
            head: dense(&self.head),
            claims: self.claims.as_ref().map(|i| ClaimsWeights {
                hidden: dense(&i.hidden),
                out: dense(&i.out),
            }),
        }
    }

    /// Logits `[B, N, 5]` for a batch of `B` teams of `N` robots: features `x: [B, N, F]`,
    /// shift operators `s: [B, N, N]` (see [`gso_tensor`]). Teams of different sizes can share
    /// a batch by padding with isolated robots (zero rows and columns of `s`) whose outputs
    /// the loss ignores. A network with the claims round needs `claims` (and panics without
    /// it); one without ignores it.
    pub fn forward_batch(
        &self,
        x: Tensor<3>,
        s: Tensor<3>,
        claims: Option<&ClaimsTensors>,
    ) -> Tensor<3> {
        self.forward_rounds(x, s, claims).0
    }

    /// The logits as [`forward_batch`](Self::forward_batch), and with the claims round also
    /// the provisional logits the claims head corrected (which training can supervise).
    pub fn forward_rounds(
        &self,
        x: Tensor<3>,
        s: Tensor<3>,
        claims: Option<&ClaimsTensors>,
    ) -> (Tensor<3>, Option<Tensor<3>>) {
        let mut h = x;
        for layer in &self.mlp {
            h = relu(layer.forward(h));
        }
        for filter in &self.filters {
            h = filter.forward(h, &s);
        }
        let logits = self.head.forward(h.clone());
        match &self.claims {
            Some(head) => {
                let inputs = claims.expect("a network with the claims round needs its inputs");
                (head.forward(h, logits.clone(), inputs), Some(logits))
            }
            None => (logits, None),
        }
    }

    /// Logits `[N, 5]` for one team: features `[N, F]`, shift operator `[N, N]`, and with
    /// the claims round its inputs (a batch of one team).
    pub fn forward(&self, x: Tensor<2>, s: Tensor<2>, claims: Option<&ClaimsTensors>) -> Tensor<2> {
        let logits = self.forward_batch(x.unsqueeze_dim(0), s.unsqueeze_dim(0), claims);
        logits.squeeze_dim(0)
    }
}

/// The team's shift operator `[N, N]` on `device`, by `rule` from its neighbour lists: the
/// same weights each robot computes in the staged path (for a learned rule, the mask the
/// network computes them on).
pub fn gso_tensor(rule: GsoRule, graph: &tracking::graph::CommGraph, device: &Device) -> Tensor<2> {
    let n = graph.len();
    Tensor::from_data(TensorData::new(rule.dense(graph), [n, n]), device)
}

/// Features `[N, F]` on `device` from row-major values.
pub fn feature_tensor(features: &[f32], width: usize, device: &Device) -> Tensor<2> {
    assert_eq!(features.len() % width, 0, "features are not whole rows");
    let n = features.len() / width;
    Tensor::from_data(TensorData::new(features.to_vec(), [n, width]), device)
}
