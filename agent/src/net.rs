//! [`QNetwork`]: the multilayer perceptron of II-A with hand-written f32 kernels,
//! optionally behind a convolutional [`FrontEnd`] (V-D (1)).
//!
//! Layers are fully connected; hidden layers use ReLU, the 4 outputs (one Q-value
//! per action, in [`worldgen::task::Action`] order) are linear, so one forward pass
//! values all actions.
//!
//! # Convolutional front-end
//! With `network.conv` set ([`crate::NetworkConfig::conv`]), the first
//! `view * view` inputs (the view, row-major, y down) go through conv layers
//! first: each of `filters` square `kernel x kernel` kernels over all input
//! channels, stride 1, "valid" padding (a layer's output side is its input side
//! minus `kernel - 1`), ReLU. The last layer's output, flattened position-major
//! with channels last (`(y * side + x) * filters + f`), is followed by the
//! remaining inputs (the history features) to form the MLP's input; the `conv`
//! preset's one layer of 8 filters 3x3 turns the 7x7 view into 5x5x8 = 200
//! features, so the MLP is 216-64-4 ([`QNetwork::sizes`] are the MLP's sizes,
//! [`QNetwork::input_len`] the network's). Each conv output position starts
//! from the biases and adds every input under the kernel times its kernel row
//! in a fixed order (kernel row, column, input channel), vectorised across
//! filters (all terms: a kernel is small, and skipping its zeros would cost a
//! hard-to-predict branch per term); the backward pass sums over samples and
//! positions in ascending order, skipping positions whose output gradient is
//! all zero. Without a front-end the network is exactly the plain MLP (same
//! parameters, same results bit for bit, same code path).
//!
//! # Kernels and bit-identical results
//! Every product is a sequence of fused multiply-adds through
//! [`crate::kernels`], whose module doc states the ordering rule: each output
//! is one chain over its terms in a fixed order (a layer's inputs ascending, or
//! the samples of a batch in order), vectorised across outputs only. So the
//! results are the same bits on every [`crate::kernels::KernelPath`] and
//! machine. Terms with an exactly zero factor are skipped (most of a view is
//! background, most of a one-hot row is zero, and the output gradient of a
//! sample is zero but for the action taken); which terms are skipped depends
//! only on the data and the layer's width. Wide layers (at least [`WIDE`]
//! outputs) run two samples at a time over their non-zero inputs, read from
//! bit sets; narrow ones (the Q-value layer) over all their inputs, 32 samples
//! at a time on AVX-512 (16 on AVX2).

//! # Parameters
//! All parameters live in one flat `Vec<f32>`: first the front-end's conv layers
//! (if any), input side first, each its kernels (`k * k * in_channels` rows of
//! `filters` values; row `(dy * k + dx) * in_channels + c` holds the weights of
//! kernel offset `(dy, dx)` and input channel `c` for every filter), then its
//! `filters` biases; then, for each MLP layer, its weight matrix (`inputs x
//! outputs`, input-major: row `i` holds the weights from input `i`), then its
//! biases. Initialisation is Glorot (Xavier) uniform, `U(-l, l)` with
//! `l = sqrt(6 / (fan_in + fan_out))` (for a conv layer `fan_in = k * k *
//! in_channels`, `fan_out = k * k * filters`), drawn layer by layer in that order
//! from the given rng, conv layers before the MLP, and zero biases: the Keras
//! defaults the report's code most likely used. The L2 penalty covers every
//! weight, conv kernels included, and no bias ([`QNetwork::weight_ranges`]).

pub use crate::kernels::WIDE;
use crate::kernels::{
    self, accumulate_in, accumulate_pair_counted_in, axpy_in, dot, narrow_in, relu, relu_mask,
    transpose, ByColumn, Counted, NonZeros, Simd, Start,
};
use crate::Error;
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// One convolutional layer of a network's `conv` list: `filters` square kernels
/// over all input channels, stride 1, valid padding, ReLU.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ConvLayer {
    /// Number of filters, i.e. output channels (at least 1).
    pub filters: usize,
    /// Side of each square kernel, in pixels of the layer's input (at least 1, at
    /// most the side of the input: the view's for the first layer).
    pub kernel: usize,
}

impl ConvLayer {
    /// The default front-end layer of the `conv` preset: 8 filters of 3x3 pixels
    /// (a 7x7 view gives 5x5x8 = 200 features).
    pub const DEFAULT: ConvLayer = ConvLayer {
        filters: 8,
        kernel: 3,
    };
}

/// A fully connected ReLU network with flat parameters, optionally behind a
/// convolutional [`FrontEnd`] over the view.
#[derive(Clone, Debug, PartialEq)]
pub struct QNetwork {
    front: FrontEnd,
    sizes: Vec<usize>,
    params: crate::kernels::Floats,
}

/// The optional convolutional front-end of a [`QNetwork`]: conv layers (stride 1,
/// "valid" padding, ReLU) over the first `view * view` inputs (the view,
/// row-major, y down), whose flattened output replaces the view in the MLP's
/// input. Activations are stored position-major, channels last: value
/// `(y * side + x) * channels + c`. The empty front-end (no layers) is none at all.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct FrontEnd {
    pub(crate) view: usize,
    pub(crate) layers: Vec<ConvLayer>,
}

/// One conv layer's shape within a front-end.
#[derive(Clone, Copy, Debug)]
struct Geom {
    /// Side of the input, in pixels.
    side_in: usize,
    /// Input channels.
    c_in: usize,
    /// Kernel side.
    k: usize,
    /// Filters (output channels).
    f: usize,
    /// Side of the output: `side_in - k + 1`.
    side_out: usize,
    /// Offset of the layer's weights in the flat parameters.
    off: usize,
}

impl Geom {
    fn in_len(&self) -> usize {
        self.side_in * self.side_in * self.c_in
    }
    fn out_len(&self) -> usize {
        self.side_out * self.side_out * self.f
    }
    fn weights(&self) -> usize {
        self.k * self.k * self.c_in * self.f
    }
}

impl FrontEnd {
    /// No front-end: the network is a plain MLP over all its inputs.
    pub fn none() -> FrontEnd {
        FrontEnd::default()
    }

    /// Checks that `layers` fit a `view x view` input: every filter count and
    /// kernel at least 1, every kernel at most its input's side.
    pub fn check(view: usize, layers: &[ConvLayer]) -> Result<(), String> {
        let mut side = view;
        for (i, c) in layers.iter().enumerate() {
            if c.filters == 0 {
                return Err(format!("layer {i}: filters must be at least 1"));
            }
            if c.kernel == 0 || c.kernel > side {
                return Err(format!(
                    "layer {i}: kernel {} must be in 1..={side} (its input is {side}x{side})",
                    c.kernel
                ));
            }
            side = side - c.kernel + 1;
        }
        Ok(())
    }

    /// The front-end of `layers` over a `view x view` input (see
    /// [`FrontEnd::check`]); empty `layers` give [`FrontEnd::none`].
    pub fn new(view: usize, layers: &[ConvLayer]) -> Result<FrontEnd, Error> {
        FrontEnd::check(view, layers).map_err(|m| Error::Config(format!("network.conv: {m}")))?;
        if layers.is_empty() {
            return Ok(FrontEnd::none());
        }
        Ok(FrontEnd {
            view,
            layers: layers.to_vec(),
        })
    }

    /// True without conv layers.
    pub fn is_empty(&self) -> bool {
        self.layers.is_empty()
    }

    /// Side of the view it reads, in pixels (0 when empty).
    pub fn view(&self) -> usize {
        self.view
    }

    /// The conv layers, input side first.
    pub fn layers(&self) -> &[ConvLayer] {
        &self.layers
    }

    /// Network inputs it reads: `view * view` (0 when empty).
    pub fn input_len(&self) -> usize {
        if self.is_empty() {
            0
        } else {
            self.view * self.view
        }
    }

    /// Features it gives the MLP: `side * side * filters` of its last layer (0
    /// when empty).
    pub fn features(&self) -> usize {
        self.geometry().last().map_or(0, |g| g.out_len())
    }

    /// Number of its parameters (weights and biases of every conv layer).
    pub fn param_count(&self) -> usize {
        self.geometry().map(|g| g.weights() + g.f).sum()
    }

    fn geometry(&self) -> impl Iterator<Item = Geom> + '_ {
        let (mut side, mut c_in, mut off) = (self.view, 1, 0);
        self.layers.iter().map(move |c| {
            let g = Geom {
                side_in: side,
                c_in,
                k: c.kernel,
                f: c.filters,
                side_out: side - c.kernel + 1,
                off,
            };
            side = g.side_out;
            c_in = g.f;
            off += g.weights() + g.f;
            g
        })
    }
}

/// Number of parameters of an MLP with layer sizes `sizes` (a front-end adds
/// [`FrontEnd::param_count`]).
pub fn param_count(sizes: &[usize]) -> usize {
    sizes.windows(2).map(|p| p[0] * p[1] + p[1]).sum()
}

impl QNetwork {
    /// A network with layer sizes `sizes` (inputs, hidden..., outputs), Glorot
    /// uniform weights from `rng` and zero biases. Panics on fewer than two sizes
    /// or a zero size.
    pub fn new<R: Rng + ?Sized>(sizes: &[usize], rng: &mut R) -> QNetwork {
        QNetwork::with_front_end(&FrontEnd::none(), sizes, rng)
    }

    /// A network with the conv front-end `front` and MLP layer sizes `sizes`
    /// (MLP inputs, hidden..., outputs; the MLP inputs are the front-end's
    /// features, then the inputs after the view). Glorot uniform weights are drawn
    /// from `rng` for the conv layers first (`fan_in = k * k * in_channels`,
    /// `fan_out = k * k * filters`), then for the MLP; all biases are zero. With an
    /// empty front-end this is [`QNetwork::new`], bit for bit. Panics on fewer
    /// than two sizes, a zero size or MLP inputs fewer than the front-end's
    /// features.
    pub fn with_front_end<R: Rng + ?Sized>(
        front: &FrontEnd,
        sizes: &[usize],
        rng: &mut R,
    ) -> QNetwork {
        assert!(
            sizes.len() >= 2 && !sizes.contains(&0) && sizes[0] >= front.features(),
            "bad sizes {sizes:?}"
        );
        let mut params = Vec::with_capacity(front.param_count() + param_count(sizes));
        for g in front.geometry() {
            let (fan_in, fan_out) = (g.k * g.k * g.c_in, g.k * g.k * g.f);
            let limit = (6.0 / (fan_in + fan_out) as f64).sqrt() as f32;
            for _ in 0..g.weights() {
                params.push((rng.random::<f32>() * 2.0 - 1.0) * limit);
            }
            params.extend(std::iter::repeat_n(0.0, g.f));
        }
        for p in sizes.windows(2) {
            let (fan_in, fan_out) = (p[0], p[1]);
            let limit = (6.0 / (fan_in + fan_out) as f64).sqrt() as f32;
            for _ in 0..fan_in * fan_out {
                params.push((rng.random::<f32>() * 2.0 - 1.0) * limit);
            }
            params.extend(std::iter::repeat_n(0.0, fan_out));
        }
        QNetwork {
            front: front.clone(),
            sizes: sizes.to_vec(),
            params: params.into(),
        }
    }

    /// A network from layer sizes and flat parameters (layout in the module doc).
    pub fn from_parts(sizes: Vec<usize>, params: Vec<f32>) -> Result<QNetwork, Error> {
        QNetwork::from_parts_with_front_end(FrontEnd::none(), sizes, params)
    }

    /// A network from its front-end, MLP layer sizes and flat parameters (layout
    /// in the module doc).
    pub fn from_parts_with_front_end(
        front: FrontEnd,
        sizes: Vec<usize>,
        params: Vec<f32>,
    ) -> Result<QNetwork, Error> {
        if sizes.len() < 2
            || sizes.contains(&0)
            || sizes[0] < front.features()
            || front.param_count() + param_count(&sizes) != params.len()
        {
            return Err(Error::ShapeMismatch {
                expected: sizes.clone(),
                found: vec![params.len()],
            });
        }
        Ok(QNetwork {
            front,
            sizes,
            params: params.into(),
        })
    }

    /// The MLP's layer sizes: its inputs (the network inputs without a
    /// front-end; else the front-end's features, then the inputs after the view),
    /// hidden widths, outputs.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// The convolutional front-end ([`FrontEnd::none`] for a plain MLP).
    pub fn front_end(&self) -> &FrontEnd {
        &self.front
    }

    /// Number of inputs: the view the front-end reads (if any), then the inputs
    /// passed straight to the MLP.
    pub fn input_len(&self) -> usize {
        self.sizes[0] - self.front.features() + self.front.input_len()
    }

    /// Number of outputs.
    pub fn output_len(&self) -> usize {
        self.sizes[self.sizes.len() - 1]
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
    pub fn copy_from(&mut self, other: &QNetwork) {
        assert_eq!(self.sizes, other.sizes);
        assert_eq!(self.front, other.front);
        self.params.copy_from_slice(&other.params);
    }

    /// Number of MLP layers (weight matrices), front-end excluded.
    pub fn layers(&self) -> usize {
        self.sizes.len() - 1
    }

    /// Offset of MLP layer `l`'s weights in [`QNetwork::params`] (after the
    /// front-end's parameters); its biases follow the `sizes[l] * sizes[l + 1]`
    /// weights.
    pub fn layer_offset(&self, l: usize) -> usize {
        self.front.param_count() + param_count(&self.sizes[..=l])
    }

    /// The ranges of [`QNetwork::params`] that hold weights (biases excluded):
    /// each conv layer's kernels, then each MLP layer's matrix. The L2 penalty
    /// covers exactly these.
    pub fn weight_ranges(&self) -> Vec<Range<usize>> {
        let conv = self.front.geometry().map(|g| g.off..g.off + g.weights());
        let mlp = (0..self.layers()).map(|l| {
            let off = self.layer_offset(l);
            off..off + self.sizes[l] * self.sizes[l + 1]
        });
        conv.chain(mlp).collect()
    }

    fn layer(&self, l: usize) -> (&[f32], &[f32]) {
        let (nin, nout) = (self.sizes[l], self.sizes[l + 1]);
        let off = self.layer_offset(l);
        let (w, rest) = self.params[off..].split_at(nin * nout);
        (w, &rest[..nout])
    }

    /// Sum of the squared weights (biases excluded), the L2 penalty's base.
    pub fn weight_square_sum(&self) -> f64 {
        self.weight_ranges()
            .into_iter()
            .flat_map(|r| self.params[r].iter())
            .map(|&w| w as f64 * w as f64)
            .sum()
    }

    /// Q-values of one input (`input_len()` values) into `out` (`output_len()` values).
    /// Bit-identical to the same row of a batched [`QNetwork::forward`].
    pub fn q_values(&self, input: &[f32], ws: &mut Workspace, out: &mut [f32]) {
        let q = self.forward(input, 1, ws);
        out.copy_from_slice(q);
    }

    /// Forward pass of `batch` inputs (row-major, `batch x input_len()`). Returns
    /// the outputs (`batch x output_len()`); the layer activations stay in `ws` for
    /// [`QNetwork::backward`].
    ///
    /// A layer with at least [`WIDE`] outputs runs over each sample's non-zero
    /// inputs, `out[b] = bias + sum_i x[b][i] * W[i]`, two samples at a time; a
    /// narrower layer (the 4 Q-values) over all its inputs. Either way every
    /// output is one fused chain over `i` in ascending order, and the choice
    /// depends on the layer's width only, so a batch row equals the
    /// single-input result bit for bit.
    ///
    /// With a front-end, the conv layers run first, sample by sample: each
    /// output position starts from the biases and adds, for the kernel's rows
    /// `dy`, columns `dx` and input channels in ascending order, the input times
    /// that kernel row (vectorised across filters); their output and the
    /// inputs after the view form the MLP's input.
    pub fn forward<'w>(&self, input: &[f32], batch: usize, ws: &'w mut Workspace) -> &'w [f32] {
        assert_eq!(input.len(), batch * self.input_len());
        ws.fit(&self.sizes, batch);
        kernels::with_simd!(|simd| {
            if self.front.is_empty() {
                self.mlp_forward(simd, input, batch, ws);
            } else {
                self.front_forward(simd, input, batch, ws);
                let x = std::mem::take(&mut ws.mlp_in);
                self.mlp_forward(simd, &x[..batch * self.sizes[0]], batch, ws);
                ws.mlp_in = x;
            }
        });
        &ws.acts[self.layers() - 1][..batch * self.output_len()]
    }

    #[inline(always)]
    fn mlp_forward<S: Simd>(&self, simd: S, input: &[f32], batch: usize, ws: &mut Workspace) {
        let layers = self.layers();
        for l in 0..layers {
            let (nin, nout) = (self.sizes[l], self.sizes[l + 1]);
            let (w, b) = self.layer(l);
            let (prev, cur) = ws.acts.split_at_mut(l);
            let x = if l == 0 {
                input
            } else {
                &prev[l - 1][..batch * nin]
            };
            let out = &mut cur[0][..batch * nout];
            if nout >= WIDE {
                let nz = &mut ws.nonzero_inputs[l];
                nz.build_in(simd, x, nin, batch);
                let nz = &*nz;
                sum_rows(simd, out, nout, Start::From(b), |s| nz.terms(s, x), w);
            } else {
                narrow_in(simd, x, nin, batch, w, b, out);
            }
            if l + 1 < layers {
                relu(out);
            }
        }
    }

    /// The conv layers' weights and biases.
    fn conv_layer(&self, g: &Geom) -> (&[f32], &[f32]) {
        let (w, rest) = self.params[g.off..].split_at(g.weights());
        (w, &rest[..g.f])
    }

    /// Runs the front-end on the view part of `input` and writes the MLP's input
    /// (features, then the inputs after the view) into `ws.mlp_in`.
    #[inline(always)]
    fn front_forward<S: Simd>(&self, simd: S, input: &[f32], batch: usize, ws: &mut Workspace) {
        let (in_len, view_len) = (self.input_len(), self.front.input_len());
        let (feat, mlp_len) = (self.front.features(), self.sizes[0]);
        ws.fit_front(&self.front, batch, mlp_len);
        for (li, g) in self.front.geometry().enumerate() {
            let (w, b) = self.conv_layer(&g);
            kernel_offsets(&g, &mut ws.offs);
            let (prev, cur) = ws.conv_acts.split_at_mut(li);
            for s in 0..batch {
                let xs = if li == 0 {
                    &input[s * in_len..s * in_len + view_len]
                } else {
                    &prev[li - 1][s * g.in_len()..(s + 1) * g.in_len()]
                };
                let os = &mut cur[0][s * g.out_len()..(s + 1) * g.out_len()];
                conv_sample(simd, &g, w, b, xs, os, &ws.offs);
            }
        }
        let last = &ws.conv_acts[self.front.layers.len() - 1];
        for s in 0..batch {
            let row = &mut ws.mlp_in[s * mlp_len..(s + 1) * mlp_len];
            row[..feat].copy_from_slice(&last[s * feat..(s + 1) * feat]);
            row[feat..].copy_from_slice(&input[s * in_len + view_len..(s + 1) * in_len]);
        }
    }

    /// Backward pass after [`QNetwork::forward`] of the same `input` and `batch`:
    /// given `d_out` (`batch x output_len()`, the loss gradient with respect to the
    /// outputs), writes the loss gradient with respect to every parameter into
    /// `grads` (same layout as [`QNetwork::params`]). Every sum over the batch runs
    /// in sample order, skipping terms with a zero factor: for the first layer the
    /// zero inputs, for the others the zero output gradients.
    ///
    /// With a front-end, the gradient with respect to its features follows the
    /// MLP's first layer; each conv layer then sums its kernel gradients over
    /// samples and positions in ascending order, skipping positions whose output
    /// gradient is all zero.
    pub fn backward(
        &self,
        input: &[f32],
        batch: usize,
        d_out: &[f32],
        ws: &mut Workspace,
        grads: &mut [f32],
    ) {
        assert_eq!(grads.len(), self.params.len());
        assert_eq!(d_out.len(), batch * self.output_len());
        assert_eq!(input.len(), batch * self.input_len());
        kernels::with_simd!(|simd| {
            if self.front.is_empty() {
                self.mlp_backward(simd, input, batch, d_out, ws, grads);
            } else {
                let x = std::mem::take(&mut ws.mlp_in);
                self.mlp_backward(simd, &x[..batch * self.sizes[0]], batch, d_out, ws, grads);
                ws.mlp_in = x;
                self.front_backward(simd, input, batch, ws, grads);
            }
        })
    }

    #[inline(always)]
    fn mlp_backward<S: Simd>(
        &self,
        simd: S,
        input: &[f32],
        batch: usize,
        d_out: &[f32],
        ws: &mut Workspace,
        grads: &mut [f32],
    ) {
        let layers = self.layers();
        ws.deltas[layers - 1][..d_out.len()].copy_from_slice(d_out);
        for l in (0..layers).rev() {
            let (nin, nout) = (self.sizes[l], self.sizes[l + 1]);
            let off = self.layer_offset(l);
            let (gw, rest) = grads[off..].split_at_mut(nin * nout);
            let gb = &mut rest[..nout];
            let x = if l == 0 {
                input
            } else {
                &ws.acts[l - 1][..batch * nin]
            };
            let (lower, upper) = ws.deltas.split_at_mut(l);
            let dy = &upper[0][..batch * nout];
            // db[j] = sum_b dy[b][j]
            accumulate_in(
                simd,
                gb,
                Start::Zero,
                (0..batch).map(|s| (s, 1.0)),
                dy,
                nout,
            );
            // every row of `gw` is written below, empty sums as 0
            if l == 0 {
                // dW[i] += x[b][i] * dy[b] over the non-zero inputs of each sample
                let nz = &mut ws.nonzero_inputs[0];
                if nout < WIDE {
                    // a narrow first layer did not list them in the forward pass
                    nz.build_in(simd, x, nin, batch);
                }
                // by input: the samples where input i is non-zero, in sample order,
                // so that each row of dW is summed in registers; two rows at a
                // time, so that twice the sums are in flight; the terms are read
                // from the bit sets as they are summed (listing them first, a
                // push per entry, took longer than their fused multiply-adds:
                // `learn_profile` on a Zen 4 EPYC, 8 interleaved runs each,
                // minimum 15.3 -> 14.0 us per `best` step)
                let by_input = &mut ws.nonzero_by_input;
                by_input.build(nz, nin, batch);
                let by_input = &*by_input;
                sum_rows(
                    simd,
                    gw,
                    nout,
                    Start::Zero,
                    |i| by_input.terms(i, x, nin),
                    dy,
                );
            } else {
                let nzd = &mut ws.nonzero_deltas;
                nzd.build_in(simd, dy, nout, batch);
                // dW^T[j] = sum over the samples b where dy[b][j] is non-zero,
                // in order, of dy[b][j] * x[b]: each row summed in registers,
                // two rows at a time, from the deltas' bit sets by output
                // (an axpy into memory per sample, each hanging on the last
                // one's store, after zeroing the rows, took 2.8 times as
                // long: one instrumented `learn_profile` run, Zen 5 EPYC)
                let by_output = &mut ws.nonzero_deltas_by_output;
                by_output.build(nzd, nout, batch);
                let by_output = &*by_output;
                let gt = &mut ws.weight_grads_t;
                gt.resize(nin * nout, 0.0);
                sum_rows(
                    simd,
                    gt,
                    nin,
                    Start::Zero,
                    |j| by_output.terms(j, dy, nout),
                    x,
                );
                transpose(gt, nout, nin, gw);
                // dx[b] = sum_j dy[b][j] * W^T[j] over the non-zero dy[b][j],
                // two samples at a time, then the ReLU mask
                let (w, _) = self.layer(l);
                let wt = &mut ws.weights_t;
                wt.resize(nin * nout, 0.0);
                transpose(w, nin, nout, wt);
                let dx = &mut lower[l - 1][..batch * nin];
                let act = &ws.acts[l - 1][..batch * nin];
                let nzd = &*nzd;
                sum_rows(simd, dx, nin, Start::Zero, |s| nzd.terms(s, dy), wt);
                relu_mask(dx, act);
            }
        }
    }

    /// Backward through the front-end after [`QNetwork::mlp_backward`] (whose
    /// first layer's output gradient is still in `ws.deltas[0]`).
    #[inline(always)]
    fn front_backward<S: Simd>(
        &self,
        simd: S,
        input: &[f32],
        batch: usize,
        ws: &mut Workspace,
        grads: &mut [f32],
    ) {
        let (nin, nout) = (self.sizes[0], self.sizes[1]);
        let (in_len, view_len, feat) = (
            self.input_len(),
            self.front.input_len(),
            self.front.features(),
        );
        let nl = self.front.layers.len();
        // d features[b] = sum_j dy[b][j] * W0^T[j] over the first `feat` MLP
        // inputs, then the ReLU mask
        let dy = &ws.deltas[0][..batch * nout];
        let nzd = &mut ws.nonzero_deltas;
        nzd.build_in(simd, dy, nout, batch);
        let (w0, _) = self.layer(0);
        let wt = &mut ws.weights_t;
        wt.resize(nin * nout, 0.0);
        transpose(w0, nin, nout, wt);
        let df = &mut ws.conv_deltas[nl - 1][..batch * feat];
        let act = &ws.conv_acts[nl - 1][..batch * feat];
        for (s, (dfs, a)) in df
            .chunks_exact_mut(feat)
            .zip(act.chunks_exact(feat))
            .enumerate()
        {
            let ds = &dy[s * nout..(s + 1) * nout];
            let terms = nzd.row(s).map(|j| (j, ds[j]));
            accumulate_in(simd, dfs, Start::Zero, terms, wt, nin);
            relu_mask(dfs, a);
        }
        let geoms: Vec<Geom> = self.front.geometry().collect();
        for (li, g) in geoms.iter().enumerate().rev() {
            let (gw, rest) = grads[g.off..].split_at_mut(g.weights());
            let gb = &mut rest[..g.f];
            let (lower, upper) = ws.conv_deltas.split_at_mut(li);
            let dpre = &upper[0][..batch * g.out_len()];
            let positions = batch * g.side_out * g.side_out;
            // db[f] = sum over samples and positions of dpre
            accumulate_in(
                simd,
                gb,
                Start::Zero,
                (0..positions).map(|p| (p, 1.0)),
                dpre,
                g.f,
            );
            gw.fill(0.0);
            let (w, _) = self.conv_layer(g);
            if li > 0 {
                lower[li - 1][..batch * g.in_len()].fill(0.0);
            }
            kernel_offsets(g, &mut ws.offs);
            let offs = &ws.offs;
            for s in 0..batch {
                let xs = if li == 0 {
                    &input[s * in_len..s * in_len + view_len]
                } else {
                    &ws.conv_acts[li - 1][s * g.in_len()..(s + 1) * g.in_len()]
                };
                let ds_all = &dpre[s * g.out_len()..(s + 1) * g.out_len()];
                for y in 0..g.side_out {
                    for x in 0..g.side_out {
                        let d = &ds_all[(y * g.side_out + x) * g.f..][..g.f];
                        if d.iter().all(|&v| v == 0.0) {
                            continue;
                        }
                        let p0 = (y * g.side_in + x) * g.c_in;
                        // dW[r] += x[p0 + offs[r]] * d for every kernel row r
                        conv_grad(simd, gw, &xs[p0..], d, offs);
                        if li > 0 {
                            // dx[p0 + offs[r]] += W[r] . d (summed over filters in order)
                            let dxs = &mut lower[li - 1][s * g.in_len()..(s + 1) * g.in_len()];
                            for (r, &o) in offs.iter().enumerate() {
                                dxs[p0 + o] += dot(&w[r * g.f..(r + 1) * g.f], d);
                            }
                        }
                    }
                }
            }
            if li > 0 {
                let n = batch * g.in_len();
                relu_mask(&mut lower[li - 1][..n], &ws.conv_acts[li - 1][..n]);
            }
        }
    }
}

/// The offset of each kernel row's input from the input of its position's
/// top-left pixel: row `(dy * k + dx) * c_in + c` reads `(dy * side_in + dx) *
/// c_in + c` further on.
#[inline(always)]
fn kernel_offsets(g: &Geom, offs: &mut Vec<usize>) {
    offs.clear();
    for dy in 0..g.k {
        for dx in 0..g.k {
            for c in 0..g.c_in {
                offs.push((dy * g.side_in + dx) * g.c_in + c);
            }
        }
    }
}

/// One sample through one conv layer: for each output position (row-major),
/// `out[pos] = relu(bias + sum over (dy, dx, c) ascending of
/// x[y + dy][x + dx][c] * W[(dy * k + dx) * c_in + c])`, all terms (a kernel is
/// small, and skipping its zero inputs would cost a hard-to-predict branch per
/// term); `offs` from [`kernel_offsets`].
#[inline(always)]
fn conv_sample<S: Simd>(
    simd: S,
    g: &Geom,
    w: &[f32],
    b: &[f32],
    xs: &[f32],
    out: &mut [f32],
    offs: &[usize],
) {
    for y in 0..g.side_out {
        for x in 0..g.side_out {
            let xp = &xs[(y * g.side_in + x) * g.c_in..];
            let terms = offs.iter().enumerate().map(|(r, &o)| (r, xp[o]));
            let o = &mut out[(y * g.side_out + x) * g.f..][..g.f];
            accumulate_in(simd, o, Start::From(b), terms, w, g.f);
            relu(o);
        }
    }
}

/// `gw[r] += xp[offs[r]] * d` for every kernel row `r` (rows of `d.len()`
/// filters): one position's share of a conv layer's kernel gradient.
#[inline(always)]
fn conv_grad<S: Simd>(simd: S, gw: &mut [f32], xp: &[f32], d: &[f32], offs: &[usize]) {
    for (&o, row) in offs.iter().zip(gw.chunks_exact_mut(d.len())) {
        axpy_in(simd, row, xp[o], d);
    }
}

/// Row `r` of `out` (rows of `width` values) is `start` plus the sum over
/// `terms(r)` (pairs `(t, c)` in their order) of `c` times row `t` of `mat`
/// (rows of `width` values): two rows at a time, so that twice the sums are in
/// flight, each summed in registers. The rows' terms are a sample's non-zero
/// inputs ([`NonZeros::terms`]) or a column's non-zero samples
/// ([`ByColumn::terms`]).
#[inline(always)]
fn sum_rows<'a, S: Simd>(
    simd: S,
    out: &mut [f32],
    width: usize,
    start: Start,
    terms: impl Fn(usize) -> Counted<'a>,
    mat: &[f32],
) {
    let n = out.len() / width;
    let mut pairs = out.chunks_exact_mut(2 * width);
    for (p, two) in pairs.by_ref().enumerate() {
        let (o0, o1) = two.split_at_mut(width);
        let (t0, t1) = (terms(2 * p), terms(2 * p + 1));
        accumulate_pair_counted_in(simd, o0, o1, start, t0, t1, mat, width);
    }
    let last = pairs.into_remainder();
    if !last.is_empty() {
        accumulate_in(simd, last, start, terms(n - 1), mat, width);
    }
}

/// Activation and gradient buffers for [`QNetwork::forward`] and
/// [`QNetwork::backward`], reused across calls so that they do not allocate.
#[derive(Clone, Debug, Default)]
pub struct Workspace {
    /// Each MLP layer's outputs (after ReLU for hidden layers), `batch x width`.
    acts: Vec<crate::kernels::Floats>,
    /// The loss gradient at each MLP layer's outputs, `batch x width`.
    deltas: Vec<crate::kernels::Floats>,
    /// The non-zero inputs of each wide MLP layer, per sample.
    nonzero_inputs: Vec<NonZeros>,
    /// The non-zero output gradients of the layer being back-propagated.
    nonzero_deltas: NonZeros,
    /// The first layer's non-zero inputs by input (the samples per input).
    nonzero_by_input: ByColumn,
    /// The non-zero output gradients of the layer being back-propagated, by
    /// output (the samples per output).
    nonzero_deltas_by_output: ByColumn,
    /// A layer's weights transposed (`outputs x inputs`).
    weights_t: crate::kernels::Floats,
    /// A layer's weight gradient, transposed.
    weight_grads_t: crate::kernels::Floats,
    /// The MLP's input behind a front-end: features, then the other inputs.
    mlp_in: crate::kernels::Floats,
    /// Each conv layer's outputs, position-major, channels last.
    conv_acts: Vec<crate::kernels::Floats>,
    /// The loss gradient at each conv layer's outputs.
    conv_deltas: Vec<crate::kernels::Floats>,
    /// The kernel row offsets of the conv layer at hand ([`kernel_offsets`]).
    offs: Vec<usize>,
}

impl Workspace {
    /// Buffers for a network of `sizes` and batches of up to `batch` samples.
    pub fn new(sizes: &[usize], batch: usize) -> Workspace {
        let mut ws = Workspace::default();
        ws.fit(sizes, batch);
        ws
    }

    fn fit(&mut self, sizes: &[usize], batch: usize) {
        let layers = sizes.len() - 1;
        if self.acts.len() != layers {
            self.acts = vec![crate::kernels::Floats::default(); layers];
            self.deltas = vec![crate::kernels::Floats::default(); layers];
            self.nonzero_inputs = vec![NonZeros::default(); layers];
        }
        for l in 0..layers {
            let n = batch * sizes[l + 1];
            if self.acts[l].len() < n {
                self.acts[l].resize(n, 0.0);
                self.deltas[l].resize(n, 0.0);
            }
        }
    }

    /// Grows the front-end's buffers (allocating only on the first use).
    fn fit_front(&mut self, front: &FrontEnd, batch: usize, mlp_len: usize) {
        let nl = front.layers.len();
        if self.conv_acts.len() != nl {
            self.conv_acts = vec![crate::kernels::Floats::default(); nl];
            self.conv_deltas = vec![crate::kernels::Floats::default(); nl];
        }
        for (l, g) in front.geometry().enumerate() {
            let n = batch * g.out_len();
            if self.conv_acts[l].len() < n {
                self.conv_acts[l].resize(n, 0.0);
                self.conv_deltas[l].resize(n, 0.0);
            }
        }
        if self.mlp_in.len() < batch * mlp_len {
            self.mlp_in.resize(batch * mlp_len, 0.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// f64 reference forward pass of the same network, front-end included
    /// (written directly from the definitions, without skipping zeros).
    fn forward_f64(net: &QNetwork, p: &[f64], x: &[f64]) -> Vec<f64> {
        let front = net.front_end();
        let mut a = x.to_vec();
        if !front.is_empty() {
            let view_len = front.input_len();
            let mut h = x[..view_len].to_vec();
            for g in front.geometry() {
                let mut o = vec![0.0; g.out_len()];
                for y in 0..g.side_out {
                    for xo in 0..g.side_out {
                        for f in 0..g.f {
                            let mut v = p[g.off + g.weights() + f];
                            for dy in 0..g.k {
                                for dx in 0..g.k {
                                    for c in 0..g.c_in {
                                        let inp = h[((y + dy) * g.side_in + xo + dx) * g.c_in + c];
                                        let w = p[g.off + ((dy * g.k + dx) * g.c_in + c) * g.f + f];
                                        v += inp * w;
                                    }
                                }
                            }
                            o[(y * g.side_out + xo) * g.f + f] = v.max(0.0);
                        }
                    }
                }
                h = o;
            }
            h.extend_from_slice(&x[view_len..]);
            a = h;
        }
        let s = net.sizes();
        for l in 0..net.layers() {
            let off = net.layer_offset(l);
            let (nin, nout) = (s[l], s[l + 1]);
            let mut o: Vec<f64> = p[off + nin * nout..off + nin * nout + nout].to_vec();
            for i in 0..nin {
                for j in 0..nout {
                    o[j] += a[i] * p[off + i * nout + j];
                }
            }
            if l + 1 < net.layers() {
                o.iter_mut().for_each(|v| *v = v.max(0.0));
            }
            a = o;
        }
        a
    }

    fn random_input(rng: &mut ChaCha8Rng, n: usize) -> Vec<f32> {
        // a mix of exact zeros (skipped terms) and values
        (0..n)
            .map(|i| {
                if i % 3 == 0 {
                    0.0
                } else {
                    rng.random::<f32>() * 2.0 - 1.0
                }
            })
            .collect()
    }

    #[test]
    fn forward_matches_an_f64_reference() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let net = QNetwork::new(&[65, 64, 4], &mut rng);
        let x = random_input(&mut rng, 3 * 65);
        let mut ws = Workspace::new(net.sizes(), 3);
        let q = net.forward(&x, 3, &mut ws).to_vec();
        let p: Vec<f64> = net.params().iter().map(|&v| v as f64).collect();
        for b in 0..3 {
            let xs: Vec<f64> = x[b * 65..(b + 1) * 65].iter().map(|&v| v as f64).collect();
            let r = forward_f64(&net, &p, &xs);
            for k in 0..4 {
                assert!((q[b * 4 + k] as f64 - r[k]).abs() < 1e-5, "{b} {k}");
            }
        }
    }

    /// Finite-difference check of `backward` in f64: for L = sum G[b][k] Q[b][k]
    /// with random G, dL/dp from `backward` (f32) against central differences of
    /// the f64 reference.
    /// Finite-difference check of `backward` as [`backward_matches_finite_differences`]
    /// for the network `net` (biases perturbed so that every parameter matters);
    /// returns the gradient.
    fn check_gradient(mut net: QNetwork, seed: u64) -> Vec<f32> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for v in net.params_mut().iter_mut() {
            *v += 0.05 * (rng.random::<f32>() - 0.5);
        }
        let (batch, n_in) = (3, net.input_len());
        let x = random_input(&mut rng, batch * n_in);
        let g: Vec<f32> = (0..batch * 4).map(|_| rng.random::<f32>() - 0.5).collect();
        let mut ws = Workspace::new(net.sizes(), batch);
        net.forward(&x, batch, &mut ws);
        let mut grads = vec![0.0; net.params().len()];
        net.backward(&x, batch, &g, &mut ws, &mut grads);
        let p: Vec<f64> = net.params().iter().map(|&v| v as f64).collect();
        let loss = |p: &[f64]| -> f64 {
            let mut s = 0.0;
            for b in 0..batch {
                let xs: Vec<f64> = x[b * n_in..(b + 1) * n_in]
                    .iter()
                    .map(|&v| v as f64)
                    .collect();
                let q = forward_f64(&net, p, &xs);
                for k in 0..4 {
                    s += g[b * 4 + k] as f64 * q[k];
                }
            }
            s
        };
        let h = 1e-6;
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
                "{:?} {:?} param {i}: numeric {numeric}, backward {}",
                net.front_end(),
                net.sizes(),
                grads[i]
            );
        }
        grads
    }

    fn conv(filters: usize, kernel: usize) -> ConvLayer {
        ConvLayer { filters, kernel }
    }

    #[test]
    fn backward_through_the_front_end_matches_finite_differences() {
        // (view, conv layers, MLP hidden widths, inputs after the view)
        let cases = [
            (5, vec![conv(3, 3)], vec![6], 4),
            (7, vec![conv(4, 3), conv(3, 2)], vec![5], 3),
            (5, vec![conv(2, 2)], vec![], 0), // narrow first MLP layer
            (7, vec![conv(8, 3)], vec![9, 6], 16),
        ];
        for (i, (view, layers, hidden, extra)) in cases.into_iter().enumerate() {
            let front = FrontEnd::new(view, &layers).unwrap();
            let mut sizes = vec![front.features() + extra];
            sizes.extend(hidden);
            sizes.push(4);
            let mut rng = ChaCha8Rng::seed_from_u64(20 + i as u64);
            let net = QNetwork::with_front_end(&front, &sizes, &mut rng);
            assert_eq!(net.input_len(), view * view + extra);
            let grads = check_gradient(net.clone(), 30 + i as u64);
            // every parameter group has a non-zero gradient: each conv layer's
            // weights and biases, each MLP layer's weights and biases
            let mut groups = Vec::new();
            for g in front.geometry() {
                groups.push(g.off..g.off + g.weights());
                groups.push(g.off + g.weights()..g.off + g.weights() + g.f);
            }
            for l in 0..net.layers() {
                let off = net.layer_offset(l);
                let n = net.sizes()[l] * net.sizes()[l + 1];
                groups.push(off..off + n);
                groups.push(off + n..off + n + net.sizes()[l + 1]);
            }
            assert_eq!(groups.last().unwrap().end, net.params().len());
            for r in groups {
                assert!(grads[r.clone()].iter().any(|&g| g != 0.0), "case {i} {r:?}");
            }
        }
    }

    #[test]
    fn backward_matches_finite_differences() {
        for sizes in [vec![7, 5, 4], vec![9, 6, 5, 4], vec![70, 40, 4]] {
            let mut rng = ChaCha8Rng::seed_from_u64(2);
            let net = QNetwork::new(&sizes, &mut rng);
            // non-zero biases so that every parameter matters
            let mut net = net;
            for v in net.params_mut().iter_mut() {
                *v += 0.05 * (rng.random::<f32>() - 0.5);
            }
            let batch = 3;
            let x = random_input(&mut rng, batch * sizes[0]);
            let g: Vec<f32> = (0..batch * 4).map(|_| rng.random::<f32>() - 0.5).collect();
            let mut ws = Workspace::new(net.sizes(), batch);
            net.forward(&x, batch, &mut ws);
            let mut grads = vec![0.0; net.params().len()];
            net.backward(&x, batch, &g, &mut ws, &mut grads);

            let p: Vec<f64> = net.params().iter().map(|&v| v as f64).collect();
            let loss = |p: &[f64]| -> f64 {
                let mut s = 0.0;
                for b in 0..batch {
                    let xs: Vec<f64> = x[b * sizes[0]..(b + 1) * sizes[0]]
                        .iter()
                        .map(|&v| v as f64)
                        .collect();
                    let q = forward_f64(&net, p, &xs);
                    for k in 0..4 {
                        s += g[b * 4 + k] as f64 * q[k];
                    }
                }
                s
            };
            let h = 1e-6;
            let mut worst: f64 = 0.0;
            for i in 0..p.len() {
                let mut pp = p.clone();
                pp[i] += h;
                let up = loss(&pp);
                pp[i] -= 2.0 * h;
                let down = loss(&pp);
                let numeric = (up - down) / (2.0 * h);
                let err = (numeric - grads[i] as f64).abs() / (1e-3 + numeric.abs());
                worst = worst.max(err);
                assert!(
                    err < 1e-3,
                    "{sizes:?} param {i}: numeric {numeric}, backward {}",
                    grads[i]
                );
            }
            assert!(worst < 1e-3);
        }
    }

    #[test]
    fn glorot_init_is_bounded_and_seeded() {
        let n1 = QNetwork::new(&[65, 64, 4], &mut ChaCha8Rng::seed_from_u64(3));
        let n2 = QNetwork::new(&[65, 64, 4], &mut ChaCha8Rng::seed_from_u64(3));
        let n3 = QNetwork::new(&[65, 64, 4], &mut ChaCha8Rng::seed_from_u64(4));
        assert_eq!(n1, n2);
        assert_ne!(n1, n3);
        assert_eq!(n1.params().len(), 65 * 64 + 64 + 64 * 4 + 4);
        let limit = (6.0f32 / (65.0 + 64.0)).sqrt();
        let w1 = &n1.params()[..65 * 64];
        assert!(w1.iter().all(|w| w.abs() <= limit));
        assert!(w1.iter().any(|w| w.abs() > 0.9 * limit));
        assert!(n1.params()[65 * 64..65 * 64 + 64].iter().all(|&b| b == 0.0));
    }

    #[test]
    fn batched_forward_equals_single_forward_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let net = QNetwork::new(&[65, 100, 37, 4], &mut rng);
        let x = random_input(&mut rng, 5 * 65);
        let mut ws = Workspace::new(net.sizes(), 5);
        let all = net.forward(&x, 5, &mut ws).to_vec();
        let mut one = [0.0; 4];
        for b in 0..5 {
            net.q_values(&x[b * 65..(b + 1) * 65], &mut ws, &mut one);
            assert_eq!(
                one.map(f32::to_bits),
                <[f32; 4]>::try_from(&all[b * 4..b * 4 + 4])
                    .unwrap()
                    .map(f32::to_bits)
            );
        }
    }

    #[test]
    fn conv_forward_by_hand() {
        // a 3x3 view, one layer of 2 filters 2x2 (2x2x2 = 8 features), 1 input
        // after the view, a linear MLP 9 -> 4
        let front = FrontEnd::new(3, &[conv(2, 2)]).unwrap();
        assert_eq!((front.features(), front.param_count()), (8, 2 * 2 * 2 + 2));
        let mut p = Vec::new();
        // kernel rows (dy, dx) = (0,0), (0,1), (1,0), (1,1); each [filter 0, filter 1]
        p.extend([1.0, -1.0, 2.0, 0.0, 3.0, 0.0, 4.0, 0.0]);
        p.extend([0.5, 0.25]); // conv biases
        for i in 0..9 {
            p.extend([1.0, i as f32, 0.0, 0.0]); // Q0 sums, Q1 weighs by index
        }
        p.extend([0.0, 0.0, 0.0, 1.0]);
        let net = QNetwork::from_parts_with_front_end(front, vec![9, 4], p).unwrap();
        assert_eq!(net.input_len(), 10);
        #[rustfmt::skip]
        let x = [
            1.0, 0.0, 0.5,
            0.0, 1.0, 0.0,
            0.5, 0.0, 1.0,
            2.0,
        ];
        // filter 0: 5.5, 4.5, 4.0, 5.5; filter 1: relu(0.25 - top-left) = 0, 0.25, 0.25, 0;
        // features (position-major) 5.5 0 4.5 0.25 4 0.25 5.5 0, then 2
        let mut ws = Workspace::default();
        let q = net.forward(&x, 1, &mut ws).to_vec();
        assert_eq!(q, vec![22.0, 76.0, 0.0, 1.0]);
        let mut one = [0.0; 4];
        net.q_values(&x, &mut ws, &mut one);
        assert_eq!(one, [22.0, 76.0, 0.0, 1.0]);
    }

    #[test]
    fn an_empty_front_end_is_the_plain_network_bit_for_bit() {
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for sizes in [vec![65, 64, 4], vec![9, 6, 5, 4], vec![65, 4]] {
            let plain = QNetwork::new(&sizes, &mut ChaCha8Rng::seed_from_u64(8));
            let mut rng = ChaCha8Rng::seed_from_u64(8);
            let empty = QNetwork::with_front_end(&FrontEnd::new(7, &[]).unwrap(), &sizes, &mut rng);
            assert_eq!(empty, plain);
            assert_eq!(empty.front_end(), &FrontEnd::none());
            assert_eq!(empty.weight_ranges().len(), sizes.len() - 1);
            let mut rng = ChaCha8Rng::seed_from_u64(9);
            let x = random_input(&mut rng, 5 * sizes[0]);
            let g: Vec<f32> = (0..5 * 4).map(|_| rng.random::<f32>() - 0.5).collect();
            let mut out = Vec::new();
            for net in [&plain, &empty] {
                let mut ws = Workspace::new(net.sizes(), 5);
                let q = net.forward(&x, 5, &mut ws).to_vec();
                let mut grads = vec![0.0; net.params().len()];
                net.backward(&x, 5, &g, &mut ws, &mut grads);
                out.push((bits(&q), bits(&grads)));
            }
            assert_eq!(out[0], out[1]);
        }
    }

    #[test]
    fn conv_init_is_glorot_first_and_batches_equal_single_inputs() {
        let front = FrontEnd::new(7, &[ConvLayer::DEFAULT]).unwrap();
        let net =
            QNetwork::with_front_end(&front, &[216, 64, 4], &mut ChaCha8Rng::seed_from_u64(3));
        assert_eq!(front.param_count(), 9 * 8 + 8);
        assert_eq!(net.params().len(), 80 + 216 * 64 + 64 + 64 * 4 + 4);
        assert_eq!(net.layer_offset(0), 80);
        let limit = (6.0f32 / (9.0 + 72.0)).sqrt();
        let w = &net.params()[..72];
        assert!(w.iter().all(|w| w.abs() <= limit));
        assert!(w.iter().any(|w| w.abs() > 0.9 * limit));
        assert!(net.params()[72..80].iter().all(|&b| b == 0.0));
        // the MLP draws after the conv layer
        let mlp = QNetwork::new(&[216, 64, 4], &mut ChaCha8Rng::seed_from_u64(3));
        assert_ne!(&net.params()[80..80 + 100], &mlp.params()[..100]);
        assert_eq!(
            net.weight_ranges(),
            vec![
                0..72,
                80..80 + 216 * 64,
                80 + 216 * 64 + 64..80 + 216 * 64 + 64 + 256
            ]
        );
        // a batch row equals the single input bit for bit (views of 0, 0.5, 1)
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let x: Vec<f32> = (0..5 * 65)
            .map(|i| {
                if i % 65 < 49 {
                    rng.random_range(0..3) as f32 * 0.5
                } else {
                    rng.random::<f32>()
                }
            })
            .collect();
        let mut ws = Workspace::new(net.sizes(), 5);
        let all = net.forward(&x, 5, &mut ws).to_vec();
        let mut one = [0.0; 4];
        for b in 0..5 {
            net.q_values(&x[b * 65..(b + 1) * 65], &mut ws, &mut one);
            assert_eq!(
                one.map(f32::to_bits).to_vec(),
                all[b * 4..b * 4 + 4]
                    .iter()
                    .map(|v| v.to_bits())
                    .collect::<Vec<_>>()
            );
        }
    }

    #[test]
    fn front_ends_that_do_not_fit_the_view_are_refused() {
        assert!(FrontEnd::new(7, &[conv(8, 7)]).is_ok());
        assert!(FrontEnd::new(7, &[conv(8, 8)]).is_err());
        assert!(FrontEnd::new(7, &[conv(8, 0)]).is_err());
        assert!(FrontEnd::new(7, &[conv(0, 3)]).is_err());
        assert!(FrontEnd::new(7, &[conv(4, 5), conv(2, 3)]).is_ok());
        assert!(FrontEnd::new(7, &[conv(4, 5), conv(2, 4)]).is_err());
        assert_eq!(
            FrontEnd::new(7, &[conv(4, 5), conv(2, 3)])
                .unwrap()
                .features(),
            2
        );
    }
}
