//! [`RmsProp`]: the optimiser of Table IV.

use crate::config::RmsPropConfig;

/// Gradients smaller than this in magnitude (2^-60) count as zero.
pub const TINY_GRAD: f32 = 1.0 / (1u64 << 60) as f32;

/// RMSProp with a mean-square accumulator per parameter, starting at zero:
/// `v = rho * v + (1 - rho) * g^2; p -= lr * g / (sqrt(v) + eps)` (or
/// `/ sqrt(v + eps)` with [`RmsPropConfig::eps_inside_sqrt`]).
///
/// Element-wise only (square root and division are correctly rounded IEEE
/// operations), so vectorisation never changes a bit; it runs on the active
/// [`crate::kernels::KernelPath`].
///
/// Tiny values are flushed to zero so that no arithmetic runs on subnormal
/// numbers (x86 handles those in microcode, about 100x slower; measured: 3-4x
/// slower learning steps once L2 decay drives unused weights towards zero):
/// gradients below [`TINY_GRAD`] count as 0, `v` below `f32::MIN_POSITIVE`
/// becomes 0, and parameters below [`crate::TINY`] (2^-40) become 0.
#[derive(Clone, Debug)]
pub struct RmsProp {
    lr: f32,
    rho: f32,
    eps: f32,
    inside: bool,
    v: crate::kernels::Floats,
}

impl RmsProp {
    /// An optimiser for `n` parameters.
    pub fn new(config: &RmsPropConfig, n: usize) -> RmsProp {
        RmsProp {
            lr: config.lr,
            rho: config.rho,
            eps: config.eps,
            inside: config.eps_inside_sqrt,
            v: crate::kernels::Floats::zeros(n),
        }
    }

    /// The learning rate of the next steps (a schedule's: see
    /// [`crate::config::LrSchedule`]).
    pub fn set_lr(&mut self, lr: f32) {
        self.lr = lr;
    }

    /// One update of `params` along `grads`.
    pub fn step(&mut self, params: &mut [f32], grads: &[f32]) {
        self.step_decayed(params, grads, &[], None);
    }

    /// One update of `params` along `grads` plus `scale * params` on the
    /// parameters in `ranges` (ascending, disjoint): an L2 penalty's gradient
    /// ([`crate::add_l2_gradient`]), added in the same pass as the update. The
    /// same bits as adding it to `grads` first and then [`RmsProp::step`]; one
    /// pass over the parameters fewer. `scale` `None` (no L2): [`RmsProp::step`].
    pub fn step_decayed(
        &mut self,
        params: &mut [f32],
        grads: &[f32],
        ranges: &[std::ops::Range<usize>],
        scale: Option<f32>,
    ) {
        let n = self.v.len();
        assert_eq!(params.len(), n);
        assert_eq!(grads.len(), n);
        let (lr, rho, eps, inside) = (self.lr, self.rho, self.eps, self.inside);
        let v = &mut self.v;
        let mut at = 0;
        for r in ranges {
            assert!(
                at <= r.start && r.start <= r.end && r.end <= n,
                "ranges {ranges:?}"
            );
            at = r.end;
        }
        /// [`crate::kernels::rmsprop`] on the parameters `r`.
        #[inline(always)]
        #[allow(clippy::too_many_arguments)]
        fn update(
            (params, grads, v): (&mut [f32], &[f32], &mut [f32]),
            r: std::ops::Range<usize>,
            decay: Option<f32>,
            (lr, rho, eps, inside): (f32, f32, f32, bool),
        ) {
            let (p, g, v) = (&mut params[r.clone()], &grads[r.clone()], &mut v[r]);
            crate::kernels::rmsprop(p, g, v, decay, lr, rho, eps, inside, TINY_GRAD, crate::TINY);
        }
        let rule = (lr, rho, eps, inside);
        // element-wise: the compiler vectorises it for the path's features;
        // the parameters before each range, each range with the decay, and
        // those after the last
        crate::kernels::with_simd!(|_simd| {
            let mut at = 0;
            for r in ranges {
                update((params, grads, v), at..r.start, None, rule);
                update((params, grads, v), r.clone(), scale, rule);
                at = r.end;
            }
            update((params, grads, v), at..n, None, rule);
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_step_matches_the_formula() {
        let cfg = RmsPropConfig::default();
        let mut o = RmsProp::new(&cfg, 2);
        let mut p = [1.0f32, -2.0];
        o.step(&mut p, &[0.5, -4.0]);
        // v = 0.1 g^2, step = lr * g / (sqrt(0.1) |g| + eps) ~= lr * sign(g) / sqrt(0.1)
        for (i, g) in [0.5f32, -4.0].into_iter().enumerate() {
            let v = (1.0f32 - 0.9) * (g * g);
            let want = [1.0f32, -2.0][i] - 1e-4 * g / (v.sqrt() + 1e-6);
            assert_eq!(p[i], want);
        }
        assert!((p[0] - (1.0 - 1e-4 / 0.1f32.sqrt())).abs() < 1e-7);
    }

    #[test]
    fn eps_inside_the_square_root_bounds_the_denominator() {
        let cfg = RmsPropConfig {
            eps_inside_sqrt: true,
            ..RmsPropConfig::default()
        };
        let mut o = RmsProp::new(&cfg, 1);
        let mut p = [0.0f32];
        o.step(&mut p, &[1e-4]);
        let v = (1.0f32 - 0.9) * (1e-4f32 * 1e-4);
        assert_eq!(p[0], 0.0 - 1e-4 * 1e-4 / (v + 1e-6).sqrt());
        // about lr * g / 1e-3: a tenth of the gradient times lr
        assert!((p[0] + 1e-5).abs() < 1e-7, "{}", p[0]);
    }

    #[test]
    fn minimises_a_quadratic() {
        // f(p) = sum (p_i - c_i)^2 from p = 0
        let cfg = RmsPropConfig {
            lr: 0.01,
            ..RmsPropConfig::default()
        };
        let c = [3.0f32, -1.0, 0.5];
        let mut p = [0.0f32; 3];
        let mut o = RmsProp::new(&cfg, 3);
        for _ in 0..3000 {
            let g: Vec<f32> = p.iter().zip(&c).map(|(p, c)| 2.0 * (p - c)).collect();
            o.step(&mut p, &g);
        }
        for (p, c) in p.iter().zip(&c) {
            assert!((p - c).abs() < 0.05, "{p} vs {c}");
        }
    }

    #[test]
    fn the_decay_in_the_update_equals_adding_it_to_the_gradients_first() {
        // ranges at the start, in the middle, next to each other, empty and at
        // the end; values of every sign and size, zeros of both signs
        let n = 300;
        let ranges = [0..17, 40..40, 40..103, 103..150, 290..300];
        let mut x = 0x9e3779b9u32;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            (x as f32 / u32::MAX as f32 - 0.5) * 4.0
        };
        let mut p: Vec<f32> = (0..n).map(|_| next()).collect();
        let mut g: Vec<f32> = (0..n).map(|_| next() * 0.01).collect();
        (p[5], p[6], g[7], g[41], g[299]) = (0.0, -0.0, -0.0, 0.0, 1e-30);
        for inside in [false, true] {
            let cfg = RmsPropConfig {
                lr: 0.01,
                eps_inside_sqrt: inside,
                ..RmsPropConfig::default()
            };
            for p_path in crate::kernels::KernelPath::supported() {
                let (mut a, mut b) = (RmsProp::new(&cfg, n), RmsProp::new(&cfg, n));
                let (mut pa, mut pb) = (p.clone(), p.clone());
                for step in 0..3 {
                    crate::kernels::with_path(p_path, || {
                        // the L2 term added first, as `add_l2_gradient` adds it
                        let mut ga = g.clone();
                        crate::kernels::with_simd!(|s| {
                            for r in &ranges {
                                let (out, w) = (&mut ga[r.clone()], &pa[r.clone()]);
                                crate::kernels::axpy_in(s, out, 0.1, w);
                            }
                        });
                        a.step(&mut pa, &ga);
                        b.step_decayed(&mut pb, &g, &ranges, Some(0.1));
                    })
                    .unwrap();
                    let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&pa), bits(&pb), "path {p_path}, step {step}");
                    assert_eq!(bits(&a.v), bits(&b.v), "path {p_path}, step {step}");
                }
                assert_ne!(pa, p, "the parameters moved");
            }
        }
    }
}
