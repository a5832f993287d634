//! [`GruNetwork`]: the recurrent network of [`crate::DrqnAgent`] and of the
//! actor-critic learner ([`crate::ActorCriticConfig`]), one GRU layer followed
//! by a linear head (4 Q-values, or 4 action logits and a state value), with
//! hand-written f32 kernels.
//!
//! # The cell
//! For input `x` (the same input the MLP gets: view, then history features) and
//! previous state `h` (`units` values, zero at an episode's start):
//!
//! ```text
//! z  = sigmoid(x Wz + h Uz + bz)          update gate
//! r  = sigmoid(x Wr + h Ur + br)          reset gate
//! n  = tanh(x Wn + (r * h) Un + bn)       candidate
//! h' = (1 - z) * n + z * h                new state
//! Q  = h' V + c                           the head: 4 Q-values in `Action` order
//!                                         (or 4 logits, then a value)
//! ```
//!
//! (Cho et al.'s GRU, the reset gate applied before the recurrent product.)
//! `sigmoid` and `tanh` are built on an `exp` of plain f32 arithmetic (within
//! about 2 ulp; `libm`'s `expf` and `tanhf`, one scalar call each, made a learning
//! step about 3 times slower), so they give the same bits on every platform.
//!
//! # Parameters
//! One flat `Vec<f32>`, with `n` inputs, `H` units and `G = 3H` gate columns
//! (each row holds the `z`, `r` and `n` columns, in that order):
//!
//! | group | shape | offset |
//! | --- | --- | --- |
//! | `W` input weights | `n x G`, row `i` from input `i` | `0` |
//! | `U` recurrent weights | `H x G`, row `j` from `h[j]` (`z`, `r`) and `(r * h)[j]` (`n`) | `n G` |
//! | `b` gate biases | `G` | `(n + H) G` |
//! | `V` head weights | `H x O` (`O` outputs), row `j` from `h'[j]` | `(n + H + 1) G` |
//! | `c` head biases | `O` | `(n + H + 1) G + O H` |
//!
//! Initialisation: Glorot uniform `U(-l, l)`, `l = sqrt(6 / (fan_in + fan_out))`,
//! for `W` (fan `n`, `G`), then `U` (fan `H`, `G`), then `V` (fan `H`, `O`), drawn in
//! that order from the given rng; zero biases.
//!
//! # Kernels and bit-identical results
//! As in [`crate::QNetwork`], every product runs through [`crate::kernels`]
//! (fused multiply-add chains in a fixed order per output, vectorised across
//! outputs), so the results are the same bits on every kernel path. The input
//! product and the gradient sums skip terms with an exactly zero factor
//! (data-dependent only); the two recurrent products of the forward pass take
//! every term and run four samples per pass over `U`. Each output gets the
//! same operations in the same order whatever the batch size or a sample's
//! place in it, so one-step forward passes ([`GruNetwork::step`]) equal the
//! rows of a batched sequence forward pass ([`GruNetwork::forward_seq`]) bit
//! for bit. Gradient sums over a batch of sequences run over steps from last
//! to first, samples in order within a step.

use crate::kernels::{self, accumulate_in, axpy_in, dense_rows_in, Simd, Start};
use crate::Error;
use rand::Rng;
use worldgen::task::Action;

const NA: usize = Action::COUNT;

/// A GRU layer and a linear Q-value head with flat parameters (layout in the
/// module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct GruNetwork {
    /// `[inputs, units, outputs]`.
    sizes: Vec<usize>,
    params: crate::kernels::Floats,
}

/// Number of parameters of a [`GruNetwork`] with `inputs` inputs, `units`
/// units and `outputs` head outputs.
pub fn gru_param_count(inputs: usize, units: usize, outputs: usize) -> usize {
    (inputs + units + 1) * 3 * units + units * outputs + outputs
}

/// `e^x` for `x` clamped to [-87, 87] (NaN stays NaN), within about 2 ulp:
/// Cody-Waite reduction `x = k ln 2 + r`, `|r| <= ln 2 / 2`, a degree-6 Taylor
/// polynomial of `e^r` and `2^k` from the exponent bits. Plain f32 arithmetic
/// (no `mul_add`, rounding by the `1.5 * 2^23` trick), so the compiler can
/// vectorise it and every SIMD level gives the same bits.
#[inline(always)]
pub(crate) fn exp(x: f32) -> f32 {
    const SHIFT: f32 = 12_582_912.0; // 1.5 * 2^23
    let x = x.clamp(-87.0, 87.0); // NaN stays NaN
    let k = (x * std::f32::consts::LOG2_E + SHIFT) - SHIFT;
    let r = (x - k * 0.693_359_4) - k * -2.121_944_4e-4;
    let p = 1.0 / 720.0;
    let p = p * r + 1.0 / 120.0;
    let p = p * r + 1.0 / 24.0;
    let p = p * r + 1.0 / 6.0;
    let p = p * r + 0.5;
    let p = p * r + 1.0;
    let p = p * r + 1.0;
    let scale = f32::from_bits((((k as i32) + 127) as u32) << 23);
    p * scale
}

/// `1 / (1 + e^-v)`; in [1.6e-38, 1] (never subnormal).
#[inline(always)]
fn sigmoid(v: f32) -> f32 {
    1.0 / (1.0 + exp(-v))
}

/// `tanh(v) = 1 - 2 / (e^(2v) + 1)`, absolute error below about 1e-7.
#[inline(always)]
fn tanh(v: f32) -> f32 {
    1.0 - 2.0 / (exp(2.0 * v) + 1.0)
}

/// The non-zero values of `v` as `(index, value)` terms, in index order.
#[inline(always)]
fn nonzero(v: &[f32], out: &mut Vec<(usize, f32)>) {
    out.clear();
    out.extend(
        v.iter()
            .enumerate()
            .filter(|(_, &c)| c != 0.0)
            .map(|(i, &c)| (i, c)),
    );
}

impl GruNetwork {
    /// A Q-network for `inputs` inputs and `units` GRU units (a head of 4
    /// Q-values), Glorot uniform weights from `rng`, zero biases. Panics on a
    /// zero size.
    pub fn new<R: Rng + ?Sized>(inputs: usize, units: usize, rng: &mut R) -> GruNetwork {
        GruNetwork::with_outputs(inputs, units, NA, rng)
    }

    /// A network with a head of `outputs` values: 4 Q-values
    /// ([`GruNetwork::new`]), or the actor-critic's 4 action logits and a
    /// state value ([`crate::ActorCriticConfig`]). The head's first 4 outputs
    /// are always the action preferences, in `Action` order, that acting and
    /// evaluation take the argmax of. Panics on a zero size.
    pub fn with_outputs<R: Rng + ?Sized>(
        inputs: usize,
        units: usize,
        outputs: usize,
        rng: &mut R,
    ) -> GruNetwork {
        assert!(
            inputs > 0 && units > 0 && outputs >= NA,
            "bad sizes {inputs} {units} {outputs}"
        );
        let g = 3 * units;
        let mut params = Vec::with_capacity(gru_param_count(inputs, units, outputs));
        let mut glorot = |params: &mut Vec<f32>, fan_in: usize, fan_out: usize| {
            let limit = (6.0 / (fan_in + fan_out) as f64).sqrt() as f32;
            for _ in 0..fan_in * fan_out {
                params.push((rng.random::<f32>() * 2.0 - 1.0) * limit);
            }
        };
        glorot(&mut params, inputs, g);
        glorot(&mut params, units, g);
        params.extend(std::iter::repeat_n(0.0, g));
        glorot(&mut params, units, outputs);
        params.extend(std::iter::repeat_n(0.0, outputs));
        GruNetwork {
            sizes: vec![inputs, units, outputs],
            params: params.into(),
        }
    }

    /// A network from its sizes (`[inputs, units, outputs]`, 4 or 5 outputs)
    /// and flat parameters.
    pub fn from_parts(sizes: Vec<usize>, params: Vec<f32>) -> Result<GruNetwork, Error> {
        let ok = sizes.len() == 3
            && sizes[0] > 0
            && sizes[1] > 0
            && (sizes[2] == NA || sizes[2] == NA + 1)
            && gru_param_count(sizes[0], sizes[1], sizes[2]) == params.len();
        if !ok {
            return Err(Error::ShapeMismatch {
                expected: sizes.clone(),
                found: vec![params.len()],
            });
        }
        Ok(GruNetwork {
            sizes,
            params: params.into(),
        })
    }

    /// `[inputs, units, outputs]`.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Number of inputs.
    pub fn input_len(&self) -> usize {
        self.sizes[0]
    }

    /// Size of the hidden state.
    pub fn units(&self) -> usize {
        self.sizes[1]
    }

    /// Number of head outputs: 4 Q-values, or 4 logits and a value.
    pub fn outputs(&self) -> usize {
        self.sizes[2]
    }

    /// All parameters, flat (layout in the module doc).
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// All parameters, mutable.
    pub fn params_mut(&mut self) -> &mut [f32] {
        &mut self.params
    }

    /// Copies the parameters of `other` (same sizes) into this network.
    pub fn copy_from(&mut self, other: &GruNetwork) {
        assert_eq!(self.sizes, other.sizes);
        self.params.copy_from_slice(&other.params);
    }

    /// The ranges of the weight groups `W`, `U` and `V` in [`GruNetwork::params`]
    /// (the biases are the rest), for the L2 penalty.
    pub fn weight_ranges(&self) -> [std::ops::Range<usize>; 2] {
        let (n, h) = (self.sizes[0], self.sizes[1]);
        let g = 3 * h;
        let v = (n + h + 1) * g;
        [0..(n + h) * g, v..v + h * self.sizes[2]]
    }

    /// Sum of the squared weights (biases excluded), the L2 penalty's base.
    pub fn weight_square_sum(&self) -> f64 {
        self.weight_ranges()
            .into_iter()
            .flat_map(|r| self.params[r].iter())
            .map(|&w| w as f64 * w as f64)
            .sum()
    }

    /// Offsets of `W`, `U`, `b`, `V`, `c`.
    fn offsets(&self) -> [usize; 5] {
        let (n, h) = (self.sizes[0], self.sizes[1]);
        let g = 3 * h;
        let u = n * g;
        let b = u + h * g;
        let v = b + g;
        let c = v + h * self.sizes[2];
        [0, u, b, v, c]
    }

    /// One step for acting: the outputs of `input` into `q` (`outputs()` values) with the state
    /// `h` (`units()` values), which becomes the new state. Bit-identical to the
    /// same step of [`GruNetwork::forward_seq`].
    pub fn step(&self, input: &[f32], h: &mut [f32], q: &mut [f32], ws: &mut GruWorkspace) {
        let out = self.forward_seq(input, 1, 1, Some(h), &[], ws);
        q.copy_from_slice(out);
        h.copy_from_slice(ws.state(1, 1, self.units()));
    }

    /// Forward pass over `batch` sequences of `steps` steps, inputs time-major
    /// (`steps x batch x input_len()`: step `t` of sequence `b` at row
    /// `t * batch + b`). The state starts at `h0` (`batch x units()`) or zero;
    /// where `reset[t * batch + b]` is true (an empty `reset` means never), the
    /// state entering step `t` of sequence `b` is zero instead (an episode starts
    /// there). Returns the outputs, time-major (`steps x batch x outputs()`); what
    /// [`GruNetwork::backward_seq`] needs stays in `ws`.
    pub fn forward_seq<'w>(
        &self,
        input: &[f32],
        steps: usize,
        batch: usize,
        h0: Option<&[f32]>,
        reset: &[bool],
        ws: &'w mut GruWorkspace,
    ) -> &'w [f32] {
        kernels::with_simd!(|simd| self.forward_seq_body(simd, input, steps, batch, h0, reset, ws));
        &ws.q[..steps * batch * self.sizes[2]]
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn forward_seq_body<S: Simd>(
        &self,
        simd: S,
        input: &[f32],
        steps: usize,
        batch: usize,
        h0: Option<&[f32]>,
        reset: &[bool],
        ws: &mut GruWorkspace,
    ) {
        let (n, hu, no) = (self.sizes[0], self.sizes[1], self.sizes[2]);
        let g = 3 * hu;
        assert_eq!(input.len(), steps * batch * n);
        assert!(reset.is_empty() || reset.len() == steps * batch);
        ws.fit(steps, batch, hu, no);
        let bh = batch * hu;
        match h0 {
            Some(h0) => ws.h[..bh].copy_from_slice(&h0[..bh]),
            None => ws.h[..bh].fill(0.0),
        }
        let [ow, ou, ob, ov, oc] = self.offsets();
        let p = &self.params;
        let (w, u, bias, v, c) = (
            &p[ow..ou],
            &p[ou..ob],
            &p[ob..ov],
            &p[ov..oc],
            &p[oc..oc + no],
        );
        ws.pre.resize(batch * g, 0.0);
        for t in 0..steps {
            let rows = t * batch..(t + 1) * batch;
            // the state entering the step, and the input part of every gate
            for s in 0..batch {
                let row = t * batch + s;
                let x = &input[row * n..(row + 1) * n];
                let cell = row * hu..(row + 1) * hu;
                let hp = &mut ws.hp[cell.clone()];
                if !reset.is_empty() && reset[row] {
                    hp.fill(0.0);
                } else {
                    hp.copy_from_slice(&ws.h[cell.clone()]);
                }
                let pre = &mut ws.pre[s * g..(s + 1) * g];
                pre.copy_from_slice(bias);
                nonzero(x, &mut ws.terms);
                accumulate_in(simd, pre, Start::Current, ws.terms.iter().copied(), w, g);
            }
            // h Uz, h Ur: every term, several samples per pass over U
            let hps = &ws.hp[rows.start * hu..rows.end * hu];
            dense_rows_in(simd, &mut ws.pre, g, 0, 2 * hu, hps, hu, u, g);
            for s in 0..batch {
                let cell = (t * batch + s) * hu..(t * batch + s + 1) * hu;
                let pre = &ws.pre[s * g..(s + 1) * g];
                let (z, r, rh, hp) = (
                    &mut ws.z[cell.clone()],
                    &mut ws.r[cell.clone()],
                    &mut ws.rh[cell.clone()],
                    &ws.hp[cell.clone()],
                );
                for k in 0..hu {
                    z[k] = sigmoid(pre[k]);
                    r[k] = sigmoid(pre[hu + k]);
                    rh[k] = r[k] * hp[k];
                }
            }
            // (r * h) Un
            let rhs = &ws.rh[rows.start * hu..rows.end * hu];
            dense_rows_in(simd, &mut ws.pre, g, 2 * hu, hu, rhs, hu, &u[2 * hu..], g);
            for s in 0..batch {
                let row = t * batch + s;
                let cell = row * hu..(row + 1) * hu;
                let pre = &ws.pre[s * g..(s + 1) * g];
                let nn = &mut ws.n[cell.clone()];
                let (z, hp) = (&ws.z[cell.clone()], &ws.hp[cell.clone()]);
                let next = (row + batch) * hu;
                let hn = &mut ws.h[next..next + hu];
                for k in 0..hu {
                    nn[k] = tanh(pre[2 * hu + k]);
                    hn[k] = (1.0 - z[k]) * nn[k] + z[k] * hp[k];
                }
                let q = &mut ws.q[row * no..(row + 1) * no];
                q.copy_from_slice(c);
                accumulate_in(
                    simd,
                    q,
                    Start::Current,
                    hn.iter().copied().enumerate(),
                    v,
                    no,
                );
            }
        }
    }

    /// Backpropagation through time after [`GruNetwork::forward_seq`] of the same
    /// `input`, `steps`, `batch` and `reset`: given `d_q` (`steps x batch x
    /// outputs()`, the loss gradient with respect to every output), writes the gradient with
    /// respect to every parameter into `grads` (layout of
    /// [`GruNetwork::params`]). Steps before `first` are constants: gradients run
    /// back to step `first` and not into the state entering it (a burn-in).
    #[allow(clippy::too_many_arguments)]
    pub fn backward_seq(
        &self,
        input: &[f32],
        steps: usize,
        batch: usize,
        reset: &[bool],
        first: usize,
        d_q: &[f32],
        ws: &mut GruWorkspace,
        grads: &mut [f32],
    ) {
        kernels::with_simd!(
            |simd| self.backward_seq_body(simd, input, steps, batch, reset, first, d_q, ws, grads)
        )
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn backward_seq_body<S: Simd>(
        &self,
        simd: S,
        input: &[f32],
        steps: usize,
        batch: usize,
        reset: &[bool],
        first: usize,
        d_q: &[f32],
        ws: &mut GruWorkspace,
        grads: &mut [f32],
    ) {
        let (n, hu, no) = (self.sizes[0], self.sizes[1], self.sizes[2]);
        let g = 3 * hu;
        assert_eq!(grads.len(), self.params.len());
        assert_eq!(d_q.len(), steps * batch * no);
        assert_eq!(input.len(), steps * batch * n);
        assert!(reset.is_empty() || reset.len() == steps * batch);
        let [_, ou, ob, ov, oc] = self.offsets();
        grads.fill(0.0);
        // transposes: UT (G x H), VT (4 x H)
        let p = &self.params;
        let (u, v) = (&p[ou..ob], &p[ov..oc]);
        ws.ut.resize(g * hu, 0.0);
        for j in 0..hu {
            for k in 0..g {
                ws.ut[k * hu + j] = u[j * g + k];
            }
        }
        ws.vt.resize(no * hu, 0.0);
        for j in 0..hu {
            for a in 0..no {
                ws.vt[a * hu + j] = v[j * no + a];
            }
        }
        ws.dvt.clear();
        ws.dvt.resize(no * hu, 0.0);
        let bh = batch * hu;
        ws.dh.clear();
        ws.dh.resize(bh, 0.0);
        ws.drh.resize(hu, 0.0);
        ws.dhp.resize(hu, 0.0);
        ws.dpre_all.resize(steps * batch * g, 0.0);
        ws.order.clear();
        let gc = &mut grads[oc..oc + no];
        for t in (first..steps).rev() {
            for s in 0..batch {
                let row = t * batch + s;
                let dq = &d_q[row * no..(row + 1) * no];
                let dh = &mut ws.dh[s * hu..(s + 1) * hu];
                if dq.iter().all(|&d| d == 0.0) && dh.iter().all(|&d| d == 0.0) {
                    continue;
                }
                ws.order.push(row);
                let hn = &ws.h[(row + batch) * hu..(row + batch + 1) * hu];
                nonzero(dq, &mut ws.terms);
                accumulate_in(
                    simd,
                    dh,
                    Start::Current,
                    ws.terms.iter().copied(),
                    &ws.vt,
                    hu,
                );
                for &(a, d) in &ws.terms {
                    axpy_in(simd, &mut ws.dvt[a * hu..(a + 1) * hu], d, hn);
                    gc[a] += d;
                }
                let cell = row * hu..(row + 1) * hu;
                let (hp, z, r, nn) = (
                    &ws.hp[cell.clone()],
                    &ws.z[cell.clone()],
                    &ws.r[cell.clone()],
                    &ws.n[cell.clone()],
                );
                let dpre = &mut ws.dpre_all[row * g..(row + 1) * g];
                // dh into the candidate and the update gate; dh_prev direct part
                let dhp = &mut ws.dhp;
                for k in 0..hu {
                    let d = dh[k];
                    dpre[2 * hu + k] = d * (1.0 - z[k]) * (1.0 - nn[k] * nn[k]);
                    dpre[k] = d * (hp[k] - nn[k]) * (z[k] * (1.0 - z[k]));
                    dhp[k] = d * z[k];
                }
                // through (r * h) Un
                let drh = &mut ws.drh;
                drh.fill(0.0);
                nonzero(&dpre[2 * hu..], &mut ws.terms);
                accumulate_in(
                    simd,
                    drh,
                    Start::Current,
                    ws.terms.iter().copied(),
                    &ws.ut[2 * hu * hu..],
                    hu,
                );
                for k in 0..hu {
                    dpre[hu + k] = drh[k] * hp[k] * (r[k] * (1.0 - r[k]));
                    dhp[k] += drh[k] * r[k];
                }
                // through h Uz and h Ur
                nonzero(&dpre[..2 * hu], &mut ws.terms);
                accumulate_in(
                    simd,
                    dhp,
                    Start::Current,
                    ws.terms.iter().copied(),
                    &ws.ut,
                    hu,
                );
                // the gradient for the state entering this step
                if t == first || (!reset.is_empty() && reset[row]) {
                    dh.fill(0.0);
                } else {
                    dh.copy_from_slice(dhp);
                }
            }
        }
        // parameter gradients: every row a sum over the steps (last first) and
        // samples (in order) that ran, skipping zero factors
        let (gw, rest) = grads.split_at_mut(ou);
        let (gu, rest) = rest.split_at_mut(ob - ou);
        let gb = &mut rest[..ov - ob];
        let (order, dp) = (&ws.order, &ws.dpre_all);
        for (i, gwi) in gw.chunks_exact_mut(g).enumerate() {
            let terms = order.iter().filter_map(|&row| {
                let c = input[row * n + i];
                (c != 0.0).then_some((row, c))
            });
            accumulate_in(simd, gwi, Start::Current, terms, dp, g);
        }
        accumulate_in(
            simd,
            gb,
            Start::Current,
            order.iter().map(|&row| (row, 1.0)),
            dp,
            g,
        );
        for (j, guj) in gu.chunks_exact_mut(g).enumerate() {
            let (zr, cand) = guj.split_at_mut(2 * hu);
            let terms = order.iter().filter_map(|&row| {
                let c = ws.hp[row * hu + j];
                (c != 0.0).then_some((row, c))
            });
            accumulate_in(simd, zr, Start::Current, terms, dp, g);
            let terms = order.iter().filter_map(|&row| {
                let c = ws.rh[row * hu + j];
                (c != 0.0).then_some((row, c))
            });
            accumulate_in(simd, cand, Start::Current, terms, &dp[2 * hu..], g);
        }
        let gv = &mut grads[ov..oc];
        for j in 0..hu {
            for a in 0..no {
                gv[j * no + a] = ws.dvt[a * hu + j];
            }
        }
    }
}

/// Buffers of [`GruNetwork::forward_seq`] and [`GruNetwork::backward_seq`], reused
/// across calls so that they do not allocate.
#[derive(Clone, Debug, Default)]
pub struct GruWorkspace {
    /// States: `(steps + 1) x batch x units`, `h[0]` the initial one.
    h: Vec<f32>,
    /// `h_prev`: the state entering each step (zero after a reset),
    /// `steps x batch x units`.
    hp: Vec<f32>,
    /// The update gate `z` of each step, `steps x batch x units`.
    z: Vec<f32>,
    /// The reset gate `r` of each step, `steps x batch x units`.
    r: Vec<f32>,
    /// The candidate state `n` of each step, `steps x batch x units`.
    n: Vec<f32>,
    /// `r * h_prev` of each step, `steps x batch x units`.
    rh: Vec<f32>,
    /// The head's outputs of each step, `steps x batch x outputs`.
    q: Vec<f32>,
    /// The gates' pre-activations of one step, `batch x 3 units` (z, r, n).
    pre: Vec<f32>,
    /// The recurrent weights `U` transposed, `3 units x units`.
    ut: Vec<f32>,
    /// The head's weights `V` transposed, `outputs x units`.
    vt: Vec<f32>,
    /// The gradient of `V`, transposed like [`GruWorkspace::vt`].
    dvt: Vec<f32>,
    /// The loss gradient at each sample's current state, `batch x units`.
    dh: Vec<f32>,
    /// The gradient at `h_prev` of the step at hand, `units`.
    dhp: Vec<f32>,
    /// The gradient at `r * h_prev` of the step at hand, `units`.
    drh: Vec<f32>,
    /// The pre-activation gradients of every step, `steps x batch x 3 units`.
    dpre_all: Vec<f32>,
    /// Rows in the order their gradients are accumulated.
    order: Vec<usize>,
    /// A vector's non-zero terms `(index, value)` (see `nonzero`).
    terms: Vec<(usize, f32)>,
}

impl GruWorkspace {
    /// An empty workspace (buffers grow on first use).
    pub fn new() -> GruWorkspace {
        GruWorkspace::default()
    }

    fn fit(&mut self, steps: usize, batch: usize, units: usize, outputs: usize) {
        let cells = steps * batch * units;
        for v in [
            &mut self.hp,
            &mut self.z,
            &mut self.r,
            &mut self.n,
            &mut self.rh,
        ] {
            if v.len() < cells {
                v.resize(cells, 0.0);
            }
        }
        if self.h.len() < cells + batch * units {
            self.h.resize(cells + batch * units, 0.0);
        }
        if self.q.len() < steps * batch * outputs {
            self.q.resize(steps * batch * outputs, 0.0);
        }
    }

    /// The states after step `t - 1` of the last forward pass (`t` = 0: the
    /// initial state), `batch x units` values.
    pub fn state(&self, t: usize, batch: usize, units: usize) -> &[f32] {
        &self.h[t * batch * units..(t + 1) * batch * units]
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// f64 reference forward pass: Q-values time-major.
    pub(crate) fn forward_f64(
        net: &GruNetwork,
        p: &[f64],
        x: &[f32],
        steps: usize,
        batch: usize,
        reset: &[bool],
    ) -> Vec<f64> {
        let (n, hu) = (net.input_len(), net.units());
        let g = 3 * hu;
        let [_, ou, ob, ov, oc] = net.offsets();
        let sig = |v: f64| 1.0 / (1.0 + (-v).exp());
        let mut h = vec![vec![0.0f64; hu]; batch];
        let mut out = Vec::new();
        for t in 0..steps {
            for (s, hs) in h.iter_mut().enumerate() {
                let row = t * batch + s;
                if reset[row] {
                    hs.fill(0.0);
                }
                let x = &x[row * n..(row + 1) * n];
                let mut pre: Vec<f64> = p[ob..ov].to_vec();
                for i in 0..n {
                    for k in 0..g {
                        pre[k] += x[i] as f64 * p[i * g + k];
                    }
                }
                for j in 0..hu {
                    for k in 0..2 * hu {
                        pre[k] += hs[j] * p[ou + j * g + k];
                    }
                }
                let z: Vec<f64> = (0..hu).map(|k| sig(pre[k])).collect();
                let r: Vec<f64> = (0..hu).map(|k| sig(pre[hu + k])).collect();
                for j in 0..hu {
                    for k in 0..hu {
                        pre[2 * hu + k] += r[j] * hs[j] * p[ou + j * g + 2 * hu + k];
                    }
                }
                for k in 0..hu {
                    let nk = pre[2 * hu + k].tanh();
                    hs[k] = (1.0 - z[k]) * nk + z[k] * hs[k];
                }
                let no = net.outputs();
                for a in 0..no {
                    let mut q = p[oc + a];
                    for j in 0..hu {
                        q += hs[j] * p[ov + j * no + a];
                    }
                    out.push(q);
                }
            }
        }
        out
    }

    fn random_input(rng: &mut ChaCha8Rng, len: usize) -> Vec<f32> {
        (0..len)
            .map(|i| {
                if i % 3 == 0 {
                    0.0
                } else {
                    rng.random::<f32>() * 2.0 - 1.0
                }
            })
            .collect()
    }

    fn perturbed(inputs: usize, units: usize, seed: u64) -> (GruNetwork, ChaCha8Rng) {
        perturbed_with(inputs, units, NA, seed)
    }

    fn perturbed_with(
        inputs: usize,
        units: usize,
        outputs: usize,
        seed: u64,
    ) -> (GruNetwork, ChaCha8Rng) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut net = GruNetwork::with_outputs(inputs, units, outputs, &mut rng);
        // non-zero biases so that every parameter matters
        for v in net.params_mut().iter_mut() {
            *v += 0.1 * (rng.random::<f32>() - 0.5);
        }
        (net, rng)
    }

    #[test]
    fn exp_sigmoid_and_tanh_are_accurate() {
        let mut x = -90.0f32;
        while x < 90.0 {
            let want = (x.clamp(-87.0, 87.0) as f64).exp();
            let got = exp(x) as f64;
            assert!(
                (got - want).abs() <= 4e-7 * want,
                "exp({x}) = {got}, want {want}"
            );
            let t = tanh(x) as f64 - (x as f64).tanh();
            assert!(t.abs() < 3e-7, "tanh({x}) off by {t}");
            let sg = sigmoid(x) as f64 - 1.0 / (1.0 + (-(x as f64)).exp());
            assert!(sg.abs() < 2e-7, "sigmoid({x}) off by {sg}");
            assert!(sigmoid(x) >= f32::MIN_POSITIVE);
            x += 0.0137;
        }
        assert!(exp(f32::NAN).is_nan() && sigmoid(f32::NAN).is_nan() && tanh(f32::NAN).is_nan());
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(tanh(0.0), 0.0);
    }

    #[test]
    fn init_is_glorot_with_zero_biases() {
        let net = GruNetwork::new(65, 64, &mut ChaCha8Rng::seed_from_u64(3));
        assert_eq!(net.params().len(), (65 + 64 + 1) * 192 + 64 * 4 + 4);
        assert_eq!(net.params().len(), gru_param_count(65, 64, 4));
        let [_, ou, ob, ov, oc] = net.offsets();
        let lw = (6.0f32 / (65.0 + 192.0)).sqrt();
        assert!(net.params()[..ou].iter().all(|w| w.abs() <= lw));
        assert!(net.params()[..ou].iter().any(|w| w.abs() > 0.9 * lw));
        assert!(net.params()[ob..ov].iter().all(|&b| b == 0.0));
        assert!(net.params()[oc..].iter().all(|&b| b == 0.0));
        assert_eq!(
            net,
            GruNetwork::new(65, 64, &mut ChaCha8Rng::seed_from_u64(3))
        );
        let [w, v] = net.weight_ranges();
        assert_eq!((w, v), (0..ob, ov..oc));
    }

    #[test]
    fn forward_matches_an_f64_reference() {
        let (net, mut rng) = perturbed(9, 6, 1);
        let (steps, batch) = (5, 3);
        let x = random_input(&mut rng, steps * batch * 9);
        let mut reset = vec![false; steps * batch];
        reset[2 * batch + 1] = true;
        let mut ws = GruWorkspace::new();
        let q = net
            .forward_seq(&x, steps, batch, None, &reset, &mut ws)
            .to_vec();
        let p: Vec<f64> = net.params().iter().map(|&v| v as f64).collect();
        let r = forward_f64(&net, &p, &x, steps, batch, &reset);
        for (a, b) in q.iter().zip(&r) {
            assert!((*a as f64 - b).abs() < 1e-5, "{a} vs {b}");
        }
    }

    /// Finite differences (f64 reference, central, h = 1e-6) of
    /// `L = sum_t,b,a G[t][b][a] Q[t][b][a]` against `backward_seq` for every
    /// parameter of every group (W, U, b, V, c), over 6 steps with a reset in
    /// the middle of one sequence, for the Q head (4 outputs) and the
    /// actor-critic head (4 logits and a value).
    #[test]
    fn bptt_matches_finite_differences_for_every_parameter() {
        for no in [NA, NA + 1] {
            bptt_matches_finite_differences(no);
        }
    }

    fn bptt_matches_finite_differences(no: usize) {
        let (net, mut rng) = perturbed_with(5, 4, no, 2);
        let (steps, batch) = (6, 2);
        let x = random_input(&mut rng, steps * batch * 5);
        let mut reset = vec![false; steps * batch];
        reset[3 * batch] = true;
        let gq: Vec<f32> = (0..steps * batch * no)
            .map(|_| rng.random::<f32>() - 0.5)
            .collect();
        let mut ws = GruWorkspace::new();
        net.forward_seq(&x, steps, batch, None, &reset, &mut ws);
        let mut grads = vec![0.0; net.params().len()];
        net.backward_seq(&x, steps, batch, &reset, 0, &gq, &mut ws, &mut grads);
        let p: Vec<f64> = net.params().iter().map(|&v| v as f64).collect();
        let loss = |p: &[f64]| -> f64 {
            forward_f64(&net, p, &x, steps, batch, &reset)
                .iter()
                .zip(&gq)
                .map(|(q, &g)| q * g as f64)
                .sum()
        };
        let h = 1e-6;
        let [_, ou, ob, ov, oc] = net.offsets();
        let mut checked = [0usize; 5];
        for i in 0..p.len() {
            let mut pp = p.clone();
            pp[i] += h;
            let up = loss(&pp);
            pp[i] -= 2.0 * h;
            let down = loss(&pp);
            let numeric = (up - down) / (2.0 * h);
            let err = (numeric - grads[i] as f64).abs() / (1e-3 + numeric.abs());
            assert!(
                err < 1e-3,
                "param {i}: numeric {numeric}, bptt {}",
                grads[i]
            );
            checked[[ou, ob, ov, oc, usize::MAX]
                .iter()
                .position(|&o| i < o)
                .unwrap()] += 1;
        }
        assert_eq!(checked, [5 * 12, 4 * 12, 12, 4 * no, no]);
    }

    #[test]
    fn a_burn_in_is_a_constant_start_state() {
        // gradients from step `first` on equal those of a run that starts at step
        // `first` from the state the burn-in reached, bit for bit
        let (net, mut rng) = perturbed(7, 5, 3);
        let (steps, batch, first) = (7, 3, 3);
        let x = random_input(&mut rng, steps * batch * 7);
        let mut gq: Vec<f32> = (0..steps * batch * NA)
            .map(|_| rng.random::<f32>() - 0.5)
            .collect();
        gq[..first * batch * NA].fill(0.0);
        let mut ws = GruWorkspace::new();
        net.forward_seq(&x, steps, batch, None, &[], &mut ws);
        let h_first = ws.state(first, batch, 5).to_vec();
        let mut g1 = vec![0.0; net.params().len()];
        net.backward_seq(&x, steps, batch, &[], first, &gq, &mut ws, &mut g1);
        let tail = &x[first * batch * 7..];
        let mut ws2 = GruWorkspace::new();
        net.forward_seq(tail, steps - first, batch, Some(&h_first), &[], &mut ws2);
        let mut g2 = vec![0.0; net.params().len()];
        let gq2 = &gq[first * batch * NA..];
        net.backward_seq(tail, steps - first, batch, &[], 0, gq2, &mut ws2, &mut g2);
        assert_eq!(
            g1.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            g2.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        assert!(g1.iter().any(|&v| v != 0.0));
    }

    #[test]
    fn one_step_forward_equals_the_batched_sequence_forward_bit_for_bit() {
        let (net, mut rng) = perturbed(65, 64, 4);
        let (steps, batch) = (9, 4);
        let x = random_input(&mut rng, steps * batch * 65);
        let mut reset = vec![false; steps * batch];
        reset[5 * batch + 2] = true;
        let mut ws = GruWorkspace::new();
        let all = net
            .forward_seq(&x, steps, batch, None, &reset, &mut ws)
            .to_vec();
        let mut one = GruWorkspace::new();
        for s in 0..batch {
            let mut h = vec![0.0f32; 64];
            for t in 0..steps {
                let row = t * batch + s;
                if reset[row] {
                    h.fill(0.0);
                }
                let mut q = [0.0f32; 4];
                net.step(&x[row * 65..(row + 1) * 65], &mut h, &mut q, &mut one);
                assert_eq!(
                    q.map(f32::to_bits),
                    <[f32; 4]>::try_from(&all[row * 4..row * 4 + 4])
                        .unwrap()
                        .map(f32::to_bits),
                    "step {t} sequence {s}"
                );
            }
        }
    }
}
