//! Relevance maps (VI-A-2): how much each network input contributes to the
//! Q-value of one action, `Q(s, a)`, for the MLP ([`QNetwork`]) with or
//! without its convolutional front-end.
//!
//! [`relevance`] takes one input (the view, then the memory features, as the
//! agent builds it) and an action and returns one score per input
//! ([`Relevance`]) by one of three rules ([`RelevanceMethod`]):
//!
//! * `gradient`: the sensitivity `dQ(s, a) / dx_i`, exact (the network is
//!   piecewise linear; at a ReLU whose input is exactly 0 the derivative 0 is
//!   taken). Not a decomposition of Q: a background pixel (value 0) can have a
//!   large gradient.
//! * `grad-input`: gradient x input, `x_i * dQ(s, a) / dx_i`. An input of 0 (a
//!   background pixel, an action not in the history) gets 0.
//! * `lrp-epsilon`: layer-wise relevance propagation with the epsilon rule
//!   (Bach et al. 2015). The output layer's relevance is `Q(s, a)` on output
//!   `a` and 0 elsewhere; each layer then passes an output's relevance `R_j`
//!   down to its inputs in proportion to their share of its pre-activation,
//!   `R_i = sum_j x_i w_ij / (z_j + eps * sign(z_j)) * R_j` (sign(0) = 1),
//!   where `z_j = b_j + sum_i x_i w_ij`. **Biases** are inputs whose relevance
//!   is not passed on: the share `b_j / (z_j + eps sign z_j) * R_j` is
//!   absorbed, as is the share the `eps` term takes, so the scores add up to
//!   `Q(s, a)` only with zero biases and `eps -> 0` ([`Relevance::total`]
//!   against [`Relevance::q`]). A ReLU that is off passes nothing. The
//!   history inputs pass a conv front-end unchanged, and so does their
//!   relevance.
//!
//! For a ReLU network, LRP with `eps -> 0` equals gradient x input (Ancona et
//! al. 2018), biases or not (tested); a larger `eps` damps what flows through
//! weakly activated neurons (`|z_j|` small against `eps`). So the two maps
//! differ only by that damping, and both give 0 to inputs that are 0: they
//! show how the pixels the agent sees (path, target) and the actions it
//! remembers push `Q(s, a)`, never what an absent path pixel would have done.
//!
//! Everything is computed in f64 from the network's f32 parameters, with
//! plain loops in a fixed order (an analysis, not part of training: it never
//! changes a network or a result). [`Relevance::q`] is that f64 forward
//! pass, which agrees with the network's own f32 Q-values to rounding
//! (tested to 1e-5). The recurrent network ([`Network::Recurrent`]) is
//! refused: its Q-values depend on a hidden state carried through the
//! episode, which one input does not hold ([`RelevanceError::Recurrent`]).

use crate::net::QNetwork;
use crate::network::Network;
use std::fmt;
use std::str::FromStr;

/// How [`relevance`] scores the inputs (module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RelevanceMethod {
    /// `gradient`: `dQ(s, a) / dx_i`, the sensitivity.
    Gradient,
    /// `grad-input`: `x_i * dQ(s, a) / dx_i`.
    GradInput,
    /// `lrp-epsilon`: layer-wise relevance propagation, epsilon rule.
    LrpEpsilon,
}

impl RelevanceMethod {
    /// Every method, in the order of the command line's help.
    pub const ALL: [RelevanceMethod; 3] = [
        RelevanceMethod::GradInput,
        RelevanceMethod::LrpEpsilon,
        RelevanceMethod::Gradient,
    ];

    /// The method's name: `gradient`, `grad-input` or `lrp-epsilon`.
    pub fn name(self) -> &'static str {
        match self {
            RelevanceMethod::Gradient => "gradient",
            RelevanceMethod::GradInput => "grad-input",
            RelevanceMethod::LrpEpsilon => "lrp-epsilon",
        }
    }
}

impl fmt::Display for RelevanceMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for RelevanceMethod {
    type Err = RelevanceError;
    fn from_str(s: &str) -> Result<RelevanceMethod, RelevanceError> {
        RelevanceMethod::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| RelevanceError::UnknownMethod(s.to_string()))
    }
}

/// Why [`relevance`] (or parsing a [`RelevanceMethod`]) refused its input.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum RelevanceError {
    /// The method's name is not one of [`RelevanceMethod::ALL`].
    #[error("unknown relevance method '{0}'; use grad-input, lrp-epsilon or gradient")]
    UnknownMethod(String),
    /// The network is the recurrent one, which relevance maps do not cover.
    #[error("relevance maps cover the MLP (with or without its conv front-end), not the recurrent network: a GRU's Q-values depend on the hidden state of the whole episode")]
    Recurrent,
    /// The input does not have the network's number of inputs.
    #[error("the input has {got} values, the network takes {want}")]
    InputLength {
        /// The network's inputs.
        want: usize,
        /// Values given.
        got: usize,
    },
    /// An input value is NaN or infinite.
    #[error("input {index} is {value}, not a finite number")]
    NotFinite {
        /// Index of the value.
        index: usize,
        /// The value.
        value: f32,
    },
    /// The action is not one of the network's outputs.
    #[error("action {action} is not one of the network's {outputs} outputs")]
    Action {
        /// The action asked for.
        action: usize,
        /// Outputs of the network.
        outputs: usize,
    },
    /// A contrast of an action with itself.
    #[error("action {0} cannot be contrasted with itself")]
    SameAction(usize),
    /// LRP's epsilon is not a positive finite number.
    #[error("the LRP epsilon {0} must be a positive finite number, for example 0.01")]
    Epsilon(f64),
}

/// The relevance of every input of one network input for one action's Q-value.
#[derive(Clone, Debug, PartialEq)]
pub struct Relevance {
    /// The method that made the scores.
    pub method: RelevanceMethod,
    /// The action explained (an output index: Up, Down, Left, Right).
    pub action: usize,
    /// For a contrast ([`relevance_contrast`]), the action `action` is
    /// weighed against: the scores are then those of `Q(s, action) - Q(s,
    /// versus)`.
    pub versus: Option<usize>,
    /// Every output's Q-value by the f64 forward pass the scores come from.
    pub q: Vec<f64>,
    /// One score per input, in the input's order (the view row-major, then the
    /// memory features).
    pub scores: Vec<f64>,
}

impl Relevance {
    /// The sum of the scores. For `lrp-epsilon` it is `q[action]` less what
    /// the biases and epsilon absorbed; for `grad-input`, `q[action]` less the
    /// biases' share (the two agree as epsilon goes to 0). For a contrast,
    /// the same of `q[action] - q[versus]`.
    pub fn total(&self) -> f64 {
        self.scores.iter().sum()
    }

    /// The value explained: `q[action]`, or `q[action] - q[versus]` for a
    /// contrast.
    pub fn explained(&self) -> f64 {
        self.q[self.action] - self.versus.map_or(0.0, |b| self.q[b])
    }
}

/// The relevance of each value of `input` for output `action` of `network` by
/// `method`; `epsilon` is LRP's stabiliser (checked, and used, by
/// `lrp-epsilon` only). Errors: a recurrent network, an input of the wrong
/// length or not finite, an action past the outputs, a bad epsilon.
pub fn relevance(
    network: &Network,
    input: &[f32],
    action: usize,
    method: RelevanceMethod,
    epsilon: f64,
) -> Result<Relevance, RelevanceError> {
    match network {
        Network::Mlp(net) => relevance_mlp(net, input, action, method, epsilon),
        Network::Recurrent(_) => Err(RelevanceError::Recurrent),
    }
}

/// [`relevance`] for an MLP (with or without a conv front-end).
pub fn relevance_mlp(
    net: &QNetwork,
    input: &[f32],
    action: usize,
    method: RelevanceMethod,
    epsilon: f64,
) -> Result<Relevance, RelevanceError> {
    if input.len() != net.input_len() {
        return Err(RelevanceError::InputLength {
            want: net.input_len(),
            got: input.len(),
        });
    }
    if let Some((index, &value)) = input.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(RelevanceError::NotFinite { index, value });
    }
    if action >= net.output_len() {
        return Err(RelevanceError::Action {
            action,
            outputs: net.output_len(),
        });
    }
    if method == RelevanceMethod::LrpEpsilon && !(epsilon > 0.0 && epsilon.is_finite()) {
        return Err(RelevanceError::Epsilon(epsilon));
    }
    let graph = Graph::of(net);
    let x: Vec<f64> = input.iter().map(|&v| f64::from(v)).collect();
    let acts = graph.forward(&x);
    let q = acts.last().expect("at least one layer").clone();
    let scores = match method {
        RelevanceMethod::Gradient => graph.gradient(&acts, action),
        RelevanceMethod::GradInput => {
            let g = graph.gradient(&acts, action);
            g.iter().zip(&x).map(|(g, x)| g * x).collect()
        }
        RelevanceMethod::LrpEpsilon => graph.lrp(&acts, action, epsilon),
    };
    Ok(Relevance {
        method,
        action,
        versus: None,
        q,
        scores,
    })
}

/// The relevance of each value of `input` for the difference `Q(s, action) -
/// Q(s, versus)`: what makes the network prefer `action` to `versus` (a
/// relevance map of one Q-value does not say that when the values are
/// close). Every method is linear in the explained output (the gradient is;
/// LRP's backward pass is linear in the output relevance for fixed
/// activations), so the scores are `action`'s less `versus`'s, and for
/// `grad-input` and `lrp-epsilon` they add up to the difference of the
/// values less the biases' (and epsilon's) shares. Errors as [`relevance`],
/// and [`RelevanceError::SameAction`] when `versus == action`.
pub fn relevance_contrast(
    network: &Network,
    input: &[f32],
    action: usize,
    versus: usize,
    method: RelevanceMethod,
    epsilon: f64,
) -> Result<Relevance, RelevanceError> {
    if versus == action {
        return Err(RelevanceError::SameAction(action));
    }
    let a = relevance(network, input, action, method, epsilon)?;
    let b = relevance(network, input, versus, method, epsilon)?;
    Ok(Relevance {
        versus: Some(versus),
        scores: a.scores.iter().zip(&b.scores).map(|(x, y)| x - y).collect(),
        ..a
    })
}

/// What an output of a [`Stage`] does with its pre-activation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Unit {
    /// `max(0, z)`.
    Relu,
    /// `z` (the Q-values).
    Linear,
    /// A copy of one input (weight 1, no bias): a history input passing a
    /// conv layer. Its relevance passes unchanged.
    Copy,
}

/// One layer as a list of terms per output: `z_j = bias_j + sum over
/// terms[j] of x_i * w`.
#[derive(Clone, Debug)]
struct Stage {
    inputs: usize,
    terms: Vec<Vec<(usize, f64)>>,
    bias: Vec<f64>,
    unit: Vec<Unit>,
}

/// The network as a chain of [`Stage`]s: the conv layers (each with the
/// inputs after the view copied behind its features), then the MLP's layers.
#[derive(Clone, Debug)]
struct Graph {
    stages: Vec<Stage>,
}

impl Graph {
    /// The stages of `net`, from its flat parameters (layout of
    /// [`QNetwork::params`]).
    fn of(net: &QNetwork) -> Graph {
        let p = net.params();
        let front = net.front_end();
        let extra = net.input_len() - front.input_len();
        let mut stages = Vec::new();
        let (mut side, mut c_in, mut off) = (front.view(), 1usize, 0usize);
        for c in front.layers() {
            let (k, f) = (c.kernel, c.filters);
            let side_out = side - k + 1;
            let weights = k * k * c_in * f;
            let (w, b) = (&p[off..off + weights], &p[off + weights..off + weights + f]);
            let features_in = side * side * c_in;
            let mut st = Stage {
                inputs: features_in + extra,
                terms: Vec::new(),
                bias: Vec::new(),
                unit: Vec::new(),
            };
            for y in 0..side_out {
                for x in 0..side_out {
                    for fi in 0..f {
                        let mut t = Vec::with_capacity(k * k * c_in);
                        for dy in 0..k {
                            for dx in 0..k {
                                for ci in 0..c_in {
                                    let i = ((y + dy) * side + x + dx) * c_in + ci;
                                    let r = (dy * k + dx) * c_in + ci;
                                    t.push((i, f64::from(w[r * f + fi])));
                                }
                            }
                        }
                        st.terms.push(t);
                        st.bias.push(f64::from(b[fi]));
                        st.unit.push(Unit::Relu);
                    }
                }
            }
            for e in 0..extra {
                st.terms.push(vec![(features_in + e, 1.0)]);
                st.bias.push(0.0);
                st.unit.push(Unit::Copy);
            }
            stages.push(st);
            (side, c_in, off) = (side_out, f, off + weights + f);
        }
        let sizes = net.sizes();
        for l in 0..net.layers() {
            let (nin, nout) = (sizes[l], sizes[l + 1]);
            let o = net.layer_offset(l);
            let unit = if l + 1 < net.layers() {
                Unit::Relu
            } else {
                Unit::Linear
            };
            stages.push(Stage {
                inputs: nin,
                terms: (0..nout)
                    .map(|j| {
                        (0..nin)
                            .map(|i| (i, f64::from(p[o + i * nout + j])))
                            .collect()
                    })
                    .collect(),
                bias: p[o + nin * nout..o + nin * nout + nout]
                    .iter()
                    .map(|&b| f64::from(b))
                    .collect(),
                unit: vec![unit; nout],
            });
        }
        Graph { stages }
    }

    /// Every stage's input, then the last stage's output: `acts[s]` is the
    /// input of stage `s`, `acts[stages]` the Q-values.
    fn forward(&self, x: &[f64]) -> Vec<Vec<f64>> {
        let mut acts = vec![x.to_vec()];
        for st in &self.stages {
            let a = acts.last().expect("the input");
            let out = (0..st.terms.len())
                .map(|j| {
                    let z = st.pre(j, a);
                    match st.unit[j] {
                        Unit::Relu => z.max(0.0),
                        Unit::Linear | Unit::Copy => z,
                    }
                })
                .collect();
            acts.push(out);
        }
        acts
    }

    /// `dQ[action] / dx` by back-propagation through the stages.
    fn gradient(&self, acts: &[Vec<f64>], action: usize) -> Vec<f64> {
        let mut d = vec![0.0; acts[self.stages.len()].len()];
        d[action] = 1.0;
        for (s, st) in self.stages.iter().enumerate().rev() {
            let a = &acts[s];
            let mut down = vec![0.0; st.inputs];
            for (j, t) in st.terms.iter().enumerate() {
                let dz = match st.unit[j] {
                    Unit::Relu if st.pre(j, a) <= 0.0 => 0.0,
                    _ => d[j],
                };
                if dz != 0.0 {
                    for &(i, w) in t {
                        down[i] += w * dz;
                    }
                }
            }
            d = down;
        }
        d
    }

    /// LRP-epsilon of output `action` down to the input (module doc).
    fn lrp(&self, acts: &[Vec<f64>], action: usize, epsilon: f64) -> Vec<f64> {
        let last = &acts[self.stages.len()];
        let mut r = vec![0.0; last.len()];
        r[action] = last[action];
        for (s, st) in self.stages.iter().enumerate().rev() {
            let a = &acts[s];
            let mut down = vec![0.0; st.inputs];
            for (j, t) in st.terms.iter().enumerate() {
                if r[j] == 0.0 {
                    continue;
                }
                if st.unit[j] == Unit::Copy {
                    down[t[0].0] += r[j];
                    continue;
                }
                let z = st.pre(j, a);
                let share = r[j] / (z + if z >= 0.0 { epsilon } else { -epsilon });
                for &(i, w) in t {
                    down[i] += a[i] * w * share;
                }
            }
            r = down;
        }
        r
    }
}

impl Stage {
    /// The pre-activation `z_j` of output `j` on input `a`.
    fn pre(&self, j: usize, a: &[f64]) -> f64 {
        self.terms[j]
            .iter()
            .fold(self.bias[j], |z, &(i, w)| z + a[i] * w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net::{ConvLayer, FrontEnd, Workspace};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use RelevanceMethod::{GradInput, Gradient, LrpEpsilon};

    /// A network with random biases (so that every term matters), from `seed`.
    fn random_net(front: &FrontEnd, sizes: &[usize], seed: u64) -> QNetwork {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut net = QNetwork::with_front_end(front, sizes, &mut rng);
        for v in net.params_mut() {
            *v += 0.1 * (rng.random::<f32>() - 0.5);
        }
        net
    }

    /// An input as the agent sees it: a 7 x 7 view of background 0, path
    /// 150/255 and a target pixel 1, then `memory` history values in [0, 1]
    /// (some 0).
    fn view_like_input(rng: &mut ChaCha8Rng, memory: usize) -> Vec<f32> {
        let mut x: Vec<f32> = (0..49)
            .map(|_| match rng.random_range(0..10) {
                0..=5 => 0.0,
                6..=8 => 150.0 / 255.0,
                _ => 1.0,
            })
            .collect();
        x.extend((0..memory).map(|i| if i % 3 == 0 { 0.0 } else { rng.random::<f32>() }));
        x
    }

    fn scores(net: &QNetwork, x: &[f32], a: usize, m: RelevanceMethod, eps: f64) -> Vec<f64> {
        relevance_mlp(net, x, a, m, eps).unwrap().scores
    }

    /// The explained forward pass is the network's: its f64 Q-values agree
    /// with the network's f32 ones to rounding.
    #[test]
    fn the_f64_forward_pass_is_the_networks() {
        let conv = FrontEnd::new(7, &[ConvLayer::DEFAULT]).unwrap();
        let two = FrontEnd::new(
            7,
            &[
                ConvLayer::DEFAULT,
                ConvLayer {
                    filters: 3,
                    kernel: 2,
                },
            ],
        )
        .unwrap();
        let cases = [
            (FrontEnd::none(), vec![65, 64, 4]),
            (conv, vec![216, 64, 4]),
            (two.clone(), vec![two.features() + 16, 9, 4]),
        ];
        for (i, (front, sizes)) in cases.into_iter().enumerate() {
            let net = random_net(&front, &sizes, 10 + i as u64);
            let mut rng = ChaCha8Rng::seed_from_u64(20 + i as u64);
            for _ in 0..5 {
                let x = view_like_input(&mut rng, 16);
                let mut q = [0.0f32; 4];
                net.q_values(&x, &mut Workspace::default(), &mut q);
                let r = relevance_mlp(&net, &x, 0, GradInput, 0.0).unwrap();
                for k in 0..4 {
                    assert!(
                        (r.q[k] - f64::from(q[k])).abs() < 1e-5,
                        "case {i}: {r:?} {q:?}"
                    );
                }
            }
        }
    }

    /// `Q(x)[action]` by the f64 forward pass.
    fn q_of(net: &QNetwork, x: &[f64], action: usize) -> f64 {
        Graph::of(net).forward(x).last().unwrap()[action]
    }

    /// Central differences of Q in f64. Q is piecewise linear in the input,
    /// so a central difference is the derivative exactly unless a ReLU kink
    /// lies within h = 1e-6 of the input (about one chance in 10^5 per
    /// neuron, and the check would then fail loudly rather than pass
    /// wrongly); its rounding error is about 1e-16 |Q| / h = 1e-10. Hence the
    /// tolerance 1e-7.
    fn check_gradient(net: &QNetwork, x: &[f32]) {
        let h = 1e-6;
        let xd: Vec<f64> = x.iter().map(|&v| f64::from(v)).collect();
        for a in 0..4 {
            let g = scores(net, x, a, Gradient, 0.0);
            let gx = scores(net, x, a, GradInput, 0.0);
            for i in 0..x.len() {
                let (mut up, mut down) = (xd.clone(), xd.clone());
                up[i] += h;
                down[i] -= h;
                let numeric = (q_of(net, &up, a) - q_of(net, &down, a)) / (2.0 * h);
                assert!(
                    (numeric - g[i]).abs() < 1e-7,
                    "{:?} action {a} input {i}: numeric {numeric}, gradient {}",
                    net.sizes(),
                    g[i]
                );
                assert_eq!(gx[i], g[i] * xd[i]);
            }
            assert!(g.iter().any(|&v| v != 0.0), "a dead network proves nothing");
        }
    }

    #[test]
    fn the_gradient_matches_central_differences_on_a_small_net() {
        let net = random_net(&FrontEnd::none(), &[9, 6, 5, 4], 1);
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let x: Vec<f32> = (0..9).map(|_| rng.random::<f32>() * 2.0 - 1.0).collect();
        check_gradient(&net, &x);
    }

    #[test]
    fn the_gradient_matches_central_differences_on_the_65_64_4_net() {
        let net = random_net(&FrontEnd::none(), &[65, 64, 4], 3);
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for _ in 0..3 {
            check_gradient(&net, &view_like_input(&mut rng, 16));
        }
    }

    #[test]
    fn the_gradient_matches_central_differences_through_a_conv_front_end() {
        let front = FrontEnd::new(
            7,
            &[ConvLayer {
                filters: 4,
                kernel: 3,
            }],
        )
        .unwrap();
        let net = random_net(&front, &[front.features() + 16, 8, 4], 5);
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        check_gradient(&net, &view_like_input(&mut rng, 16));
    }

    /// By hand, on a 2-2-4 network: W0 = [[1, -1], [2, 1]] (row i: the
    /// weights from input i), b0 = [0, 1], W1 rows [1, 0, 0, 0] and
    /// [2, 1, 0, 0], b1 = [0.25, 0, 0, 0]. At x = (1, 0.5) the hidden
    /// activations are (2, 0.5), Q = (3.25, 0.5, 0, 0), dQ0/dx = (-1, 4) and
    /// dQ1/dx = (-1, 1).
    #[test]
    fn a_two_input_network_by_hand() {
        #[rustfmt::skip]
        let p = vec![
            1.0, -1.0, 2.0, 1.0, 0.0, 1.0,
            1.0, 0.0, 0.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.25, 0.0, 0.0, 0.0,
        ];
        let net = QNetwork::from_parts(vec![2, 2, 4], p).unwrap();
        let x = [1.0, 0.5];
        let check = |action: usize, method: RelevanceMethod, eps: f64, expected: [f64; 2]| {
            let r = relevance_mlp(&net, &x, action, method, eps).unwrap();
            assert_eq!(r.q, vec![3.25, 0.5, 0.0, 0.0]);
            for (got, want) in r.scores.iter().zip(expected) {
                assert!((got - want).abs() < 1e-9, "{method} action {action}: {r:?}");
            }
        };
        check(0, Gradient, 0.0, [-1.0, 4.0]);
        check(0, GradInput, 0.0, [-1.0, 2.0]);
        check(1, GradInput, 0.0, [-1.0, 0.5]);
        // eps 0.5: the output's relevance 3.25 splits by 3.25 / 3.75 into
        // 26/15 and 13/15 on the hidden units, which pass 52/75 and 65/75 per
        // unit of their weighted inputs
        check(0, LrpEpsilon, 0.5, [-13.0 / 75.0, 169.0 / 150.0]);
        // a vanishing eps gives gradient x input
        check(0, LrpEpsilon, 1e-12, [-1.0, 2.0]);
    }

    /// With zero biases (Glorot initialisation's) and a tiny epsilon, LRP
    /// conserves relevance: the scores add up to Q(s, a), with or without a
    /// conv front-end; non-zero biases absorb a share.
    #[test]
    fn lrp_conserves_q_with_zero_biases_and_a_tiny_epsilon() {
        let front = FrontEnd::new(7, &[ConvLayer::DEFAULT]).unwrap();
        for (front, sizes) in [
            (FrontEnd::none(), vec![65, 64, 4]),
            (front.clone(), vec![front.features() + 16, 64, 4]),
        ] {
            let mut rng = ChaCha8Rng::seed_from_u64(7);
            let net = QNetwork::with_front_end(&front, &sizes, &mut rng);
            let x = view_like_input(&mut rng, 16);
            for a in 0..4 {
                let r = relevance_mlp(&net, &x, a, LrpEpsilon, 1e-12).unwrap();
                assert!(r.q[a].abs() > 1e-3, "a Q-value of 0 proves nothing");
                assert!((r.total() - r.q[a]).abs() < 1e-9, "{sizes:?} {a}: {r:?}");
                let g = relevance_mlp(&net, &x, a, GradInput, 0.0).unwrap();
                assert!((g.total() - g.q[a]).abs() < 1e-9, "{sizes:?} {a}");
            }
            let biased = random_net(&front, &sizes, 8);
            let r = relevance_mlp(&biased, &x, 0, LrpEpsilon, 1e-12).unwrap();
            assert!((r.total() - r.q[0]).abs() > 1e-4, "biases absorb nothing?");
        }
    }

    /// LRP with epsilon -> 0 is gradient x input for a ReLU network, biases
    /// or not; a larger epsilon changes the map.
    #[test]
    fn lrp_with_a_vanishing_epsilon_is_gradient_times_input() {
        let net = random_net(&FrontEnd::none(), &[65, 64, 4], 9);
        let mut rng = ChaCha8Rng::seed_from_u64(10);
        let x = view_like_input(&mut rng, 16);
        for a in 0..4 {
            let lrp = scores(&net, &x, a, LrpEpsilon, 1e-12);
            let gx = scores(&net, &x, a, GradInput, 0.0);
            for (l, g) in lrp.iter().zip(&gx) {
                assert!((l - g).abs() < 1e-9, "action {a}: {l} {g}");
            }
            let wide = scores(&net, &x, a, LrpEpsilon, 0.5);
            assert!(wide.iter().zip(&gx).any(|(l, g)| (l - g).abs() > 1e-4));
        }
    }

    /// An input of zeros has zero gradient x input and LRP relevance, though
    /// its gradient is not zero.
    #[test]
    fn an_input_of_zeros_has_zero_relevance() {
        let net = random_net(&FrontEnd::none(), &[65, 64, 4], 11);
        let x = vec![0.0f32; 65];
        for a in 0..4 {
            assert!(scores(&net, &x, a, GradInput, 0.0)
                .iter()
                .all(|&v| v == 0.0));
            assert!(scores(&net, &x, a, LrpEpsilon, 0.01)
                .iter()
                .all(|&v| v == 0.0));
            assert!(scores(&net, &x, a, Gradient, 0.0).iter().any(|&v| v != 0.0));
        }
    }

    /// The scores of action a depend on the other actions' output weights and
    /// biases not at all: changing them leaves a's scores bit for bit, and
    /// changes another action's.
    #[test]
    fn only_the_chosen_actions_output_matters() {
        let net = random_net(&FrontEnd::none(), &[65, 64, 4], 12);
        let mut other = net.clone();
        let off = other.layer_offset(1);
        let p = other.params_mut();
        for i in 0..64 {
            for j in 1..4 {
                p[off + i * 4 + j] *= -3.0;
            }
        }
        for j in 1..4 {
            p[off + 64 * 4 + j] += 1.0;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let x = view_like_input(&mut rng, 16);
        for m in RelevanceMethod::ALL {
            assert_eq!(scores(&net, &x, 0, m, 0.01), scores(&other, &x, 0, m, 0.01));
            assert_ne!(scores(&net, &x, 1, m, 0.01), scores(&other, &x, 1, m, 0.01));
        }
    }

    /// A contrast explains Q(s, a) - Q(s, b): its gradient matches central
    /// differences of that difference (tolerance as [`check_gradient`]),
    /// and with zero biases and a tiny epsilon it adds up to it.
    #[test]
    fn a_contrast_explains_the_difference_of_two_q_values() {
        let net = Network::Mlp(random_net(&FrontEnd::none(), &[65, 64, 4], 15));
        let Network::Mlp(mlp) = &net else {
            unreachable!()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(16);
        let x = view_like_input(&mut rng, 16);
        let xd: Vec<f64> = x.iter().map(|&v| f64::from(v)).collect();
        let (a, b, h) = (2, 0, 1e-6);
        let c = relevance_contrast(&net, &x, a, b, Gradient, 0.0).unwrap();
        assert_eq!((c.action, c.versus), (a, Some(b)));
        assert_eq!(c.explained(), c.q[a] - c.q[b]);
        for i in 0..x.len() {
            let (mut up, mut down) = (xd.clone(), xd.clone());
            up[i] += h;
            down[i] -= h;
            let diff = |p: &[f64]| q_of(mlp, p, a) - q_of(mlp, p, b);
            let numeric = (diff(&up) - diff(&down)) / (2.0 * h);
            assert!((numeric - c.scores[i]).abs() < 1e-7, "input {i}");
        }
        let zero_bias = Network::Mlp(QNetwork::new(&[65, 64, 4], &mut rng));
        let c = relevance_contrast(&zero_bias, &x, a, b, LrpEpsilon, 1e-12).unwrap();
        assert!(
            c.explained().abs() > 1e-4,
            "a zero difference proves nothing"
        );
        assert!((c.total() - c.explained()).abs() < 1e-9, "{c:?}");
        assert_eq!(
            relevance_contrast(&net, &x, 1, 1, GradInput, 0.0),
            Err(RelevanceError::SameAction(1))
        );
    }

    #[test]
    fn methods_parse_and_print_by_name() {
        for m in RelevanceMethod::ALL {
            assert_eq!(m.to_string().parse::<RelevanceMethod>(), Ok(m));
        }
        assert_eq!("grad-input".parse(), Ok(GradInput));
        assert_eq!(
            "lrp".parse::<RelevanceMethod>(),
            Err(RelevanceError::UnknownMethod("lrp".into()))
        );
    }

    #[test]
    fn bad_requests_are_refused_with_their_reason() {
        let net = random_net(&FrontEnd::none(), &[65, 64, 4], 14);
        let x = vec![0.5f32; 65];
        let check =
            |input: &[f32], action: usize, m: RelevanceMethod, eps: f64, want: RelevanceError| {
                assert_eq!(relevance_mlp(&net, input, action, m, eps), Err(want));
            };
        check(
            &x[..64],
            0,
            GradInput,
            0.0,
            RelevanceError::InputLength { want: 65, got: 64 },
        );
        check(
            &x,
            4,
            GradInput,
            0.0,
            RelevanceError::Action {
                action: 4,
                outputs: 4,
            },
        );
        check(&x, 0, LrpEpsilon, 0.0, RelevanceError::Epsilon(0.0));
        let nan = relevance_mlp(&net, &x, 0, LrpEpsilon, f64::NAN);
        assert!(matches!(nan, Err(RelevanceError::Epsilon(e)) if e.is_nan()));
        let mut bad = x.clone();
        bad[3] = f32::INFINITY;
        check(
            &bad,
            0,
            Gradient,
            0.0,
            RelevanceError::NotFinite {
                index: 3,
                value: f32::INFINITY,
            },
        );
        // epsilon is the LRP rule's only
        assert!(relevance_mlp(&net, &x, 0, GradInput, f64::NAN).is_ok());
        let gru = crate::GruNetwork::new(65, 8, &mut ChaCha8Rng::seed_from_u64(1));
        assert_eq!(
            relevance(&Network::Recurrent(gru), &x, 0, GradInput, 0.0),
            Err(RelevanceError::Recurrent)
        );
    }
}
