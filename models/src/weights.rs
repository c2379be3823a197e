//! The network's parameters as plain `f32` arrays.
//!
//! This is the form weights are stored in, shipped over IPC, validated, and used by the
//! per-robot [`staged`](crate::staged) inference; the burn `Gnn` converts to and
//! from it. Keeping it free of burn lets a robot process validate and run a bundle with no
//! tensor library, and gives every tensor one stable name.
//!
//! Tensor names and shapes (matrices are `[input, output]`, row-major, so `y = b + x W`):
//! - `mlp.{i}.weight`, `mlp.{i}.bias`: the per-robot MLP, ReLU after every layer;
//! - `filter.{l}.tap.{k}.weight` (`k = 0..K`), `filter.{l}.bias`: graph filter `l`,
//!   `y = relu(b + sum_k S^k x H_k)`;
//! - with the [`Attention`](crate::GsoRule::Attention) operator,
//!   `filter.{l}.attention.own` and `filter.{l}.attention.neighbour` (`[input]` each): the
//!   vectors `a` and `c` that score each neighbour;
//! - `head.weight`, `head.bias`: the linear map to the five logits;
//! - with the claims round ([`crate::claims`]), `claims.hidden.weight`, `claims.hidden.bias`
//!   (`[head input + SIGNALS, hidden]`, ReLU after) and `claims.out.weight`,
//!   `claims.out.bias` (`[hidden, 5]`): the correction added to the head's logits.

use crate::ACTIONS;
use crate::architecture::GnnConfig;
use crate::claims::SIGNALS;
use thiserror::Error;

/// Weights that do not fit an architecture, or that hold unusable numbers.
#[derive(Debug, Error, PartialEq)]
pub enum WeightsError {
    #[error("architecture: {what} must be at least 1")]
    ZeroSize { what: String },
    #[error("tensor `{name}` is missing")]
    Missing { name: String },
    #[error("tensor `{name}` is not part of the architecture")]
    Unexpected { name: String },
    #[error("tensor `{name}` has shape {found:?}, the architecture needs {expected:?}")]
    Shape {
        name: String,
        expected: Vec<usize>,
        found: Vec<usize>,
    },
    #[error("tensor `{name}` holds a non-finite value ({value}) at index {index}")]
    NonFinite {
        name: String,
        index: usize,
        value: f32,
    },
}

/// A fully connected layer: `y = b + x W`, `W` of shape `[input, output]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Dense {
    pub input: usize,
    pub output: usize,
    /// Row-major `[input, output]`.
    pub weight: Vec<f32>,
    pub bias: Vec<f32>,
}

impl Dense {
    /// `out = b + x W`.
    pub fn apply(&self, x: &[f32], out: &mut [f32]) {
        out.copy_from_slice(&self.bias);
        accumulate(&self.weight, self.output, x, out);
    }
}

/// `out += x W` for `W` row-major with `cols` columns: row by row, so the inner loop runs
/// over contiguous memory and vectorizes.
pub(crate) fn accumulate(weight: &[f32], cols: usize, x: &[f32], out: &mut [f32]) {
    for (xi, row) in x.iter().zip(weight.chunks_exact(cols)) {
        if *xi == 0.0 {
            continue;
        }
        for (o, w) in out.iter_mut().zip(row) {
            *o += xi * w;
        }
    }
}

/// One graph filter: `K` tap matrices `H_k` of shape `[input, output]` and one bias.
#[derive(Clone, Debug, PartialEq)]
pub struct GraphFilterWeights {
    pub input: usize,
    pub output: usize,
    /// `taps[k]` is `H_k`, row-major `[input, output]`.
    pub taps: Vec<Vec<f32>>,
    pub bias: Vec<f32>,
    /// The learned edge scores, with the [`Attention`](crate::GsoRule::Attention) operator.
    pub attention: Option<AttentionWeights>,
}

/// Scores of one filter's attention: `e_ij = leaky_relu(own . x_i + neighbour . x_j)`.
#[derive(Clone, Debug, PartialEq)]
pub struct AttentionWeights {
    pub own: Vec<f32>,
    pub neighbour: Vec<f32>,
}

/// `sum_i a_i b_i`.
pub(crate) fn dot(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The claims head: `out(relu(hidden([h, signals])))`, added to the head's logits.
#[derive(Clone, Debug, PartialEq)]
pub struct ClaimsWeights {
    pub hidden: Dense,
    pub out: Dense,
}

/// All parameters of a network (the burn `Gnn`, or the staged inference).
#[derive(Clone, Debug, PartialEq)]
pub struct Weights {
    pub mlp: Vec<Dense>,
    pub filters: Vec<GraphFilterWeights>,
    pub head: Dense,
    pub claims: Option<ClaimsWeights>,
}

/// The names of the claims head's two layers.
const CLAIMS_LAYERS: [&str; 2] = ["claims.hidden", "claims.out"];

/// `(input, output)` of the claims head's two layers for `config`.
fn claims_shapes(config: &GnnConfig) -> Option<[(usize, usize); 2]> {
    config
        .claims
        .map(|hidden| [(config.head_input() + SIGNALS, hidden), (hidden, ACTIONS)])
}

/// A named tensor: name, shape, values.
pub type NamedTensor<'a> = (String, Vec<usize>, &'a [f32]);

impl Weights {
    /// Every tensor's name and shape for `config`, in a fixed order.
    pub fn layout(config: &GnnConfig) -> Vec<(String, Vec<usize>)> {
        let mut layout = Vec::new();
        let mut width = config.input;
        for (i, &out) in config.mlp.iter().enumerate() {
            layout.push((format!("mlp.{i}.weight"), vec![width, out]));
            layout.push((format!("mlp.{i}.bias"), vec![out]));
            width = out;
        }
        for (l, &out) in config.filters.iter().enumerate() {
            for k in 0..config.taps {
                layout.push((format!("filter.{l}.tap.{k}.weight"), vec![width, out]));
            }
            layout.push((format!("filter.{l}.bias"), vec![out]));
            if config.gso.is_learned() {
                layout.push((format!("filter.{l}.attention.own"), vec![width]));
                layout.push((format!("filter.{l}.attention.neighbour"), vec![width]));
            }
            width = out;
        }
        layout.push(("head.weight".into(), vec![width, ACTIONS]));
        layout.push(("head.bias".into(), vec![ACTIONS]));
        for (name, (input, output)) in CLAIMS_LAYERS
            .iter()
            .zip(claims_shapes(config).iter().flatten())
        {
            layout.push((format!("{name}.weight"), vec![*input, *output]));
            layout.push((format!("{name}.bias"), vec![*output]));
        }
        layout
    }

    /// Builds weights for `config` from named tensors, checking that every tensor is present
    /// with the right shape and finite values, and that there are no others.
    pub fn from_tensors<'a>(
        config: &GnnConfig,
        tensors: impl IntoIterator<Item = NamedTensor<'a>>,
    ) -> Result<Weights, WeightsError> {
        config.validate()?;
        let mut found = Found::new(tensors, &Weights::layout(config))?;

        let mut width = config.input;
        let mut mlp = Vec::with_capacity(config.mlp.len());
        for (i, &out) in config.mlp.iter().enumerate() {
            mlp.push(found.dense(&format!("mlp.{i}"), (width, out))?);
            width = out;
        }
        let mut filters = Vec::with_capacity(config.filters.len());
        for (l, &out) in config.filters.iter().enumerate() {
            let taps = (0..config.taps)
                .map(|k| found.take(&format!("filter.{l}.tap.{k}.weight"), &[width, out]))
                .collect::<Result<_, _>>()?;
            let bias = found.take(&format!("filter.{l}.bias"), &[out])?;
            let attention = match config.gso.is_learned() {
                true => Some(AttentionWeights {
                    own: found.take(&format!("filter.{l}.attention.own"), &[width])?,
                    neighbour: found.take(&format!("filter.{l}.attention.neighbour"), &[width])?,
                }),
                false => None,
            };
            filters.push(GraphFilterWeights {
                input: width,
                output: out,
                taps,
                bias,
                attention,
            });
            width = out;
        }
        let head = found.dense("head", (width, ACTIONS))?;
        let claims = match claims_shapes(config) {
            Some([hidden, out]) => Some(ClaimsWeights {
                hidden: found.dense(CLAIMS_LAYERS[0], hidden)?,
                out: found.dense(CLAIMS_LAYERS[1], out)?,
            }),
            None => None,
        };
        Ok(Weights {
            mlp,
            filters,
            head,
            claims,
        })
    }

    /// Every tensor with its name and shape, in [`Weights::layout`] order.
    pub fn tensors(&self) -> Vec<NamedTensor<'_>> {
        let mut out = Vec::new();
        for (i, d) in self.mlp.iter().enumerate() {
            out.push((
                format!("mlp.{i}.weight"),
                vec![d.input, d.output],
                &d.weight[..],
            ));
            out.push((format!("mlp.{i}.bias"), vec![d.output], &d.bias[..]));
        }
        for (l, f) in self.filters.iter().enumerate() {
            for (k, h) in f.taps.iter().enumerate() {
                out.push((
                    format!("filter.{l}.tap.{k}.weight"),
                    vec![f.input, f.output],
                    &h[..],
                ));
            }
            out.push((format!("filter.{l}.bias"), vec![f.output], &f.bias[..]));
            if let Some(a) = &f.attention {
                out.push((
                    format!("filter.{l}.attention.own"),
                    vec![f.input],
                    &a.own[..],
                ));
                out.push((
                    format!("filter.{l}.attention.neighbour"),
                    vec![f.input],
                    &a.neighbour[..],
                ));
            }
        }
        let layers = std::iter::once(("head", &self.head)).chain(
            self.claims
                .iter()
                .flat_map(|i| CLAIMS_LAYERS.into_iter().zip([&i.hidden, &i.out])),
        );
        for (name, d) in layers {
            out.push((
                format!("{name}.weight"),
                vec![d.input, d.output],
                &d.weight[..],
            ));
            out.push((format!("{name}.bias"), vec![d.output], &d.bias[..]));
        }
        out
    }

    /// Checks these weights against `config`: shapes, and finite values.
    pub fn validate(&self, config: &GnnConfig) -> Result<(), WeightsError> {
        Weights::from_tensors(config, self.tensors()).map(|_| ())
    }

    /// Total number of scalar parameters.
    pub fn parameter_count(&self) -> usize {
        self.tensors().iter().map(|(_, _, v)| v.len()).sum()
    }
}

fn check_finite(name: &str, values: &[f32]) -> Result<(), WeightsError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(WeightsError::NonFinite {
            name: name.to_string(),
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

/// The tensors of a bundle by name, each taken once with the shape its layer needs.
struct Found<'a>(std::collections::HashMap<String, (Vec<usize>, &'a [f32])>);

impl<'a> Found<'a> {
    /// The tensors by name; a name `layout` does not list is unexpected.
    fn new(
        tensors: impl IntoIterator<Item = NamedTensor<'a>>,
        layout: &[(String, Vec<usize>)],
    ) -> Result<Found<'a>, WeightsError> {
        let mut found = std::collections::HashMap::new();
        for (name, shape, values) in tensors {
            if !layout.iter().any(|(n, _)| *n == name) {
                return Err(WeightsError::Unexpected { name });
            }
            found.insert(name, (shape, values));
        }
        Ok(Found(found))
    }

    fn take(&mut self, name: &str, expected: &[usize]) -> Result<Vec<f32>, WeightsError> {
        let (shape, values) = self.0.remove(name).ok_or_else(|| WeightsError::Missing {
            name: name.to_string(),
        })?;
        if shape != expected || values.len() != expected.iter().product::<usize>() {
            return Err(WeightsError::Shape {
                name: name.to_string(),
                expected: expected.to_vec(),
                found: shape,
            });
        }
        check_finite(name, values)?;
        Ok(values.to_vec())
    }

    /// The dense layer `name` (its `.weight` and `.bias`) from `input` to `output` values.
    fn dense(
        &mut self,
        name: &str,
        (input, output): (usize, usize),
    ) -> Result<Dense, WeightsError> {
        Ok(Dense {
            input,
            output,
            weight: self.take(&format!("{name}.weight"), &[input, output])?,
            bias: self.take(&format!("{name}.bias"), &[output])?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FeatureSet;

    fn counting(config: &GnnConfig) -> Vec<(String, Vec<usize>, Vec<f32>)> {
        Weights::layout(config)
            .into_iter()
            .map(|(n, s)| {
                let len = s.iter().product::<usize>();
                (n, s, (0..len).map(|i| i as f32 * 1e-3).collect())
            })
            .collect()
    }

    fn borrow(t: &[(String, Vec<usize>, Vec<f32>)]) -> Vec<NamedTensor<'_>> {
        t.iter()
            .map(|(n, s, v)| (n.clone(), s.clone(), &v[..]))
            .collect()
    }

    #[test]
    fn paper_architecture_has_about_twelve_thousand_parameters() {
        let config = GnnConfig::paper(FeatureSet::Paper.width());
        let tensors = counting(&config);
        let w = Weights::from_tensors(&config, borrow(&tensors)).unwrap();
        assert_eq!(w.parameter_count(), 12_125);
        assert_eq!(config.parameter_count(), 12_125);
        let back: Vec<_> = w.tensors().into_iter().map(|(n, s, _)| (n, s)).collect();
        assert_eq!(back, Weights::layout(&config));
    }

    #[test]
    fn attention_adds_two_vectors_per_filter() {
        let mut config = GnnConfig::paper(FeatureSet::Rich.width());
        let plain = config.parameter_count();
        config.gso = crate::GsoRule::Attention;
        assert_eq!(config.parameter_count(), plain + 2 * (8 + 32));
        let tensors = counting(&config);
        let w = Weights::from_tensors(&config, borrow(&tensors)).unwrap();
        assert_eq!(w.filters[1].attention.as_ref().unwrap().own.len(), 32);
        let back: Vec<_> = w.tensors().into_iter().map(|(n, s, _)| (n, s)).collect();
        assert_eq!(back, Weights::layout(&config));
    }

    #[test]
    fn the_claims_head_reads_the_last_filter_and_the_signals() {
        let mut config = GnnConfig::paper(FeatureSet::Rich.width());
        let plain = config.parameter_count();
        config.claims = Some(16);
        assert_eq!(
            config.parameter_count(),
            plain + (128 + SIGNALS) * 16 + 16 + 16 * ACTIONS + ACTIONS
        );
        let tensors = counting(&config);
        let w = Weights::from_tensors(&config, borrow(&tensors)).unwrap();
        assert_eq!(w.claims.as_ref().unwrap().hidden.input, 128 + SIGNALS);
        let back: Vec<_> = w.tensors().into_iter().map(|(n, s, _)| (n, s)).collect();
        assert_eq!(back, Weights::layout(&config));
        // Without the round, its tensors are not part of the network.
        config.claims = None;
        assert!(matches!(
            Weights::from_tensors(&config, borrow(&tensors)),
            Err(WeightsError::Unexpected { .. })
        ));
    }

    #[test]
    fn rejects_wrong_shape_missing_extra_and_nan() {
        let config = GnnConfig::paper(60);
        let mut tensors = counting(&config);
        tensors[0].1 = vec![61, 32];
        assert!(matches!(
            Weights::from_tensors(&config, borrow(&tensors)),
            Err(WeightsError::Shape { name, .. }) if name == "mlp.0.weight"
        ));

        let mut tensors = counting(&config);
        tensors.pop();
        assert_eq!(
            Weights::from_tensors(&config, borrow(&tensors)),
            Err(WeightsError::Missing {
                name: "head.bias".into()
            })
        );

        let mut tensors = counting(&config);
        tensors.push(("extra".into(), vec![1], vec![0.0]));
        assert!(matches!(
            Weights::from_tensors(&config, borrow(&tensors)),
            Err(WeightsError::Unexpected { .. })
        ));

        let mut tensors = counting(&config);
        tensors[3].2[7] = f32::INFINITY;
        assert!(matches!(
            Weights::from_tensors(&config, borrow(&tensors)),
            Err(WeightsError::NonFinite { index: 7, .. })
        ));
    }
}
