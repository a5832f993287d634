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
    v: Vec<f32>,
}

impl RmsProp {
    /// An optimiser for `n` parameters.
    pub fn new(config: &RmsPropConfig, n: usize) -> RmsProp {
        RmsProp {
            lr: config.lr,
            rho: config.rho,
            eps: config.eps,
            inside: config.eps_inside_sqrt,
            v: vec![0.0; n],
        }
    }

    /// The learning rate of the next steps (a schedule's: see
    /// [`crate::config::LrSchedule`]).
    pub fn set_lr(&mut self, lr: f32) {
        self.lr = lr;
    }

    /// One update of `params` along `grads`.
    pub fn step(&mut self, params: &mut [f32], grads: &[f32]) {
        assert_eq!(params.len(), self.v.len());
        assert_eq!(grads.len(), self.v.len());
        let (lr, rho, eps, inside) = (self.lr, self.rho, self.eps, self.inside);
        let v = &mut self.v;
        // element-wise: the compiler vectorises it for the path's features
        crate::kernels::with_simd!(|_simd| crate::kernels::rmsprop(
            params,
            grads,
            v,
            lr,
            rho,
            eps,
            inside,
            TINY_GRAD,
            crate::TINY
        ));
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
}
