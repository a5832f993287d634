//! The bench-suite's statistics over seeds, for `pathsearch.evaluate`.
//!
//! `bench-suite` is a binary crate, so its `stats.rs` and `results.rs` cannot be
//! linked; these are the same computations, line for line, and
//! `tests/test_evaluate.py` checks that `pathsearch.evaluate` prints the numbers
//! of `bench-suite run --agent follow --testset X` to the last bit:
//!
//! * per seed ([`SetScore`]): the share of starts that reached the target, the
//!   mean steps of successful episodes and of all episodes;
//! * over seeds ([`SetSummary`]): mean and population standard deviation of the
//!   per-seed success (the report's statistic), the IQM (scipy's `trim_mean(x,
//!   0.25)`) and rliable's 95% stratified bootstrap interval of it (2000
//!   resamples from a ChaCha8 stream of seed `0x5EED`), the mean over seeds of
//!   the mean steps.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Number of bootstrap resamples.
pub const BOOTSTRAP_REPS: usize = 2000;
/// Seed of the bootstrap stream (bench-suite's `BOOTSTRAP_SEED`).
pub const BOOTSTRAP_SEED: u64 = 0x5EED;

/// Mean and population standard deviation; `(NaN, NaN)` for no values.
pub fn mean_std(xs: &[f64]) -> (f64, f64) {
    if xs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// Interquartile mean; NaN for no values.
pub fn iqm(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    let mut v = xs.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let cut = (v.len() as f64 * 0.25).floor() as usize;
    let mid = &v[cut..v.len() - cut];
    mid.iter().sum::<f64>() / mid.len() as f64
}

/// 95% percentile interval of `stat` under a stratified bootstrap of `tasks`.
pub fn stratified_bootstrap_ci(
    tasks: &[Vec<f64>],
    stat: fn(&[f64]) -> f64,
    seed: u64,
) -> (f64, f64) {
    if tasks.iter().all(|t| t.is_empty()) {
        return (f64::NAN, f64::NAN);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let total: usize = tasks.iter().map(Vec::len).sum();
    let mut sample = Vec::with_capacity(total);
    let mut stats = Vec::with_capacity(BOOTSTRAP_REPS);
    for _ in 0..BOOTSTRAP_REPS {
        sample.clear();
        for t in tasks.iter().filter(|t| !t.is_empty()) {
            for _ in 0..t.len() {
                sample.push(t[rng.random_range(0..t.len())]);
            }
        }
        stats.push(stat(&sample));
    }
    stats.sort_by(|a, b| a.total_cmp(b));
    (percentile(&stats, 2.5), percentile(&stats, 97.5))
}

/// Linear-interpolation percentile of sorted values (numpy's default method).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = p / 100.0 * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    let frac = pos - lo as f64;
    sorted[lo] * (1.0 - frac) + sorted[hi] * frac
}

/// One seed's score on one test set.
#[derive(Clone, Debug, PartialEq)]
pub struct SetScore {
    /// Share of starts from which the target was reached, 0..=1.
    pub success: f64,
    /// Mean steps of the successful episodes; `None` when none succeeded.
    pub steps_success: Option<f64>,
    /// Mean steps of all episodes.
    pub steps_all: f64,
    /// Number of starts.
    pub starts: usize,
}

impl SetScore {
    /// The score of episodes given as (reached the target, steps).
    pub fn from_episodes(episodes: impl Iterator<Item = (bool, u32)>) -> SetScore {
        let (mut n, mut ok, mut ok_steps, mut all_steps) = (0usize, 0usize, 0.0f64, 0.0f64);
        for (success, steps) in episodes {
            n += 1;
            all_steps += f64::from(steps);
            if success {
                ok += 1;
                ok_steps += f64::from(steps);
            }
        }
        let k = n.max(1) as f64;
        SetScore {
            success: ok as f64 / k,
            steps_success: (ok > 0).then(|| ok_steps / ok as f64),
            steps_all: all_steps / k,
            starts: n,
        }
    }
}

/// Statistics of one test set over seeds (bench-suite's `SetSummary`).
#[derive(Clone, Debug, PartialEq)]
pub struct SetSummary {
    /// Mean over seeds of the per-seed success.
    pub success_mean: f64,
    /// Population standard deviation over seeds of the per-seed success.
    pub success_std: f64,
    /// Interquartile mean over seeds of the per-seed success.
    pub success_iqm: f64,
    /// 95% stratified bootstrap interval of the IQM, lower end.
    pub success_iqm_lo: f64,
    /// Upper end of that interval.
    pub success_iqm_hi: f64,
    /// Mean over seeds of the mean steps of successful episodes.
    pub steps_mean: Option<f64>,
    /// Mean over seeds of the mean steps of all episodes.
    pub steps_all_mean: f64,
    /// Starts in the set.
    pub starts: usize,
}

impl SetSummary {
    /// The summary of per-seed scores, in seed order.
    pub fn new(scores: &[SetScore]) -> SetSummary {
        let success: Vec<f64> = scores.iter().map(|s| s.success).collect();
        let (m, sd) = mean_std(&success);
        let (lo, hi) = stratified_bootstrap_ci(std::slice::from_ref(&success), iqm, BOOTSTRAP_SEED);
        let steps: Vec<f64> = scores.iter().filter_map(|s| s.steps_success).collect();
        let steps_all: Vec<f64> = scores.iter().map(|s| s.steps_all).collect();
        SetSummary {
            success_mean: m,
            success_std: sd,
            success_iqm: iqm(&success),
            success_iqm_lo: lo,
            success_iqm_hi: hi,
            steps_mean: (!steps.is_empty()).then(|| mean_std(&steps).0),
            steps_all_mean: mean_std(&steps_all).0,
            starts: scores.first().map_or(0, |s| s.starts),
        }
    }
}
