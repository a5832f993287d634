//! `bench-suite compare`: rliable-style comparison of run folders (Agarwal et
//! al. 2021, "Deep RL at the edge of the statistical precipice").
//!
//! Each run folder is one algorithm; its runs are its seeds and its tasks are
//! its test sets (`standard`, `corner`, `above`, `below` for the static world;
//! the held-out set of a random kind). The score of a (run, task) is the seed's
//! final success rate on that set. Over that score matrix this module computes,
//! with the definitions of rliable (see [`crate::stats`]):
//!
//! * per folder, the IQM, mean, median and optimality gap (`gamma` = 1) with
//!   95% stratified bootstrap intervals (runs resampled within each task), as
//!   rliable's `aggregate_func` reports them;
//! * for every ordered pair of folders, the probability of improvement P(X > Y)
//!   with its 95% interval (X's and Y's runs resampled independently within
//!   each task);
//! * per folder, the performance profile (the share of run x task scores above
//!   `tau`, for `tau` = 0, 0.01, ..., 1) with its 95% band
//!   ([`crate::compare_plot`] draws it, and the probability of improvement);
//! * per set, the steps of the successful episodes of each folder and their
//!   ratio to the set's oracle steps, and the difference of every pair
//!   ([`crate::compare_steps`]; [`crate::compare_plot::steps`] draws success
//!   against steps).
//!
//! Every bootstrap starts from the ChaCha8 stream of the `--seed` (default 0):
//! a folder's intervals, and a pair's, do not depend on the other folders nor
//! on the order they are given in (a pair is resampled in the order of its
//! folders' config sha256, then path).
//! [`Comparison`] is a pure function of the loaded folders, the sets, their
//! oracle steps, the number of resamples and the seed; [`crate::compare_output::run`] reads the folders, prints the
//! tables and writes the files.

use crate::arm::RunConfig;
use crate::compare_steps::{set_steps, Folder, Goal, SetSteps};
pub use crate::estimate::Estimate;
use crate::seed_files::read_seeds;
use anyhow::{Context, Result};
use pathsearch_stats::{
    aggregate_iqm, aggregate_mean, aggregate_median, optimality_gap, probability_of_improvement,
    score_distribution, stratified_bootstrap, stratified_independent_bootstrap,
};
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::Path;

/// The test set left out of the default sets: a generalization run's own
/// training worlds, not a test.
const TRAIN_WORLDS_SET: &str = "train-worlds";
/// The optimality gap's threshold (success rates are at most 1).
pub const GAMMA: f64 = 1.0;
/// Coverage of every interval.
pub const CONFIDENCE: f64 = 0.95;
/// Number of steps of the profile's `tau` grid over [0, 1].
const TAU_STEPS: u32 = 100;
/// At most this many folders: one Okabe-Ito colour each in the figure.
pub const MAX_INPUTS: usize = 8;

/// What is wrong with the input of a comparison.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CompareError {
    /// The folder has no `config.json`.
    #[error("{0} is not a bench-suite run folder (no config.json); pass folders written by `bench-suite run` or an experiment")]
    NotARunFolder(String),
    /// The folder has a config but no finished seed.
    #[error("{0} holds no finished seed; let its run finish (rerun `bench-suite run` with the same --out) or leave it out")]
    NoSeeds(String),
    /// A folder was given twice.
    #[error("{0} is given twice; name each run folder once")]
    Duplicate(String),
    /// More folders than colours.
    #[error("{0} run folders given; compare takes at most {MAX_INPUTS} (one colour each), so split the comparison")]
    TooMany(usize),
    /// The folders share no test set.
    #[error("the run folders share no test set ({0}); compare runs scored on the same sets, or add a common --testset to their runs")]
    NoCommonSet(String),
    /// A set asked for with `--sets` is missing in a folder.
    #[error("test set '{set}' is not in {dir} (it has {has}); pick --sets from the sets every folder has: {common}")]
    SetMissing {
        /// The set asked for.
        set: String,
        /// The folder without it.
        dir: String,
        /// The folder's sets.
        has: String,
        /// The sets every folder has.
        common: String,
    },
    /// A set named twice in `--sets`.
    #[error("--sets names '{0}' twice; name each test set once")]
    SetTwice(String),
    /// A seed without a final score on a set.
    #[error("{dir}: seed {seed} has no final score on '{set}'; rerun that seed or leave the set out with --sets")]
    MissingScore {
        /// The folder.
        dir: String,
        /// The seed.
        seed: u64,
        /// The set.
        set: String,
    },
    /// No resamples asked for.
    #[error("--reps must be at least 1 (rliable's intervals use 2000 for profiles)")]
    NoReps,
}

/// One run folder, read.
#[derive(Clone, Debug, PartialEq)]
pub struct Input {
    /// The folder as given on the command line.
    pub dir: String,
    /// The run's agent label (its `config.json`'s `agent`).
    pub agent: String,
    /// sha256 of its `config.json`, hex.
    pub config_sha256: String,
    /// Training episodes of its config.
    pub episodes: u32,
    /// Its test sets: name and sha256 of their JSON, in the config's order, then
    /// any other set its seeds were scored on (sha256 empty).
    pub sets: Vec<(String, String)>,
    /// Its seeds, ascending.
    pub seeds: Vec<u64>,
    /// Final success rate (0..=1) per set name, one value per seed, in `seeds` order;
    /// only sets that every seed has.
    pub scores: BTreeMap<String, Vec<f64>>,
    /// Mean steps of the successful episodes per set of `scores`, one value
    /// per seed in the order of `scores` (`None` for a seed with no success
    /// on the set).
    pub steps: BTreeMap<String, Vec<Option<f64>>>,
    /// The sets of `sets` that some seed has no final score on, with that seed.
    pub missing: BTreeMap<String, u64>,
    /// Learning curve per set of `scores` ([`Input::read`]): the checkpoints
    /// every seed was scored at, then the final scores when the last
    /// checkpoint is before the end; empty for a run without checkpoints.
    pub curves: BTreeMap<String, Vec<CurveCheckpoint>>,
}

/// One point of an [`Input`]'s learning curve on a set, over its seeds.
#[derive(Clone, Debug, PartialEq)]
pub struct CurveCheckpoint {
    /// Episodes trained.
    pub episode: u32,
    /// Environment steps trained, the mean over the seeds; `None` where a seed
    /// did not record them (seed files from before they were, reference
    /// policies).
    pub env_steps: Option<f64>,
    /// Success rate (0..=1) per seed, in the order of [`Input::scores`].
    pub success: Vec<f64>,
}

#[cfg(test)]
impl CurveCheckpoint {
    /// The point of `success` per seed at `episode` and `env_steps`.
    pub(crate) fn at(episode: u32, env_steps: Option<f64>, success: &[f64]) -> CurveCheckpoint {
        CurveCheckpoint {
            episode,
            env_steps,
            success: success.to_vec(),
        }
    }
}

impl Input {
    /// Reads a run folder: its `config.json` and its seeds (through
    /// [`read_seeds`], so every layout that function reads).
    pub fn read(dir: &Path) -> Result<Input> {
        let shown = dir.display().to_string();
        let cfg = dir.join("config.json");
        if !cfg.is_file() {
            return Err(CompareError::NotARunFolder(shown).into());
        }
        let bytes =
            std::fs::read(&cfg).with_context(|| format!("cannot read {}", cfg.display()))?;
        let rc: RunConfig = serde_json::from_slice(&bytes)
            .with_context(|| format!("{} is not a bench-suite run config", cfg.display()))?;
        let results = read_seeds(dir)?;
        if results.is_empty() {
            return Err(CompareError::NoSeeds(shown).into());
        }
        let mut seeds: Vec<u64> = results.iter().map(|r| r.seed).collect();
        seeds.sort_unstable();
        // the config's sets, then any other a seed holds (the training-world set)
        let mut sets = rc.test_sets.clone();
        for r in &results {
            for name in r.final_scores.keys() {
                if !sets.iter().any(|(n, _)| n == name) {
                    sets.push((name.clone(), String::new()));
                }
            }
        }
        let mut scores = BTreeMap::new();
        let mut steps = BTreeMap::new();
        let mut missing = BTreeMap::new();
        for (set, _) in &sets {
            match results.iter().find(|r| !r.final_scores.contains_key(set)) {
                Some(r) => {
                    missing.insert(set.clone(), r.seed);
                }
                None => {
                    let v = results
                        .iter()
                        .map(|r| r.final_scores[set].success)
                        .collect();
                    scores.insert(set.clone(), v);
                    let s = results
                        .iter()
                        .map(|r| r.final_scores[set].steps_success)
                        .collect();
                    steps.insert(set.clone(), s);
                }
            }
        }
        let curves = scores
            .keys()
            .map(|set| (set.clone(), curve_of(&results, set)))
            .collect();
        Ok(Input {
            dir: shown,
            agent: rc.agent,
            config_sha256: hex(&Sha256::digest(&bytes)),
            episodes: rc.config.episodes,
            sets,
            seeds,
            scores,
            steps,
            missing,
            curves,
        })
    }

    /// The score matrix over `sets`, one vector of per-seed scores per set.
    fn tasks(&self, sets: &[String]) -> Vec<Vec<f64>> {
        sets.iter().map(|s| self.scores[s].clone()).collect()
    }
}

/// The learning curve of `results` (every seed has a final score on `set`)
/// on `set`: the checkpoints at which every seed was scored on it, in episode
/// order, then the final scores (at the mean of the seeds' episodes and
/// environment steps) when those are after the last checkpoint. No
/// checkpoint, no curve.
fn curve_of(results: &[crate::results::SeedResult], set: &str) -> Vec<CurveCheckpoint> {
    let at = |r: &crate::results::SeedResult, e: u32| {
        r.curve
            .iter()
            .find(|c| c.episode == e)
            .and_then(|c| c.sets.get(set).map(|s| (s.success, c.env_steps)))
    };
    let Some(first) = results.first() else {
        return Vec::new();
    };
    let mut curve: Vec<CurveCheckpoint> = first
        .curve
        .iter()
        .filter_map(|c| {
            let points: Option<Vec<(f64, Option<u64>)>> =
                results.iter().map(|r| at(r, c.episode)).collect();
            let points = points?;
            let steps: Option<Vec<u64>> = points.iter().map(|p| p.1).collect();
            Some(CurveCheckpoint {
                episode: c.episode,
                env_steps: steps.map(|v| v.iter().sum::<u64>() as f64 / v.len() as f64),
                success: points.iter().map(|p| p.0).collect(),
            })
        })
        .collect();
    curve.sort_by_key(|c| c.episode);
    curve.dedup_by_key(|c| c.episode);
    let n = results.len() as f64;
    let end = (results.iter().map(|r| f64::from(r.episodes)).sum::<f64>() / n).round() as u32;
    if curve.last().is_some_and(|c| c.episode < end) {
        let last_steps = curve.last().and_then(|c| c.env_steps);
        curve.push(CurveCheckpoint {
            episode: end,
            // the final point in steps only where the checkpoints have them
            env_steps: last_steps
                .map(|_| results.iter().map(|r| r.env_steps as f64).sum::<f64>() / n),
            success: results
                .iter()
                .map(|r| r.final_scores[set].success)
                .collect(),
        });
    }
    curve
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The tasks of a comparison and the warnings about it: `requested` (from
/// `--sets`) when given, each in every input; otherwise every set all inputs
/// share except `train-worlds`, in the first input's order. Every seed of every
/// input must have a final score on each chosen set.
pub fn select_sets(inputs: &[Input], requested: &[String]) -> Result<(Vec<String>, Vec<String>)> {
    let mut warnings = Vec::new();
    let has = |i: &Input, n: &str| i.sets.iter().any(|(s, _)| s == n);
    let common: Vec<String> = inputs[0]
        .sets
        .iter()
        .map(|(n, _)| n.clone())
        .filter(|n| inputs.iter().all(|i| has(i, n)))
        .collect();
    let sets = if requested.is_empty() {
        let sets: Vec<String> = common
            .iter()
            .filter(|n| *n != TRAIN_WORLDS_SET)
            .cloned()
            .collect();
        if sets.is_empty() {
            let each: Vec<String> = inputs
                .iter()
                .map(|i| format!("{}: {}", i.dir, set_names(i)))
                .collect();
            return Err(CompareError::NoCommonSet(each.join("; ")).into());
        }
        let mut left_out: Vec<String> = inputs
            .iter()
            .flat_map(|i| i.sets.iter().map(|(n, _)| n))
            .filter(|n| !common.contains(n))
            .cloned()
            .collect();
        left_out.sort();
        left_out.dedup();
        if !left_out.is_empty() {
            warnings.push(format!(
                "test sets {} are not in every folder and are left out",
                left_out.join(", ")
            ));
        }
        sets
    } else {
        for (k, s) in requested.iter().enumerate() {
            if requested[..k].contains(s) {
                return Err(CompareError::SetTwice(s.clone()).into());
            }
            if let Some(i) = inputs.iter().find(|i| !has(i, s)) {
                return Err(CompareError::SetMissing {
                    set: s.clone(),
                    dir: i.dir.clone(),
                    has: set_names(i),
                    common: if common.is_empty() {
                        "none".into()
                    } else {
                        common.join(", ")
                    },
                }
                .into());
            }
        }
        requested.to_vec()
    };
    for set in &sets {
        for i in inputs {
            if let Some(&seed) = i.missing.get(set) {
                return Err(CompareError::MissingScore {
                    dir: i.dir.clone(),
                    seed,
                    set: set.clone(),
                }
                .into());
            }
        }
    }
    for set in &sets {
        let mut shas: Vec<(&str, &str)> = inputs
            .iter()
            .filter_map(|i| {
                i.sets
                    .iter()
                    .find(|(n, _)| n == set)
                    .map(|(_, h)| (i.dir.as_str(), h.as_str()))
            })
            .filter(|(_, h)| !h.is_empty())
            .collect();
        shas.dedup_by_key(|(_, h)| *h);
        if shas.len() > 1 {
            warnings.push(format!(
                "test set '{set}' differs between {} and {} (another sha256): its scores are not comparable",
                shas[0].0, shas[1].0
            ));
        }
    }
    let mut episodes: Vec<u32> = inputs.iter().map(|i| i.episodes).collect();
    episodes.sort_unstable();
    episodes.dedup();
    if episodes.len() > 1 {
        let each: Vec<String> = inputs
            .iter()
            .map(|i| format!("{} {}", i.dir, i.episodes))
            .collect();
        warnings.push(format!(
            "the runs trained for different numbers of episodes ({}): their scores are not comparable",
            each.join(", ")
        ));
    }
    Ok((sets, warnings))
}

fn set_names(i: &Input) -> String {
    let v: Vec<&str> = i.sets.iter().map(|(n, _)| n.as_str()).collect();
    if v.is_empty() {
        "no test set".into()
    } else {
        v.join(", ")
    }
}

/// The oracle steps of each of `sets` that is known
/// ([`crate::compare_steps::oracle_steps`]), by the sha256 the first input
/// having that set records.
pub fn oracles(inputs: &[Input], sets: &[String]) -> BTreeMap<String, f64> {
    sets.iter()
        .filter_map(|set| {
            let sha = inputs.iter().find_map(|i| {
                i.sets
                    .iter()
                    .find(|(n, h)| n == set && !h.is_empty())
                    .map(|(_, h)| h.clone())
            })?;
            crate::compare_steps::oracle_steps(set, &sha).map(|o| (set.clone(), o))
        })
        .collect()
}

/// Labels for the inputs: the agent label, with the folder's name added where
/// two inputs share a label, and the whole path where that is not enough.
pub fn labels(inputs: &[Input]) -> Vec<String> {
    let count = |v: &[String], s: &String| v.iter().filter(|x| *x == s).count();
    let agents: Vec<String> = inputs.iter().map(|i| i.agent.clone()).collect();
    let with_folder: Vec<String> = inputs
        .iter()
        .map(|i| {
            let folder = Path::new(&i.dir)
                .file_name()
                .map_or(i.dir.clone(), |f| f.to_string_lossy().into_owned());
            format!("{} ({folder})", i.agent)
        })
        .collect();
    inputs
        .iter()
        .enumerate()
        .map(|(k, i)| {
            if count(&agents, &agents[k]) == 1 {
                agents[k].clone()
            } else if count(&with_folder, &with_folder[k]) == 1 {
                with_folder[k].clone()
            } else {
                format!("{} ({})", i.agent, i.dir)
            }
        })
        .collect()
}

/// One input as the comparison records it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InputRecord {
    /// The label used in the tables and the figure.
    pub label: String,
    /// The folder as given.
    pub dir: String,
    /// The run's agent label.
    pub agent: String,
    /// sha256 of the folder's `config.json`.
    pub config_sha256: String,
    /// Training episodes of its config.
    pub episodes: u32,
    /// Its seeds (the runs), ascending.
    pub seeds: Vec<u64>,
    /// Final success rate per compared set, one value per seed in `seeds` order.
    pub scores: BTreeMap<String, Vec<f64>>,
}

/// The aggregate metrics of one input.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Aggregates {
    /// The input's label.
    pub label: String,
    /// Interquartile mean of every run x task score.
    pub iqm: Estimate,
    /// Mean over tasks of the task means.
    pub mean: Estimate,
    /// Median over tasks of the task means.
    pub median: Estimate,
    /// `GAMMA - mean(min(score, GAMMA))`: lower is better.
    pub optimality_gap: Estimate,
    /// Runs (seeds).
    pub runs: usize,
    /// Tasks (test sets).
    pub tasks: usize,
}

/// P(X > Y) for one ordered pair.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Improvement {
    /// X's label.
    pub x: String,
    /// Y's label.
    pub y: String,
    /// P(X > Y) with its interval.
    #[serde(flatten)]
    pub p: Estimate,
}

/// One input's performance profile.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Profile {
    /// The input's label.
    pub label: String,
    /// Share of run x task scores above each `tau` of [`Comparison::taus`].
    pub fraction: Vec<f64>,
    /// Lower end of the 95% band at each `tau`.
    pub lo: Vec<f64>,
    /// Upper end of the 95% band at each `tau`.
    pub hi: Vec<f64>,
}

/// Everything a comparison computes (`compare.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// What the scores are.
    pub score: &'static str,
    /// The inputs, in the order given.
    pub inputs: Vec<InputRecord>,
    /// The tasks: test set names, in this order.
    pub sets: Vec<String>,
    /// Bootstrap resamples per interval.
    pub reps: usize,
    /// Seed of the ChaCha8 stream every bootstrap starts from.
    pub seed: u64,
    /// Coverage of the intervals.
    pub confidence: f64,
    /// Threshold of the optimality gap.
    pub gamma: f64,
    /// Aggregates per input, in input order.
    pub aggregates: Vec<Aggregates>,
    /// P(X > Y) for every ordered pair of distinct inputs (X in input order, then Y).
    pub probability_of_improvement: Vec<Improvement>,
    /// The profile's thresholds: 0, 0.01, ..., 1.
    pub taus: Vec<f64>,
    /// Profiles per input, in input order.
    pub profiles: Vec<Profile>,
    /// The steps of the successful episodes, per set in `sets` order
    /// ([`crate::compare_steps`]).
    pub steps: Vec<SetSteps>,
    /// The goal the steps tables check and the steps figures draw, if given
    /// (`--goal`).
    pub goal: Option<Goal>,
}

/// The statistics bootstrapped together for one input: median, IQM, mean,
/// optimality gap (rliable's `aggregate_func` order), then the profile.
fn input_stats(tasks: &[Vec<f64>], taus: &[f64]) -> Vec<f64> {
    let mut v = vec![
        aggregate_median(tasks),
        aggregate_iqm(tasks),
        aggregate_mean(tasks),
        optimality_gap(tasks, GAMMA),
    ];
    v.extend(taus.iter().map(|&t| score_distribution(tasks, t)));
    v
}

impl Comparison {
    /// Compares `inputs` over `sets` (each in every input) with `reps` bootstrap
    /// resamples from `seed`; `oracle` holds the oracle steps of the sets
    /// whose steps are also given as a ratio ([`oracles`]).
    pub fn new(
        inputs: &[Input],
        sets: &[String],
        oracle: &BTreeMap<String, f64>,
        reps: usize,
        seed: u64,
    ) -> Result<Comparison> {
        if reps == 0 {
            return Err(CompareError::NoReps.into());
        }
        let labels = labels(inputs);
        let taus: Vec<f64> = (0..=TAU_STEPS)
            .map(|i| f64::from(i) / f64::from(TAU_STEPS))
            .collect();
        let matrices: Vec<Vec<Vec<f64>>> = inputs.iter().map(|i| i.tasks(sets)).collect();
        let mut aggregates = Vec::new();
        let mut profiles = Vec::new();
        for (label, tasks) in labels.iter().zip(&matrices) {
            let point = input_stats(tasks, &taus);
            let ci = stratified_bootstrap(tasks, reps, seed, |t| input_stats(t, &taus));
            let e = |k: usize| Estimate::new(point[k], ci[k]);
            aggregates.push(Aggregates {
                label: label.clone(),
                median: e(0),
                iqm: e(1),
                mean: e(2),
                optimality_gap: e(3),
                runs: tasks.first().map_or(0, Vec::len),
                tasks: tasks.len(),
            });
            profiles.push(Profile {
                label: label.clone(),
                fraction: point[4..].to_vec(),
                lo: ci[4..].iter().map(|c| c.0).collect(),
                hi: ci[4..].iter().map(|c| c.1).collect(),
            });
        }
        // both orders of a pair from the same resamples, so P(X > Y) + P(Y > X) = 1
        let n = inputs.len();
        let mut poi = vec![vec![None; n]; n];
        for a in 0..n {
            for b in a + 1..n {
                // resampled in a fixed order of the two folders, so that a pair's
                // interval does not depend on the order they were given in
                let key = |i: &Input| (i.config_sha256.clone(), i.dir.clone());
                let (a, b) = if key(&inputs[a]) <= key(&inputs[b]) {
                    (a, b)
                } else {
                    (b, a)
                };
                let (x, y) = (&matrices[a], &matrices[b]);
                let both = |x: &[Vec<f64>], y: &[Vec<f64>]| {
                    vec![
                        probability_of_improvement(x, y),
                        probability_of_improvement(y, x),
                    ]
                };
                let point = both(x, y);
                let ci = stratified_independent_bootstrap(x, y, reps, seed, both);
                poi[a][b] = Some(Estimate::new(point[0], ci[0]));
                poi[b][a] = Some(Estimate::new(point[1], ci[1]));
            }
        }
        let mut probability_of_improvement = Vec::new();
        for (a, row) in poi.iter().enumerate() {
            for (b, p) in row.iter().enumerate() {
                if let Some(p) = p {
                    probability_of_improvement.push(Improvement {
                        x: labels[a].clone(),
                        y: labels[b].clone(),
                        p: *p,
                    });
                }
            }
        }
        Ok(Comparison {
            score: "final success rate per (seed, test set)",
            inputs: inputs
                .iter()
                .zip(&labels)
                .map(|(i, l)| InputRecord {
                    label: l.clone(),
                    dir: i.dir.clone(),
                    agent: i.agent.clone(),
                    config_sha256: i.config_sha256.clone(),
                    episodes: i.episodes,
                    seeds: i.seeds.clone(),
                    scores: sets
                        .iter()
                        .map(|s| (s.clone(), i.scores[s].clone()))
                        .collect(),
                })
                .collect(),
            sets: sets.to_vec(),
            reps,
            seed,
            confidence: CONFIDENCE,
            gamma: GAMMA,
            aggregates,
            probability_of_improvement,
            taus,
            profiles,
            steps: sets
                .iter()
                .map(|s| {
                    let folders: Vec<Folder<'_>> = inputs
                        .iter()
                        .zip(&labels)
                        .map(|(i, label)| Folder {
                            label,
                            key: (&i.config_sha256, &i.dir),
                            success: &i.scores[s],
                            steps: i.steps.get(s).map_or(&[], Vec::as_slice),
                        })
                        .collect();
                    set_steps(&folders, s, oracle.get(s).copied(), reps, seed)
                })
                .collect(),
            goal: None,
        })
    }

    /// P(X > Y) of a pair of labels, if both are inputs and distinct.
    pub fn poi(&self, x: &str, y: &str) -> Option<&Estimate> {
        self.probability_of_improvement
            .iter()
            .find(|p| p.x == x && p.y == y)
            .map(|p| &p.p)
    }

    /// The aggregate table (markdown).
    pub fn aggregate_table(&self) -> String {
        let mut s = String::from(
            "| agent | IQM [95% CI] | mean [95% CI] | median [95% CI] | optimality gap [95% CI] | runs x tasks |\n|---|---|---|---|---|---|\n",
        );
        for a in &self.aggregates {
            s += &format!(
                "| {} | {} | {} | {} | {} | {} x {} |\n",
                a.label,
                a.iqm.cell(),
                a.mean.cell(),
                a.median.cell(),
                a.optimality_gap.cell(),
                a.runs,
                a.tasks
            );
        }
        s
    }

    /// The probability-of-improvement matrix (markdown), `None` for one input.
    pub fn poi_table(&self) -> Option<String> {
        if self.inputs.len() < 2 {
            return None;
        }
        let labels: Vec<&str> = self.inputs.iter().map(|i| i.label.as_str()).collect();
        let mut s = format!("| P(row > column) | {} |\n|---|", labels.join(" | "));
        s += &"---|".repeat(labels.len());
        s += "\n";
        for x in &labels {
            let cells: Vec<String> = labels
                .iter()
                .map(|y| self.poi(x, y).map_or("–".into(), Estimate::cell))
                .collect();
            s += &format!("| {x} | {} |\n", cells.join(" | "));
        }
        Some(s)
    }

    /// The whole report (`compare.md`, also printed).
    pub fn to_markdown(&self) -> String {
        let mut s = format!(
            "Comparison over {} test set{} ({}); runs are seeds, the score is the final success rate per (seed, test set); {:.0}% stratified bootstrap intervals ({} resamples, seed {}), as rliable.\n\n",
            self.sets.len(),
            if self.sets.len() == 1 { "" } else { "s" },
            self.sets.join(", "),
            self.confidence * 100.0,
            self.reps,
            self.seed
        );
        s += &self.aggregate_table();
        s += "\nIQM: the mean of the middle 50% of all run x task scores; mean and median: over test sets of each set's mean over seeds; optimality gap: 1 - mean(min(score, 1)), lower is better.\n\n";
        match self.poi_table() {
            Some(t) => {
                s += "Probability of improvement P(row > column): the mean over test sets of P(a seed of the row scores above a seed of the column), ties counting 1/2 (Mann-Whitney U / n m).\n\n";
                s += &t;
            }
            None => s += "Probability of improvement: needs at least two run folders.\n",
        }
        for steps in &self.steps {
            s += "\n";
            s += &crate::compare_steps::table(steps, self.goal.as_ref());
        }
        s += "\nInputs:\n\n";
        for i in &self.inputs {
            s += &format!(
                "- {}: `{}` (agent `{}`, {} episodes, {} seeds, config sha256 {})\n",
                i.label,
                i.dir,
                i.agent,
                i.episodes,
                i.seeds.len(),
                &i.config_sha256[..12.min(i.config_sha256.len())]
            );
        }
        s
    }

    /// Tidy CSV (`compare.csv`): one row per (statistic, agent, versus, tau,
    /// set); `set` is empty for the statistics over every set, and the steps'
    /// rows (`steps`, `steps_per_oracle`, `success_iqm_on_set`,
    /// `steps_difference`) name theirs.
    pub fn to_csv(&self) -> Result<Vec<u8>> {
        #[derive(Serialize)]
        struct CompareCsvRow<'a> {
            statistic: &'a str,
            agent: &'a str,
            versus: Option<&'a str>,
            tau: Option<f64>,
            estimate: f64,
            ci_lo: f64,
            ci_hi: f64,
            runs: usize,
            tasks: usize,
            set: Option<&'a str>,
        }
        let mut w = csv::Writer::from_writer(Vec::new());
        let runs = |label: &str| {
            self.aggregates
                .iter()
                .find(|a| a.label == label)
                .map_or(0, |a| a.runs)
        };
        let tasks = self.sets.len();
        for a in &self.aggregates {
            for (name, e) in [
                ("iqm", a.iqm),
                ("mean", a.mean),
                ("median", a.median),
                ("optimality_gap", a.optimality_gap),
            ] {
                w.serialize(CompareCsvRow {
                    statistic: name,
                    agent: &a.label,
                    versus: None,
                    tau: None,
                    estimate: e.estimate,
                    ci_lo: e.lo,
                    ci_hi: e.hi,
                    runs: a.runs,
                    tasks,
                    set: None,
                })?;
            }
        }
        for p in &self.probability_of_improvement {
            w.serialize(CompareCsvRow {
                statistic: "probability_of_improvement",
                agent: &p.x,
                versus: Some(&p.y),
                tau: None,
                estimate: p.p.estimate,
                ci_lo: p.p.lo,
                ci_hi: p.p.hi,
                runs: runs(&p.x),
                tasks,
                set: None,
            })?;
        }
        for p in &self.profiles {
            for (k, &tau) in self.taus.iter().enumerate() {
                w.serialize(CompareCsvRow {
                    statistic: "profile",
                    agent: &p.label,
                    versus: None,
                    tau: Some(tau),
                    estimate: p.fraction[k],
                    ci_lo: p.lo[k],
                    ci_hi: p.hi[k],
                    runs: runs(&p.label),
                    tasks,
                    set: None,
                })?;
            }
        }
        for st in &self.steps {
            for i in &st.inputs {
                let rows = [
                    ("success_iqm_on_set", Some(i.success_iqm), runs(&i.label)),
                    ("steps", i.steps, i.seeds),
                    ("steps_per_oracle", i.per_oracle, i.seeds),
                ];
                for (statistic, e, runs) in rows {
                    if let Some(e) = e {
                        w.serialize(CompareCsvRow {
                            statistic,
                            agent: &i.label,
                            versus: None,
                            tau: None,
                            estimate: e.estimate,
                            ci_lo: e.lo,
                            ci_hi: e.hi,
                            runs,
                            tasks: 1,
                            set: Some(&st.set),
                        })?;
                    }
                }
            }
            for d in &st.differences {
                w.serialize(CompareCsvRow {
                    statistic: "steps_difference",
                    agent: &d.x,
                    versus: Some(&d.y),
                    tau: None,
                    estimate: d.difference.estimate,
                    ci_lo: d.difference.lo,
                    ci_hi: d.difference.hi,
                    runs: runs(&d.x),
                    tasks: 1,
                    set: Some(&st.set),
                })?;
            }
        }
        w.into_inner().context("writing compare.csv")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An input of `agent` in `dir` with the given per-seed scores per set.
    fn input(dir: &str, agent: &str, sets: &[(&str, &[f64])]) -> Input {
        let n = sets.first().map_or(0, |s| s.1.len());
        Input {
            dir: dir.into(),
            agent: agent.into(),
            config_sha256: format!("{:064}", 0),
            episodes: 1000,
            sets: sets
                .iter()
                .map(|(s, _)| (s.to_string(), format!("sha-{s}")))
                .collect(),
            seeds: (0..n as u64).collect(),
            scores: sets
                .iter()
                .map(|(s, v)| (s.to_string(), v.to_vec()))
                .collect(),
            steps: BTreeMap::new(),
            missing: BTreeMap::new(),
            curves: BTreeMap::new(),
        }
    }

    /// A seed result with final success `last` on `standard` after
    /// `episodes` episodes and `steps` environment steps, and a checkpoint
    /// `(episode, env steps, success)` for each of `points`.
    fn seed(
        seed: u64,
        episodes: u32,
        steps: u64,
        last: f64,
        points: &[(u32, Option<u64>, f64)],
    ) -> crate::results::SeedResult {
        let score = |v: f64| serde_json::json!({"standard": {"success": v, "steps_success": null, "steps_all": 1.0, "starts": 10}});
        let curve: Vec<serde_json::Value> = points
            .iter()
            .map(|&(e, s, v)| match s {
                Some(s) => serde_json::json!({"episode": e, "env_steps": s, "sets": score(v)}),
                None => serde_json::json!({"episode": e, "sets": score(v)}),
            })
            .collect();
        serde_json::from_value(serde_json::json!({
            "seed": seed, "diverged": false, "diverged_at": null, "episodes": episodes,
            "env_steps": steps, "learn_steps": 0, "wall_s": 1.0, "final_max_q": 0.5,
            "final_scores": score(last), "curve": curve,
            "train": {"block": 10, "success": [], "steps": [], "max_q": []},
            "example": null,
        }))
        .unwrap()
    }

    use CurveCheckpoint as P;

    #[test]
    fn curves_keep_the_checkpoints_every_seed_has_then_the_final_scores() {
        // seed 1 has no checkpoint at 50: that checkpoint is left out
        let results = [
            seed(
                0,
                200,
                2000,
                0.9,
                &[(50, Some(400), 0.1), (100, Some(900), 0.5)],
            ),
            seed(1, 200, 3000, 0.7, &[(100, Some(1100), 0.3)]),
        ];
        assert_eq!(
            curve_of(&results, "standard"),
            [
                P::at(100, Some(1000.0), &[0.5, 0.3]),
                P::at(200, Some(2500.0), &[0.9, 0.7]),
            ]
        );
        // a last checkpoint at the end is the final point: nothing added
        let results = [seed(0, 100, 900, 0.6, &[(100, Some(900), 0.6)])];
        assert_eq!(
            curve_of(&results, "standard"),
            [P::at(100, Some(900.0), &[0.6])]
        );
        // without recorded steps, the points have none, the final one too
        let results = [seed(0, 100, 900, 0.6, &[(50, None, 0.2)])];
        assert_eq!(
            curve_of(&results, "standard"),
            [P::at(50, None, &[0.2]), P::at(100, None, &[0.6])]
        );
        // no checkpoint, no curve; another set, no curve
        assert!(curve_of(&[seed(0, 100, 900, 0.6, &[])], "standard").is_empty());
        let results = [seed(0, 100, 900, 0.6, &[(50, Some(400), 0.2)])];
        assert!(curve_of(&results, "corner").is_empty());
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    /// `got` equals `expected` within 1e-12.
    fn check(got: f64, expected: f64) {
        assert!(close(got, expected), "got {got}, expected {expected}");
    }

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    /// A: standard [0.2, 0.6, 1.0], corner [0.5, 0.5, 0.5];
    /// B: standard [0.6, 0.4], corner [0.0, 1.0].
    fn pair() -> Vec<Input> {
        vec![
            input(
                "runs/a",
                "a",
                &[("standard", &[0.2, 0.6, 1.0]), ("corner", &[0.5; 3])],
            ),
            input(
                "runs/b",
                "b",
                &[("standard", &[0.6, 0.4]), ("corner", &[0.0, 1.0])],
            ),
        ]
    }

    fn compare(inputs: &[Input]) -> Comparison {
        let (sets, _) = select_sets(inputs, &[]).unwrap();
        Comparison::new(inputs, &sets, &BTreeMap::new(), 500, 0).unwrap()
    }

    #[test]
    fn aggregates_are_rliable_s_on_the_score_matrix() {
        let c = compare(&pair());
        let a = &c.aggregates[0];
        // pooled [0.2, 0.5, 0.5, 0.5, 0.6, 1.0], one cut from each end
        check(a.iqm.estimate, (0.5 + 0.5 + 0.5 + 0.6) / 4.0);
        // task means 0.6 and 0.5
        check(a.mean.estimate, 0.55);
        check(a.median.estimate, 0.55);
        check(a.optimality_gap.estimate, 1.0 - 3.3 / 6.0);
        assert_eq!((a.runs, a.tasks), (3, 2));
        let b = &c.aggregates[1];
        check(b.iqm.estimate, 0.5);
        check(b.mean.estimate, 0.5);
        check(b.optimality_gap.estimate, 0.5);
    }

    #[test]
    fn probability_of_improvement_of_two_tasks_with_known_u() {
        let c = compare(&pair());
        // standard: U(A, B) = 0 + 1.5 + 2 = 3.5 of 6 pairs; corner: 0.5 beats 0, loses to 1: 3 of 6
        check(
            c.poi("a", "b").unwrap().estimate,
            (3.5 / 6.0 + 3.0 / 6.0) / 2.0,
        );
        check(
            c.poi("b", "a").unwrap().estimate,
            (2.5 / 6.0 + 3.0 / 6.0) / 2.0,
        );
        assert!(c.poi("a", "a").is_none());
    }

    #[test]
    fn poi_of_both_orders_sums_to_one_with_mirrored_intervals() {
        let c = compare(&pair());
        let (ab, ba) = (c.poi("a", "b").unwrap(), c.poi("b", "a").unwrap());
        check(ab.estimate + ba.estimate, 1.0);
        check(ab.lo + ba.hi, 1.0);
        check(ab.hi + ba.lo, 1.0);
    }

    #[test]
    fn profile_is_the_share_of_scores_above_tau() {
        let c = compare(&pair());
        let at = |k: usize, tau: f64| {
            let i = c.taus.iter().position(|&t| close(t, tau)).unwrap();
            c.profiles[k].fraction[i]
        };
        assert_eq!(c.taus.len(), 101);
        check(at(0, 0.0), 1.0);
        check(at(0, 0.2), 5.0 / 6.0);
        check(at(0, 0.5), 2.0 / 6.0);
        check(at(0, 1.0), 0.0);
        check(at(1, 0.0), 3.0 / 4.0);
        check(at(1, 0.5), 2.0 / 4.0);
    }

    #[test]
    fn every_interval_contains_its_estimate() {
        let c = compare(&pair());
        let mut all: Vec<Estimate> = c
            .aggregates
            .iter()
            .flat_map(|a| [a.iqm, a.mean, a.median, a.optimality_gap])
            .collect();
        all.extend(c.probability_of_improvement.iter().map(|p| p.p));
        for p in &c.profiles {
            for k in 0..c.taus.len() {
                all.push(Estimate::new(p.fraction[k], (p.lo[k], p.hi[k])));
            }
        }
        for e in all {
            assert!(e.lo <= e.estimate && e.estimate <= e.hi, "{e:?}");
        }
    }

    #[test]
    fn same_inputs_give_the_same_comparison_and_another_seed_other_intervals() {
        let inputs = pair();
        let sets = strings(&["standard", "corner"]);
        let a = Comparison::new(&inputs, &sets, &BTreeMap::new(), 300, 9).unwrap();
        assert_eq!(
            a,
            Comparison::new(&inputs, &sets, &BTreeMap::new(), 300, 9).unwrap()
        );
        assert_eq!(a.to_csv().unwrap(), a.clone().to_csv().unwrap());
        let b = Comparison::new(&inputs, &sets, &BTreeMap::new(), 300, 10).unwrap();
        assert_eq!(a.aggregates[0].iqm.estimate, b.aggregates[0].iqm.estimate);
        assert_ne!(a.aggregates, b.aggregates);
    }

    #[test]
    fn an_input_s_intervals_do_not_depend_on_the_others() {
        let inputs = pair();
        let sets = strings(&["standard", "corner"]);
        let both = Comparison::new(&inputs, &sets, &BTreeMap::new(), 300, 1).unwrap();
        let alone = Comparison::new(&inputs[1..], &sets, &BTreeMap::new(), 300, 1).unwrap();
        assert_eq!(both.aggregates[1], alone.aggregates[0]);
        assert_eq!(both.profiles[1], alone.profiles[0]);
    }

    #[test]
    fn a_pair_s_poi_does_not_depend_on_the_order_of_the_inputs() {
        let mut inputs = pair();
        inputs.push(input(
            "runs/c",
            "c",
            &[("standard", &[0.3, 0.9]), ("corner", &[0.4, 0.8])],
        ));
        inputs[1].config_sha256 = format!("{:064}", 1);
        let sets = strings(&["standard", "corner"]);
        let abc = Comparison::new(&inputs, &sets, &BTreeMap::new(), 300, 2).unwrap();
        inputs.reverse();
        let cba = Comparison::new(&inputs, &sets, &BTreeMap::new(), 300, 2).unwrap();
        for x in ["a", "b", "c"] {
            for y in ["a", "b", "c"] {
                assert_eq!(abc.poi(x, y), cba.poi(x, y), "{x} {y}");
            }
        }
    }

    #[test]
    fn one_input_has_aggregates_and_profile_but_no_poi() {
        let c = compare(&pair()[..1]);
        assert!(c.probability_of_improvement.is_empty());
        assert!(c.poi_table().is_none());
        assert!(c.to_markdown().contains("needs at least two run folders"));
        assert_eq!(c.profiles.len(), 1);
    }

    #[test]
    fn tables_and_csv_hold_every_number() {
        let c = compare(&pair());
        let md = c.to_markdown();
        assert!(
            md.contains(&format!("| a | {} |", c.aggregates[0].iqm.cell())),
            "{md}"
        );
        assert!(md.contains("| P(row > column) | a | b |"), "{md}");
        assert!(md.contains(&format!("| a | – | {} |", c.poi("a", "b").unwrap().cell())));
        let csv = String::from_utf8(c.to_csv().unwrap()).unwrap();
        // header + 4 aggregates x 2 + 2 ordered pairs + 101 taus x 2 + each
        // input's IQM on each of the 2 sets (no seed has steps)
        assert_eq!(csv.lines().count(), 1 + 8 + 2 + 202 + 4);
        assert!(csv.starts_with("statistic,agent,versus,tau,estimate,ci_lo,ci_hi,runs,tasks,set\n"));
        assert!(csv.contains("\nprobability_of_improvement,a,b,,"));
        assert!(csv.contains("\nsuccess_iqm_on_set,b,,,"));
    }

    #[test]
    fn labels_add_the_folder_then_the_path_when_agents_share_a_name() {
        let s: &[(&str, &[f64])] = &[("standard", &[0.5])];
        let ins = [
            input("x/best", "best", s),
            input("y/best", "best", s),
            input("runs/other", "best", s),
            input("z/text", "text", s),
        ];
        assert_eq!(
            labels(&ins),
            strings(&["best (x/best)", "best (y/best)", "best (other)", "text"])
        );
    }

    fn error_of(r: Result<(Vec<String>, Vec<String>)>) -> CompareError {
        r.unwrap_err().downcast::<CompareError>().unwrap()
    }

    #[test]
    fn default_sets_are_the_common_ones_in_the_first_input_s_order() {
        let a = input(
            "a",
            "a",
            &[
                ("standard", &[1.0]),
                ("corner", &[1.0]),
                ("train-worlds", &[1.0]),
            ],
        );
        let b = input(
            "b",
            "b",
            &[
                ("train-worlds", &[1.0]),
                ("corner", &[0.0]),
                ("standard", &[0.0]),
                ("extra", &[0.0]),
            ],
        );
        let (sets, warnings) = select_sets(&[a.clone(), b.clone()], &[]).unwrap();
        assert_eq!(sets, strings(&["standard", "corner"]));
        assert_eq!(warnings.len(), 1);
        assert!(warnings[0].contains("extra"), "{warnings:?}");
        // train-worlds only when asked for
        let (sets, _) = select_sets(&[a, b], &strings(&["train-worlds"])).unwrap();
        assert_eq!(sets, strings(&["train-worlds"]));
    }

    #[test]
    fn set_errors_name_the_set_and_the_folder() {
        let a = input("a", "a", &[("standard", &[1.0]), ("corner", &[1.0])]);
        let b = input("b", "b", &[("multi-corner", &[0.0])]);
        let c = input("c", "c", &[("standard", &[0.0])]);
        assert!(matches!(
            error_of(select_sets(&[a.clone(), b], &[])),
            CompareError::NoCommonSet(m) if m.contains("a: standard, corner") && m.contains("b: multi-corner")
        ));
        assert_eq!(
            error_of(select_sets(&[a.clone(), c.clone()], &strings(&["corner"]))),
            CompareError::SetMissing {
                set: "corner".into(),
                dir: "c".into(),
                has: "standard".into(),
                common: "standard".into()
            }
        );
        assert_eq!(
            error_of(select_sets(
                std::slice::from_ref(&a),
                &strings(&["corner", "corner"])
            )),
            CompareError::SetTwice("corner".into())
        );
        let mut holed = a.clone();
        holed.scores.remove("corner");
        holed.missing.insert("corner".into(), 3);
        assert_eq!(
            error_of(select_sets(&[c, holed], &strings(&["standard", "corner"]))),
            CompareError::SetMissing {
                set: "corner".into(),
                dir: "c".into(),
                has: "standard".into(),
                common: "standard".into()
            }
        );
        let mut holed = a.clone();
        holed.scores.remove("corner");
        holed.missing.insert("corner".into(), 3);
        assert_eq!(
            error_of(select_sets(&[a, holed], &[])),
            CompareError::MissingScore {
                dir: "a".into(),
                seed: 3,
                set: "corner".into()
            }
        );
    }

    #[test]
    fn other_episode_counts_and_other_set_files_are_warnings() {
        let a = input("a", "a", &[("standard", &[1.0])]);
        let mut b = input("b", "b", &[("standard", &[0.0])]);
        b.episodes = 300;
        b.sets[0].1 = "another".into();
        let (sets, warnings) = select_sets(&[a, b], &[]).unwrap();
        assert_eq!(sets, strings(&["standard"]));
        assert_eq!(warnings.len(), 2, "{warnings:?}");
        assert!(warnings.iter().any(|w| w.contains("'standard' differs")));
        assert!(warnings.iter().any(|w| w.contains("a 1000, b 300")));
    }

    #[test]
    fn zero_reps_are_refused() {
        let inputs = pair();
        let err =
            Comparison::new(&inputs, &strings(&["standard"]), &BTreeMap::new(), 0, 0).unwrap_err();
        assert_eq!(
            err.downcast::<CompareError>().unwrap(),
            CompareError::NoReps
        );
    }
}
