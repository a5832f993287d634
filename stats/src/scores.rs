//! The scores the statistics are computed from: one seed's score on one test
//! set ([`SetScore`]) and one test set's summary over seeds ([`SetSummary`]),
//! in the shape bench-suite stores them (seed files, `summary.json`).

use crate::{bootstrap_ci, iqm, mean_std};
use serde::{Deserialize, Serialize};

/// Seed of the bootstrap stream, fixed so that summaries are reproducible.
pub const BOOTSTRAP_SEED: u64 = 0x5EED;

/// Evaluation of one agent on one test set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SetScore {
    /// Share of starts from which the agent reached the target, 0..=1.
    pub success: f64,
    /// Mean steps of the successful episodes (the report's "steps"); NaN-free:
    /// `null` in JSON when no episode succeeded.
    pub steps_success: Option<f64>,
    /// Mean steps of all episodes, failures counted with their length.
    pub steps_all: f64,
    /// Number of starts.
    pub starts: usize,
}

impl SetScore {
    /// The score of a set's episodes, each given as (reached the target, steps).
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

/// Statistics of one test set over seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SetSummary {
    /// Mean over seeds of the per-seed success rate (the report's statistic).
    pub success_mean: f64,
    /// Population standard deviation over seeds of the per-seed success rate.
    pub success_std: f64,
    /// Interquartile mean over seeds of the per-seed success rate.
    pub success_iqm: f64,
    /// 95% percentile bootstrap interval (over this set's seeds) of the IQM, lower end.
    pub success_iqm_lo: f64,
    /// 95% percentile bootstrap interval (over this set's seeds) of the IQM, upper end.
    pub success_iqm_hi: f64,
    /// Mean over seeds of the mean steps of successful episodes (`null` if none).
    pub steps_mean: Option<f64>,
    /// Mean over seeds of the mean steps of all episodes.
    pub steps_all_mean: f64,
    /// Starts in the set.
    pub starts: usize,
}

impl SetSummary {
    /// The summary of one test set's per-seed scores, given in seed order (the
    /// bootstrap draws depend on it): mean and population std of the success,
    /// its IQM with a plain (one-stratum) bootstrap interval from a ChaCha8
    /// stream of [`BOOTSTRAP_SEED`], the mean over seeds of the mean steps of
    /// successful episodes (over the seeds with any; `None` when none had) and
    /// of all episodes, and the first seed's number of starts. NaN statistics
    /// and 0 starts for no scores.
    pub fn from_scores<'a>(scores: impl IntoIterator<Item = &'a SetScore>) -> SetSummary {
        let scores: Vec<&SetScore> = scores.into_iter().collect();
        let success: Vec<f64> = scores.iter().map(|s| s.success).collect();
        let (m, sd) = mean_std(&success);
        // one test set: a plain bootstrap over its runs (one stratum)
        let (lo, hi) = bootstrap_ci(&success, iqm, BOOTSTRAP_SEED);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stratified_bootstrap_ci;

    #[test]
    fn from_episodes_counts_successes_and_both_step_means() {
        let s =
            SetScore::from_episodes([(true, 10), (false, 50), (true, 20), (false, 40)].into_iter());
        assert_eq!(
            s,
            SetScore {
                success: 0.5,
                steps_success: Some(15.0),
                steps_all: 30.0,
                starts: 4,
            }
        );
        // no success: no step mean of successful episodes, failures still counted
        let none = SetScore::from_episodes([(false, 7), (false, 9)].into_iter());
        assert_eq!(
            (none.success, none.steps_success, none.steps_all),
            (0.0, None, 8.0)
        );
        // no episodes: zero, not NaN
        let empty = SetScore::from_episodes(std::iter::empty());
        assert_eq!(
            (empty.success, empty.steps_all, empty.starts),
            (0.0, 0.0, 0)
        );
    }

    fn score(success: f64, steps_success: Option<f64>, steps_all: f64) -> SetScore {
        SetScore {
            success,
            steps_success,
            steps_all,
            starts: 33,
        }
    }

    #[test]
    fn from_scores_summarises_the_seeds_with_the_seeded_bootstrap() {
        let scores: Vec<SetScore> = (0..7)
            .map(|i| {
                let ok = f64::from(i) / 8.0;
                score(
                    ok,
                    (i > 0).then(|| 30.0 + f64::from(i)),
                    100.0 - f64::from(i),
                )
            })
            .collect();
        let s = SetSummary::from_scores(&scores);
        let success: Vec<f64> = scores.iter().map(|s| s.success).collect();
        let (m, sd) = mean_std(&success);
        let (lo, hi) = stratified_bootstrap_ci(std::slice::from_ref(&success), iqm, 0x5EED);
        assert_eq!((s.success_mean, s.success_std), (m, sd));
        assert_eq!(s.success_iqm, iqm(&success));
        assert_eq!((s.success_iqm_lo, s.success_iqm_hi), (lo, hi));
        assert!(
            lo < s.success_iqm && s.success_iqm < hi,
            "{lo} {} {hi}",
            s.success_iqm
        );
        // steps of successful episodes: only the 6 seeds that had any (31..=36)
        assert_eq!(s.steps_mean, Some(33.5));
        assert_eq!(s.steps_all_mean, 97.0);
        assert_eq!(s.starts, 33);
        // references and owned scores give the same summary
        let refs: Vec<&SetScore> = scores.iter().collect();
        assert_eq!(SetSummary::from_scores(refs), s);
    }

    #[test]
    fn from_scores_depends_on_seed_order_only_through_the_bootstrap() {
        let scores: Vec<SetScore> = [3, 11, 7, 0, 9, 5, 12, 1, 8, 4, 10, 2]
            .into_iter()
            .map(|i| score(f64::from(i) / 12.0, Some(f64::from(40 - i)), 100.0))
            .collect();
        let s = SetSummary::from_scores(&scores);
        let mut reversed = scores.clone();
        reversed.reverse();
        let r = SetSummary::from_scores(&reversed);
        assert_eq!(s.success_iqm, r.success_iqm);
        assert_eq!(s.steps_mean, r.steps_mean);
        assert!((s.success_mean - r.success_mean).abs() < 1e-15);
        // the same seeds in another order resample other values
        assert_ne!(
            (s.success_iqm_lo, s.success_iqm_hi),
            (r.success_iqm_lo, r.success_iqm_hi)
        );
    }

    #[test]
    fn from_scores_of_no_seeds_is_nan_with_no_starts() {
        let s = SetSummary::from_scores(&[]);
        assert!(s.success_mean.is_nan() && s.success_std.is_nan() && s.success_iqm.is_nan());
        assert!(s.success_iqm_lo.is_nan() && s.success_iqm_hi.is_nan());
        assert!(s.steps_all_mean.is_nan());
        assert_eq!((s.steps_mean, s.starts), (None, 0));
    }
}
