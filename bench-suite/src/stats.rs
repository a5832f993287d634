//! Aggregate statistics over seeds, as the report and rliable compute them.
//!
//! * `mean_std`: the report's statistic (III-C): mean and population standard
//!   deviation (ddof = 0, numpy's default) of the per-seed success rates.
//! * `iqm`: interquartile mean, the mean of the middle 50% (scipy's
//!   `trim_mean(x, 0.25)`: `floor(0.25 n)` values cut from each end), as rliable
//!   reports it.
//! * `bootstrap_ci`: the 95% percentile bootstrap interval over the runs of one
//!   test set (a plain bootstrap: one stratum), as each test set's row reports.
//! * `stratified_bootstrap_ci`: rliable's 95% stratified bootstrap interval: runs
//!   are resampled with replacement within each task (here: each test set or world
//!   group), the statistic is recomputed on the pooled resample, and the 2.5th and
//!   97.5th percentiles of 2000 resamples are reported. Seeded, so deterministic.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Number of bootstrap resamples.
pub const BOOTSTRAP_REPS: usize = 2000;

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

/// 95% percentile interval of `stat` under a plain (one-stratum) bootstrap of
/// the runs `xs`: what a single test set's interval is.
pub fn bootstrap_ci(xs: &[f64], stat: fn(&[f64]) -> f64, seed: u64) -> (f64, f64) {
    stratified_bootstrap_ci(std::slice::from_ref(&xs.to_vec()), stat, seed)
}

/// 95% percentile interval of `stat` under a stratified bootstrap of `tasks`
/// (each inner vector holds one task's per-run scores). `(NaN, NaN)` when there
/// are no scores.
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

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn mean_and_population_std() {
        let (m, s) = mean_std(&[1.0, 2.0, 3.0, 4.0]);
        assert!(close(m, 2.5));
        assert!(close(s, 1.25f64.sqrt()));
        assert!(mean_std(&[]).0.is_nan());
    }

    #[test]
    fn iqm_matches_scipy_trim_mean() {
        // scipy.stats.trim_mean(range(10), 0.25) cuts 2 from each end -> mean(2..=7) = 4.5
        let xs: Vec<f64> = (0..10).map(f64::from).collect();
        assert!(close(iqm(&xs), 4.5));
        // outliers do not move it
        let mut ys = xs.clone();
        ys[9] = 1e9;
        assert!(close(iqm(&ys), 4.5));
        // fewer than 4 values: nothing is cut
        assert!(close(iqm(&[1.0, 2.0, 6.0]), 3.0));
    }

    #[test]
    fn percentile_interpolates_like_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert!(close(percentile(&v, 50.0), 3.0));
        assert!(close(percentile(&v, 2.5), 1.1));
        assert!(close(percentile(&v, 97.5), 4.9));
    }

    #[test]
    fn bootstrap_interval_brackets_the_statistic_and_is_deterministic() {
        let task: Vec<f64> = (0..20).map(|i| (i as f64 / 19.0).powi(2)).collect();
        let (lo, hi) = stratified_bootstrap_ci(std::slice::from_ref(&task), iqm, 7);
        let point = iqm(&task);
        assert!(lo < point && point < hi, "{lo} {point} {hi}");
        assert_eq!(
            (lo, hi),
            stratified_bootstrap_ci(std::slice::from_ref(&task), iqm, 7)
        );
        // a constant sample has a zero-width interval
        let (lo, hi) = stratified_bootstrap_ci(&[vec![0.5; 10]], iqm, 1);
        assert!(close(lo, 0.5) && close(hi, 0.5));
    }

    #[test]
    fn stratification_keeps_each_task_s_share() {
        // task A always 0, task B always 1: every resample pools 5 zeros and 5 ones
        let (lo, hi) = stratified_bootstrap_ci(&[vec![0.0; 5], vec![1.0; 5]], |x| mean_std(x).0, 3);
        assert!(close(lo, 0.5) && close(hi, 0.5));
    }
}
