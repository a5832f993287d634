//! `pathsearch-stats`: the statistics over seeds of pathsearch, as the report
//! and rliable compute them, and the scores they are computed from.
//!
//! One copy serves both `bench-suite` (its `summary.json`, tables and `compare`)
//! and the Python package (`pathsearch.evaluate`), so the two give the same
//! numbers to the last bit. Everything here is a pure function of numbers: no
//! files, no threads, no learning; the one random stream, the bootstrap's, is a
//! ChaCha8 stream of a given seed.
//!
//! The scores ([`SetScore`], [`SetSummary`]):
//!
//! * [`SetScore::from_episodes`]: one seed's score on one test set, from its
//!   episodes (the share that reached the target, mean steps of the successful
//!   episodes and of all);
//! * [`SetSummary::from_scores`]: one test set over seeds, from the per-seed
//!   scores (mean and population std of the success, its IQM with a plain
//!   bootstrap interval from a stream of [`BOOTSTRAP_SEED`], mean steps).
//!
//! The statistics:
//!
//! * [`mean_std`]: the report's statistic (III-C): mean and population standard
//!   deviation (ddof = 0, numpy's default) of the per-seed success rates.
//! * [`iqm`]: interquartile mean, the mean of the middle 50% (scipy's
//!   `trim_mean(x, 0.25)`: `floor(0.25 n)` values cut from each end), as rliable
//!   reports it.
//! * [`bootstrap_ci`]: the 95% percentile bootstrap interval over the runs of one
//!   test set (a plain bootstrap: one stratum), as each test set's row reports.
//! * [`stratified_bootstrap_ci`]: rliable's 95% stratified bootstrap interval: runs
//!   are resampled with replacement within each task (here: each test set or world
//!   group), the statistic is recomputed on the pooled resample, and the 2.5th and
//!   97.5th percentiles of 2000 resamples are reported. Seeded, so deterministic.
//!
//! For comparing runs (`bench-suite compare`), rliable's other definitions
//! (`rliable/metrics.py`, `rliable/library.py`), over a score matrix given as
//! one vector per task of its per-run scores:
//!
//! * [`aggregate_iqm`], [`aggregate_mean`] (mean over tasks of the task means),
//!   [`aggregate_median`] (median over tasks of the task means) and
//!   [`optimality_gap`] (`gamma - mean(min(score, gamma))` over every score);
//! * [`probability_of_improvement`]: P(X > Y), the mean over tasks of the
//!   Mann-Whitney U statistic of X against Y divided by `n m` (ties count 1/2);
//! * [`score_distribution`]: the performance profile, the share of all run x
//!   task scores strictly above `tau`;
//! * [`stratified_bootstrap`] and [`stratified_independent_bootstrap`]: the 95%
//!   percentile intervals of a vector of statistics under rliable's
//!   `StratifiedBootstrap` (runs resampled within each task) and
//!   `StratifiedIndependentBootstrap` (the runs of two score matrices resampled
//!   independently, within each task).

#![warn(missing_docs)]

mod scores;

pub use scores::{SetScore, SetSummary, BOOTSTRAP_SEED};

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

/// rliable's `aggregate_iqm`: the interquartile mean of every run x task score
/// (`tasks[t][r]` is run `r`'s score on task `t`).
pub fn aggregate_iqm(tasks: &[Vec<f64>]) -> f64 {
    iqm(&tasks.concat())
}

/// rliable's `aggregate_mean`: the mean over tasks of each task's mean score.
/// NaN when a task has no scores or there is no task.
pub fn aggregate_mean(tasks: &[Vec<f64>]) -> f64 {
    mean_std(&task_means(tasks)).0
}

/// rliable's `aggregate_median`: the median over tasks (numpy's, the mean of the
/// two middle values for an even count) of each task's mean score.
pub fn aggregate_median(tasks: &[Vec<f64>]) -> f64 {
    let mut means = task_means(tasks);
    means.sort_by(|a, b| a.total_cmp(b));
    percentile(&means, 50.0)
}

/// rliable's `aggregate_optimality_gap`: `gamma - mean(min(score, gamma))` over
/// every run x task score, the amount by which the runs fall short of `gamma`.
pub fn optimality_gap(tasks: &[Vec<f64>], gamma: f64) -> f64 {
    let clipped: Vec<f64> = tasks.iter().flatten().map(|&s| s.min(gamma)).collect();
    gamma - mean_std(&clipped).0
}

fn task_means(tasks: &[Vec<f64>]) -> Vec<f64> {
    tasks.iter().map(|t| mean_std(t).0).collect()
}

/// The Mann-Whitney U statistic of `x` against `y` (scipy's `mannwhitneyu(x, y)`
/// statistic): the number of pairs `(x_i, y_j)` with `x_i > y_j`, ties counting 1/2.
pub fn mann_whitney_u(x: &[f64], y: &[f64]) -> f64 {
    let mut u = 0.0;
    for a in x {
        for b in y {
            if a > b {
                u += 1.0;
            } else if a == b {
                u += 0.5;
            }
        }
    }
    u
}

/// rliable's `probability_of_improvement`: P(X > Y), the mean over tasks of
/// `U(x_t, y_t) / (n m)` (`n`, `m` the runs of X and Y on task `t`); a task on
/// which both hold the same scores in the same order counts 0.5, as rliable's
/// `array_equal` shortcut. `x` and `y` hold the same tasks in the same order.
/// NaN when there is no task or a task has no runs.
pub fn probability_of_improvement(x: &[Vec<f64>], y: &[Vec<f64>]) -> f64 {
    assert_eq!(x.len(), y.len(), "X and Y must hold the same tasks");
    let per_task: Vec<f64> = x
        .iter()
        .zip(y)
        .map(|(xt, yt)| {
            if xt == yt {
                0.5
            } else {
                mann_whitney_u(xt, yt) / (xt.len() * yt.len()) as f64
            }
        })
        .collect();
    mean_std(&per_task).0
}

/// rliable's `score_distributions` (a performance profile point): the share of
/// all run x task scores strictly greater than `tau`.
pub fn score_distribution(tasks: &[Vec<f64>], tau: f64) -> f64 {
    let all: Vec<f64> = tasks.iter().flatten().copied().collect();
    if all.is_empty() {
        return f64::NAN;
    }
    all.iter().filter(|&&s| s > tau).count() as f64 / all.len() as f64
}

/// Resamples each task's runs with replacement (one draw per run, task after
/// task, from `rng`), as rliable's `StratifiedBootstrap` does.
fn resample_tasks(tasks: &[Vec<f64>], rng: &mut ChaCha8Rng, out: &mut Vec<Vec<f64>>) {
    out.resize(tasks.len(), Vec::new());
    for (t, o) in tasks.iter().zip(out.iter_mut()) {
        o.clear();
        for _ in 0..t.len() {
            o.push(t[rng.random_range(0..t.len())]);
        }
    }
}

/// The 95% percentile intervals `(lo, hi)` of each component of `stat` over
/// `reps` stratified bootstrap resamples of `tasks` (runs resampled with
/// replacement within each task; rliable's `StratifiedBootstrap` with
/// `method='percentile'`). Every resample comes from one ChaCha8 stream of
/// `seed`, so the result is deterministic; with `reps = BOOTSTRAP_REPS` and a
/// single-valued `stat` of the pooled scores it draws exactly as
/// [`stratified_bootstrap_ci`]. Tasks must not be empty.
pub fn stratified_bootstrap(
    tasks: &[Vec<f64>],
    reps: usize,
    seed: u64,
    stat: impl Fn(&[Vec<f64>]) -> Vec<f64>,
) -> Vec<(f64, f64)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut sample = Vec::new();
    let mut draws: Vec<Vec<f64>> = Vec::new();
    for _ in 0..reps {
        resample_tasks(tasks, &mut rng, &mut sample);
        draws.push(stat(&sample));
    }
    intervals(draws)
}

/// The 95% percentile intervals of each component of `stat(x, y)` over `reps`
/// resamples in which the runs of `x` and of `y` are resampled independently
/// within each task (rliable's `StratifiedIndependentBootstrap`, as it computes
/// the probability of improvement's interval): each resample draws `x`'s runs,
/// then `y`'s, from one ChaCha8 stream of `seed`.
pub fn stratified_independent_bootstrap(
    x: &[Vec<f64>],
    y: &[Vec<f64>],
    reps: usize,
    seed: u64,
    stat: impl Fn(&[Vec<f64>], &[Vec<f64>]) -> Vec<f64>,
) -> Vec<(f64, f64)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut sx, mut sy) = (Vec::new(), Vec::new());
    let mut draws: Vec<Vec<f64>> = Vec::new();
    for _ in 0..reps {
        resample_tasks(x, &mut rng, &mut sx);
        resample_tasks(y, &mut rng, &mut sy);
        draws.push(stat(&sx, &sy));
    }
    intervals(draws)
}

/// Per component, the 2.5th and 97.5th percentiles of the draws.
fn intervals(draws: Vec<Vec<f64>>) -> Vec<(f64, f64)> {
    let k = draws.first().map_or(0, Vec::len);
    (0..k)
        .map(|i| {
            let mut v: Vec<f64> = draws.iter().map(|d| d[i]).collect();
            v.sort_by(|a, b| a.total_cmp(b));
            (percentile(&v, 2.5), percentile(&v, 97.5))
        })
        .collect()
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

    /// `(a, b)` equal to the last bit or both within 1e-12.
    fn check(got: f64, expected: f64) {
        assert!(close(got, expected), "got {got}, expected {expected}");
    }

    #[test]
    fn aggregates_follow_rliable_definitions() {
        // 3 runs x 2 tasks; rliable's matrix [[0.0, 1.0], [0.5, 1.0], [1.0, 0.4]]
        let tasks = vec![vec![0.0, 0.5, 1.0], vec![1.0, 1.0, 0.4]];
        // task means 0.5 and 0.8
        check(aggregate_mean(&tasks), 0.65);
        check(aggregate_median(&tasks), 0.65);
        // trim_mean of [0, 0.4, 0.5, 1, 1, 1] cuts 1 each end: mean(0.4, 0.5, 1, 1)
        check(aggregate_iqm(&tasks), 2.9 / 4.0);
        // 1 - mean of every score (none above 1)
        check(optimality_gap(&tasks, 1.0), 1.0 - 3.9 / 6.0);
        // scores above gamma are clipped: 0.5 - mean(0, 0.5, 0.5, 0.5, 0.5, 0.4)
        check(optimality_gap(&tasks, 0.5), 0.5 - 2.4 / 6.0);
        // an odd number of tasks: the middle task mean
        check(
            aggregate_median(&[vec![0.1], vec![0.9, 0.7], vec![0.2, 0.4]]),
            0.3,
        );
    }

    #[test]
    fn mann_whitney_u_counts_wins_and_half_ties() {
        // 3 > 1, 3 > 2, 2 > 1, 2 = 2 (half), 1 < both
        check(
            mann_whitney_u(&[1.0, 2.0, 3.0], &[1.0, 2.0]),
            1.0 + 0.5 + 0.5 + 2.0,
        );
        check(mann_whitney_u(&[5.0], &[1.0, 2.0]), 2.0);
        check(mann_whitney_u(&[0.0], &[1.0, 2.0]), 0.0);
    }

    #[test]
    fn probability_of_improvement_averages_per_task_u_over_nm() {
        // task 1: x = [1, 2, 3], y = [1, 2]: U = 4, n m = 6 -> 2/3
        // task 2: x = [0, 0, 0], y = [1, 1]: U = 0 -> 0
        let x = vec![vec![1.0, 2.0, 3.0], vec![0.0; 3]];
        let y = vec![vec![1.0, 2.0], vec![1.0; 2]];
        check(probability_of_improvement(&x, &y), (4.0 / 6.0 + 0.0) / 2.0);
        // the complement: task 1 U(y, x) = 2 -> 1/3, task 2 -> 1
        check(probability_of_improvement(&y, &x), (2.0 / 6.0 + 1.0) / 2.0);
        // identical runs: 0.5
        check(probability_of_improvement(&x, &x), 0.5);
    }

    #[test]
    fn score_distribution_is_the_share_strictly_above_tau() {
        let tasks = vec![vec![0.0, 0.5, 1.0], vec![1.0, 1.0, 0.4]];
        check(score_distribution(&tasks, 0.0), 5.0 / 6.0);
        check(score_distribution(&tasks, 0.4), 4.0 / 6.0);
        check(score_distribution(&tasks, 0.5), 3.0 / 6.0);
        check(score_distribution(&tasks, 1.0), 0.0);
    }

    #[test]
    fn stratified_bootstrap_draws_as_the_summary_s_interval() {
        let task: Vec<f64> = (0..20).map(|i| (i as f64 / 19.0).powi(3)).collect();
        let one = std::slice::from_ref(&task);
        let (lo, hi) = stratified_bootstrap_ci(one, iqm, 11);
        let v = stratified_bootstrap(one, BOOTSTRAP_REPS, 11, |t| vec![aggregate_iqm(t)]);
        assert_eq!(v, vec![(lo, hi)]);
    }

    #[test]
    fn stratified_bootstrap_intervals_contain_the_estimates_and_repeat() {
        let tasks = vec![
            (0..10).map(|i| f64::from(i) / 10.0).collect::<Vec<_>>(),
            (0..10).map(|i| f64::from(i * i) / 100.0).collect(),
        ];
        let stat =
            |t: &[Vec<f64>]| vec![aggregate_iqm(t), aggregate_mean(t), optimality_gap(t, 1.0)];
        let cis = stratified_bootstrap(&tasks, 500, 3, stat);
        for (point, (lo, hi)) in stat(&tasks).into_iter().zip(&cis) {
            assert!(*lo <= point && point <= *hi, "{lo} {point} {hi}");
            assert!(lo < hi);
        }
        assert_eq!(cis, stratified_bootstrap(&tasks, 500, 3, stat));
        assert_ne!(cis, stratified_bootstrap(&tasks, 500, 4, stat));
    }

    #[test]
    fn independent_bootstrap_of_poi_is_symmetric() {
        let x = vec![vec![0.9, 0.8, 0.7, 1.0], vec![0.5, 0.6, 0.4]];
        let y = vec![vec![0.6, 0.9, 0.5], vec![0.5, 0.3, 0.2, 0.1]];
        let both = |a: &[Vec<f64>], b: &[Vec<f64>]| {
            vec![
                probability_of_improvement(a, b),
                probability_of_improvement(b, a),
            ]
        };
        let cis = stratified_independent_bootstrap(&x, &y, 400, 5, both);
        // the same resamples: P(Y > X) = 1 - P(X > Y), so the intervals mirror
        check(cis[0].0 + cis[1].1, 1.0);
        check(cis[0].1 + cis[1].0, 1.0);
        let point = probability_of_improvement(&x, &y);
        assert!(cis[0].0 <= point && point <= cis[0].1, "{cis:?} {point}");
    }
}
