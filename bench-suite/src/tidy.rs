//! Tidy tables of a run, one observation per row, for pandas and R.
//!
//! * `scores.csv` ([`ScoreRow`]): one row per (seed, test set, evaluation): every
//!   checkpoint of the learning curve and the final evaluation.
//! * `train.csv` ([`TrainRow`]): one row per block of training episodes (10 by
//!   default) and seed: success, episode length, largest |Q|, epsilon and the
//!   environment steps so far.
//!
//! Both are written with the `csv` crate, so a label or set name with a comma
//! or a quote is quoted, not split. Read them with
//! `pandas.read_csv("scores.csv")`; empty cells are missing values.

use crate::files::to_csv;
use crate::results::SeedResult;
use anyhow::Result;
use serde::Serialize;

/// One evaluation of one seed's network on one test set.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScoreRow {
    /// Agent label (preset name, file stem or experiment arm).
    pub agent: String,
    /// The run's seed.
    pub seed: u64,
    /// Test set name.
    pub test_set: String,
    /// Training episodes completed when evaluated.
    pub episode: u32,
    /// Environment steps of training completed when evaluated (from the
    /// per-block episode lengths; exact).
    pub env_steps: u64,
    /// True for the final evaluation, false for a checkpoint of the curve.
    #[serde(rename = "final")]
    pub is_final: bool,
    /// Share of the set's starts from which the agent reached the target, 0..=1.
    pub success: f64,
    /// Mean length of the successful episodes, steps (empty when none succeeded).
    pub steps_success: Option<f64>,
    /// Mean length of all episodes, steps.
    pub steps_all: f64,
    /// Starts in the set.
    pub starts: usize,
    /// True when the run stopped early because its Q-values diverged.
    pub diverged: bool,
}

/// One block of training episodes of one seed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrainRow {
    /// Agent label.
    pub agent: String,
    /// The run's seed.
    pub seed: u64,
    /// Training episodes completed at the end of the block.
    pub episode: u32,
    /// Episodes in the block.
    pub episodes_in_block: u32,
    /// Share of the block's training episodes that reached the target, 0..=1.
    pub success: f64,
    /// Mean length of the block's training episodes, steps.
    pub steps_mean: f64,
    /// Largest |Q| the agent computed in the block.
    pub max_q: f64,
    /// Exploration rate of the block's last episode (the config's schedule;
    /// 0 for the actor-critic, which explores by sampling its policy).
    pub epsilon: f32,
    /// Environment steps of training completed at the end of the block.
    pub env_steps: u64,
    /// Learning steps in the block (empty for runs stored before this column).
    pub learn_steps: Option<u64>,
    /// Mean TD loss (without the L2 term) over the block's learning steps
    /// (empty without any, or for runs stored before this column).
    pub loss: Option<f64>,
    /// Mean absolute TD error `|Q(s, a) - y|` over the block's learning steps.
    pub td_abs: Option<f64>,
    /// Environment steps per second of wall time, the run's mean (its
    /// `env_steps / wall_s`; per-block times are not recorded, so that seed
    /// files stay identical across machines but for `wall_s`).
    pub run_steps_per_s: f64,
}

/// Environment steps after each block of `r`'s training curve (cumulative
/// sums of block length x mean episode length, rounded: each mean is a whole
/// number of steps divided by the block's episodes).
fn steps_after_blocks(r: &SeedResult) -> Vec<(u32, u64)> {
    let block = r.train.block.max(1);
    let mut done = 0u32;
    let mut steps = 0f64;
    r.train
        .steps
        .iter()
        .map(|&mean| {
            let n = block.min(r.episodes.saturating_sub(done)).max(1);
            done += n;
            steps += (mean * f64::from(n)).round();
            (done, steps as u64)
        })
        .collect()
}

/// Environment steps after `episode` training episodes, if a block ends there.
fn steps_at(blocks: &[(u32, u64)], episode: u32) -> Option<u64> {
    blocks.iter().find(|(e, _)| *e == episode).map(|(_, s)| *s)
}

/// The rows of `scores.csv` for `results` (in seed order), with the final
/// evaluation's environment steps taken from the run itself.
pub fn score_rows(agent: &str, results: &[SeedResult]) -> Vec<ScoreRow> {
    let mut rows = Vec::new();
    for r in results {
        let blocks = steps_after_blocks(r);
        let row =
            |set: &str, episode: u32, env_steps: u64, is_final, s: &crate::results::SetScore| {
                ScoreRow {
                    agent: agent.to_string(),
                    seed: r.seed,
                    test_set: set.to_string(),
                    episode,
                    env_steps,
                    is_final,
                    success: s.success,
                    steps_success: s.steps_success,
                    steps_all: s.steps_all,
                    starts: s.starts,
                    diverged: r.diverged,
                }
            };
        for c in &r.curve {
            let steps = steps_at(&blocks, c.episode).unwrap_or(0);
            for (set, s) in &c.sets {
                rows.push(row(set, c.episode, steps, false, s));
            }
        }
        for (set, s) in &r.final_scores {
            rows.push(row(set, r.episodes, r.env_steps, true, s));
        }
    }
    rows
}

/// The rows of `train.csv` for `results` (in seed order); `epsilon_at(e)` is
/// the exploration rate of episode `e` (0-based) under the run's config.
pub fn train_rows(
    agent: &str,
    results: &[SeedResult],
    epsilon_at: impl Fn(u32) -> f32,
) -> Vec<TrainRow> {
    let mut rows = Vec::new();
    for r in results {
        let blocks = steps_after_blocks(r);
        let mut start = 0u32;
        for (i, &(episode, env_steps)) in blocks.iter().enumerate() {
            rows.push(TrainRow {
                agent: agent.to_string(),
                seed: r.seed,
                episode,
                episodes_in_block: episode - start,
                success: r.train.success.get(i).copied().unwrap_or(f64::NAN),
                steps_mean: r.train.steps[i],
                max_q: r.train.max_q.get(i).copied().unwrap_or(f64::NAN),
                epsilon: epsilon_at(episode.saturating_sub(1)),
                env_steps,
                learn_steps: r.train.learn_steps.get(i).copied(),
                loss: r.train.loss.get(i).copied().flatten(),
                td_abs: r.train.td_abs.get(i).copied().flatten(),
                run_steps_per_s: r.env_steps as f64 / r.wall_s,
            });
            start = episode;
        }
    }
    rows
}

/// `scores.csv` of an experiment: the rows of every arm's run folder, in arm
/// order, each named as given (its `agent` column).
pub fn experiment_scores<'a>(
    arms: impl Iterator<Item = (String, &'a std::path::Path)>,
) -> Result<Vec<u8>> {
    let mut rows = Vec::new();
    for (name, dir) in arms {
        rows.extend(score_rows(&name, &crate::seed_files::read_seeds(dir)?));
    }
    to_csv(&rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::{tests::seed, CurvePoint, TrainCurve};

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig {
            cases: std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(300),
            failure_persistence: None,
            ..Default::default()
        })]

        /// A seed file with fields replaced (numbers by edge values, any field
        /// by another JSON type) parses or is refused, never panics; an
        /// accepted one summarises, prints and becomes tidy rows.
        #[test]
        fn edited_seed_files_parse_or_are_refused(
            edits in proptest::collection::vec((0usize..64, 0usize..64, 0usize..9), 1..5),
        ) {
            use serde_json::Value;
            let mut r = seed(3, 0.5, Some(12.0));
            r.curve.push(CurvePoint { episode: 100, env_steps: None, sets: r.final_scores.clone() });
            let mut v = serde_json::to_value(&r).unwrap();
            for (k1, k2, which) in edits {
                let new = [
                    Value::Null, Value::from(-1), Value::from(1e300), Value::from(u64::MAX),
                    Value::from("x"), Value::from(vec![1, 2]), Value::Bool(true),
                    Value::from(0.0), serde_json::json!({}),
                ][which].clone();
                let obj = v.as_object_mut().unwrap();
                let key = obj.keys().nth(k1 % obj.len()).unwrap().clone();
                let field = obj.get_mut(&key).unwrap();
                match field.as_object_mut() {
                    Some(inner) if !inner.is_empty() => {
                        let k = inner.keys().nth(k2 % inner.len()).unwrap().clone();
                        inner.insert(k, new);
                    }
                    _ => *field = new,
                }
            }
            match serde_json::from_str::<SeedResult>(&v.to_string()) {
                Err(e) => proptest::prop_assert!(!e.to_string().contains('\n')),
                Ok(r) => {
                    let s = crate::results::Summary::new("x", std::slice::from_ref(&r));
                    let _ = s.to_markdown();
                    s.to_csv().unwrap();
                    to_csv(&score_rows("x", &[r])).unwrap();
                }
            }
        }
    }

    /// A seed of 25 episodes in blocks of 10 (the last one of 5) with a
    /// checkpoint at episode 20.
    fn run() -> SeedResult {
        let mut r = seed(7, 0.5, Some(40.0));
        r.episodes = 25;
        r.train = TrainCurve {
            block: 10,
            success: vec![0.0, 0.5, 1.0],
            steps: vec![50.0, 12.5, 4.2],
            max_q: vec![0.1, 0.5, 0.9],
            loss: vec![None, Some(0.25), Some(0.5)],
            td_abs: vec![None, Some(0.4), Some(0.6)],
            learn_steps: vec![0, 100, 21],
        };
        r.env_steps = 500 + 125 + 21;
        r.curve = vec![CurvePoint {
            episode: 20,
            env_steps: None,
            sets: r.final_scores.clone(),
        }];
        r
    }

    #[test]
    fn environment_steps_at_each_block_sum_the_episode_lengths() {
        // the rate is asked for the block's last episode (0-based)
        let rows = train_rows("best", &[run()], |e| e as f32);
        let got: Vec<(u32, u32, u64, f32)> = rows
            .iter()
            .map(|r| (r.episode, r.episodes_in_block, r.env_steps, r.epsilon))
            .collect();
        assert_eq!(
            got,
            [(10, 10, 500, 9.0), (20, 10, 625, 19.0), (25, 5, 646, 24.0)]
        );
        // the last block ends where the run's own count does
        assert_eq!(rows.last().unwrap().env_steps, run().env_steps);
        // the learning scalars per block, empty for a block without learning
        let got: Vec<(Option<u64>, Option<f64>, Option<f64>)> = rows
            .iter()
            .map(|r| (r.learn_steps, r.loss, r.td_abs))
            .collect();
        assert_eq!(
            got,
            [
                (Some(0), None, None),
                (Some(100), Some(0.25), Some(0.4)),
                (Some(21), Some(0.5), Some(0.6))
            ]
        );
        // the run's mean speed: 646 steps in 1.5 s
        assert!(rows.iter().all(|r| r.run_steps_per_s == 646.0 / 1.5));
    }

    /// Seed files stored before the learning scalars existed still give rows,
    /// with those cells empty.
    #[test]
    fn old_seed_files_without_learning_scalars_give_empty_cells() {
        let mut r = run();
        r.train.loss.clear();
        r.train.td_abs.clear();
        r.train.learn_steps.clear();
        // empty, the fields are left out: an old file's text round-trips
        let old = serde_json::to_string(&r).unwrap();
        assert!(!old.contains("td_abs"), "{old}");
        let back: SeedResult = serde_json::from_str(&old).unwrap();
        assert_eq!(serde_json::to_string(&back).unwrap(), old);
        let rows = train_rows("best", &[back], |_| 0.1);
        assert!(rows
            .iter()
            .all(|r| r.loss.is_none() && r.learn_steps.is_none()));
        let csv = String::from_utf8(to_csv(&rows).unwrap()).unwrap();
        assert!(csv
            .lines()
            .next()
            .unwrap()
            .contains("learn_steps,loss,td_abs,run_steps_per_s"));
    }

    #[test]
    fn scores_have_a_row_per_checkpoint_and_set_then_the_final_one() {
        let rows = score_rows("best", &[run()]);
        let got: Vec<(u32, u64, bool)> = rows
            .iter()
            .map(|r| (r.episode, r.env_steps, r.is_final))
            .collect();
        assert_eq!(got, [(20, 625, false), (25, 646, true)]);
        assert!(rows.iter().all(|r| r.test_set == "standard" && r.seed == 7));
    }

    #[test]
    fn a_label_with_a_comma_or_quote_stays_one_cell() {
        let label = "l2 1e-4, \"fast\"";
        let bytes = to_csv(&score_rows(label, &[run()])).unwrap();
        let mut rd = csv::Reader::from_reader(bytes.as_slice());
        let header = rd.headers().unwrap().clone();
        assert_eq!(header.get(0), Some("agent"));
        assert_eq!(header.get(5), Some("final"));
        for rec in rd.records() {
            let rec = rec.unwrap();
            assert_eq!(rec.len(), header.len());
            assert_eq!(rec.get(0), Some(label));
        }
        // no success in a set: an empty cell, not "null" or "NaN"
        let mut r = run();
        r.final_scores.get_mut("standard").unwrap().steps_success = None;
        let text = String::from_utf8(to_csv(&score_rows("a", &[r])).unwrap()).unwrap();
        assert!(text.lines().last().unwrap().contains(",,"), "{text}");
    }
}
