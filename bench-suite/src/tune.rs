//! Automated hyperparameter search (the report's VI-A-1): `bench-suite tune`.
//!
//! A [`Space`] (read from JSON) names config fields by their dotted path
//! (`optimizer.lr`, `loss.l2`, ...) and a distribution for each. Trial `t` draws
//! its values from ChaCha8 stream `t` of the search seed, field by field in
//! the order of their paths, so a trial's values do not depend on how many
//! trials there are, on the method or on the shard. Every trial is an [`Arm`]
//! scored on a **validation set** only: held-out worlds of the training kind
//! from seeds `2^63 + 2^32 + i` ([`VALIDATION_FIRST`]), disjoint from the
//! test set (`2^63 + i`, i < 100) and from every training world (below
//! 2^63). The test set is never evaluated here.
//!
//! Methods ([`Method`]):
//! - **random search**: every trial trained for the full budget;
//! - **successive halving** (synchronous ASHA, `--rungs R --eta E`): rung `k`
//!   trains its trials for `episodes / E^(R-1-k)` episodes; the best
//!   `ceil(n / E)` by validation success (mean over seeds; ties to the lower
//!   trial number) go on to the next rung, retrained from scratch with the
//!   larger budget (a trial's run at each rung is a plain run, resumable).
//!
//! The search is resumable (trial folders are run folders; finished seeds are
//! kept) and shardable (`--shard i/n` takes every n-th job of a rung; the next
//! rung starts once every shard has finished the last). It writes
//! `tune-config.json` (the settings, checked on resume), `tune.md` and
//! `tune.json` (every trial at every rung, ranked) and `best.json`, the best
//! trial's config as a file `--agent` accepts.

use crate::arm::Arm;
use crate::error::usage;
use crate::files::{write_file, write_json};
use crate::sets::LoadedSet;
use crate::sweep::execute;
use crate::train_worlds::TrainWorlds;
use anyhow::{bail, Context, Result};
use rand::Rng;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use worldgen::testset::{GeneratedSize, TestSet};
use worldgen::WorldParams;

/// Offset of the validation worlds within the held-out seed range: seeds
/// `2^63 + 2^32 + i`. The built-in test sets use `2^63 + i` for `i < 100`.
pub const VALIDATION_FIRST: u64 = 1 << 32;
/// The most fields a search space may name.
pub const MAX_DIMENSIONS: usize = 32;
/// The most values of a `choice`.
pub const MAX_CHOICES: usize = 64;
/// The most trials of one search.
pub const MAX_TRIALS: usize = 10_000;
/// The largest search space file, bytes.
const MAX_SPACE_BYTES: u64 = 1 << 20;

/// A distribution of one config field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum Dist {
    /// Uniform on `[lo, hi)`.
    Uniform([f64; 2]),
    /// Log-uniform on `[lo, hi)`, `0 < lo < hi`.
    LogUniform([f64; 2]),
    /// A whole number uniform on `lo..=hi`.
    IntUniform([i64; 2]),
    /// One of the values (any JSON), uniformly.
    Choice(Vec<Value>),
}

/// A search space: config field paths (dots between the JSON keys of a
/// config, as `bench-suite show` prints it) and their distributions.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Space(pub BTreeMap<String, Dist>);

impl Space {
    /// Parses and checks a space against the `base` config: every path must
    /// name an existing field (a number for the numeric distributions), every
    /// range must be finite and non-empty.
    pub fn parse(json: &str, base: &agent::Config) -> Result<Space> {
        let dims: BTreeMap<String, Dist> = serde_json::from_str(json).map_err(|e| {
            crate::error::Usage(format!(
                "search space: {e} (expected {{\"optimizer.lr\": {{\"log-uniform\": [1e-5, 1e-2]}}, ...}} with uniform, log-uniform, int-uniform or choice)"
            ))
        })?;
        if dims.is_empty() {
            usage!("search space: names no field; give at least one, e.g. {{\"optimizer.lr\": {{\"log-uniform\": [1e-5, 1e-2]}}}}");
        }
        if dims.len() > MAX_DIMENSIONS {
            usage!(
                "search space: {} fields, at most {MAX_DIMENSIONS}",
                dims.len()
            );
        }
        let base: Value = serde_json::from_str(&base.to_json()).context("the base config")?;
        for (path, dist) in &dims {
            let Some(current) = lookup(&base, path) else {
                usage!("search space: '{path}' is not a field of the config (see `bench-suite show PRESET` for the paths)");
            };
            let numeric = !matches!(dist, Dist::Choice(_));
            if numeric && !current.is_number() {
                usage!("search space: '{path}' is not a number ({current}); use choice for it");
            }
            match dist {
                Dist::Uniform([lo, hi]) | Dist::LogUniform([lo, hi]) => {
                    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                        usage!("search space: '{path}' needs finite bounds with lo < hi, got [{lo}, {hi}]");
                    }
                    if matches!(dist, Dist::LogUniform(_)) && *lo <= 0.0 {
                        usage!("search space: '{path}' is log-uniform, so its bounds must be above 0, got [{lo}, {hi}]");
                    }
                }
                Dist::IntUniform([lo, hi]) => {
                    if lo > hi {
                        usage!("search space: '{path}' needs lo <= hi, got [{lo}, {hi}]");
                    }
                }
                Dist::Choice(values) => {
                    if values.is_empty() || values.len() > MAX_CHOICES {
                        usage!(
                            "search space: '{path}' needs 1..={MAX_CHOICES} choices, got {}",
                            values.len()
                        );
                    }
                }
            }
        }
        Ok(Space(dims))
    }

    /// Reads a space file (size-capped) and parses it ([`Space::parse`]).
    pub fn read(path: &Path, base: &agent::Config) -> Result<Space> {
        let bytes = worldgen::read_capped(path, MAX_SPACE_BYTES, "a search space")?;
        let text = String::from_utf8(bytes)
            .with_context(|| format!("search space {} is not UTF-8 text", path.display()))?;
        Space::parse(&text, base).with_context(|| format!("--space {}", path.display()))
    }

    /// Trial `t`'s values, drawn from stream `t` of `seed`, in path order.
    pub fn draw(&self, seed: u64, t: usize) -> BTreeMap<String, Value> {
        let mut rng = agent::rng::stream(seed, t as u64);
        self.0
            .iter()
            .map(|(path, dist)| {
                let v = match dist {
                    Dist::Uniform([lo, hi]) => {
                        let u: f64 = rng.random();
                        number(lo + (hi - lo) * u)
                    }
                    Dist::LogUniform([lo, hi]) => {
                        let u: f64 = rng.random();
                        number((lo.ln() + (hi.ln() - lo.ln()) * u).exp())
                    }
                    Dist::IntUniform([lo, hi]) => Value::from(rng.random_range(*lo..=*hi)),
                    Dist::Choice(values) => values[rng.random_range(0..values.len())].clone(),
                };
                (path.clone(), v)
            })
            .collect()
    }
}

/// A JSON number of `x` (finite by construction of the distributions).
fn number(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

/// The value at a dotted path.
fn lookup<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.').try_fold(v, |v, key| v.get(key))
}

/// `base` with `values` set at their paths, parsed and validated as any
/// config file is.
pub fn trial_config(
    base: &agent::Config,
    values: &BTreeMap<String, Value>,
) -> Result<agent::Config> {
    let mut json: Value = serde_json::from_str(&base.to_json()).context("the base config")?;
    for (path, v) in values {
        let mut at = &mut json;
        for key in path.split('.') {
            at = at
                .get_mut(key)
                .with_context(|| format!("'{path}' is not a field of the config"))?;
        }
        *at = v.clone();
    }
    let text = serde_json::to_string(&json).context("serialising a trial config")?;
    Ok(agent::Config::from_json(&text)?)
}

/// How trials are chosen and trained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Every trial for the full budget.
    Random,
    /// Synchronous successive halving over `rungs` budgets, keeping the best
    /// `1 / eta` at each.
    Halving {
        /// Budgets (rungs), at least 2.
        rungs: u32,
        /// Reduction factor, at least 2.
        eta: u32,
    },
}

/// Everything a search depends on; `tune-config.json` records it and a
/// resumed search must match it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TuneSettings {
    /// The preset the trials vary.
    pub preset: String,
    /// The space as read (paths and distributions).
    pub space: Value,
    /// Trials drawn.
    pub trials: usize,
    /// The search method.
    pub method: Method,
    /// Seed of the trials' draws.
    pub search_seed: u64,
    /// Training world kind and training worlds (`--world`, `--train-worlds`).
    pub world: String,
    /// `fresh` or a number of worlds.
    pub train_worlds: String,
    /// Seeds every trial trains.
    pub seeds: Vec<u64>,
    /// Episodes of the last rung (the full budget).
    pub episodes: u32,
    /// Worlds of the validation set (10 starts each).
    pub validation_worlds: u32,
}

/// One trial's result at one rung.
#[derive(Clone, Debug, Serialize)]
pub struct TrialResult {
    /// Trial number.
    pub trial: usize,
    /// Rung (0 for random search).
    pub rung: u32,
    /// Episodes trained at this rung.
    pub episodes: u32,
    /// The drawn values.
    pub values: BTreeMap<String, Value>,
    /// Validation success, mean over seeds.
    pub success_mean: f64,
    /// Its population standard deviation over seeds.
    pub success_std: f64,
    /// Mean steps of successful validation episodes.
    pub steps_mean: Option<f64>,
    /// Seeds that diverged.
    pub diverged: usize,
    /// The trial's run folder.
    pub dir: PathBuf,
}

/// The validation set of a training kind: `worlds` held-out worlds from seeds
/// `2^63 + 2^32 + i`, 10 starts each whose route passes a corner, named
/// `KIND-validation`.
pub fn validation_set(train: &TrainWorlds, worlds: u32) -> Result<LoadedSet> {
    let Some(kind) = train.heldout_set() else {
        usage!("tune scores trials on held-out validation worlds, so it needs a kind with random worlds: --world one-corner, rotated, rotated-any-angle or multi-corner");
    };
    let size = GeneratedSize {
        worlds,
        starts: 10,
        first: VALIDATION_FIRST,
    };
    let mut set = TestSet::builtin(&kind, size, &WorldParams::default())?;
    set.name = format!("{kind}-validation");
    set.description = format!("validation set (never the test set): {}", set.description);
    LoadedSet::new(set)
}

/// Episodes of rung `k` of `method` for a full budget of `episodes`.
pub fn rung_episodes(method: Method, episodes: u32, k: u32) -> u32 {
    match method {
        Method::Random => episodes,
        Method::Halving { rungs, eta } => {
            let div = (eta as u64).pow(rungs - 1 - k);
            ((episodes as u64 / div).max(1)) as u32
        }
    }
}

/// The trials that go on from a rung's results: the best `ceil(n / eta)` by
/// validation success mean (ties to the lower trial number), in trial order.
pub fn promote(results: &[TrialResult], eta: u32) -> Vec<usize> {
    let keep = results.len().div_ceil(eta as usize);
    let mut ranked: Vec<&TrialResult> = results.iter().collect();
    ranked.sort_by(|a, b| rank_order(a, b));
    let mut kept: Vec<usize> = ranked[..keep].iter().map(|r| r.trial).collect();
    kept.sort_unstable();
    kept
}

/// Best first: higher success mean, then the lower trial number (NaN last).
fn rank_order(a: &TrialResult, b: &TrialResult) -> std::cmp::Ordering {
    let key = |r: &TrialResult| {
        if r.success_mean.is_nan() {
            f64::NEG_INFINITY
        } else {
            r.success_mean
        }
    };
    key(b).total_cmp(&key(a)).then(a.trial.cmp(&b.trial))
}

/// What `tune` needs beyond its settings.
pub struct TuneRun<'a> {
    /// The search's folder.
    pub out: &'a Path,
    /// `--shard i/n`.
    pub shard: Option<(usize, usize)>,
    /// Worker threads.
    pub threads: Option<usize>,
    /// No progress output.
    pub quiet: bool,
}

/// Runs (or resumes) a search and writes its tables and `best.json`.
pub fn tune(
    settings: &TuneSettings,
    base: &agent::Config,
    space: &Space,
    run: TuneRun,
) -> Result<()> {
    let train = TrainWorlds::parse(&settings.world, &settings.train_worlds)?;
    let validation = validation_set(&train, settings.validation_worlds)?;
    // every trial's config is checked before anything is trained
    let mut configs = Vec::with_capacity(settings.trials);
    for t in 0..settings.trials {
        let values = space.draw(settings.search_seed, t);
        let config = trial_config(base, &values).with_context(|| {
            format!(
                "search space: trial {t} ({}) is not a valid config",
                show_values(&values)
            )
        })?;
        configs.push((values, config));
    }
    std::fs::create_dir_all(run.out)
        .with_context(|| format!("cannot create {}", run.out.display()))?;
    let record = run.out.join("tune-config.json");
    if record.exists() {
        let text = std::fs::read_to_string(&record)
            .with_context(|| format!("cannot read {}", record.display()))?;
        let old: TuneSettings = serde_json::from_str(&text)
            .with_context(|| format!("{} is not a tune record", record.display()))?;
        if &old != settings {
            bail!(
                "{} holds a search with other settings ({}); use another --out, or the same options to resume it",
                run.out.display(),
                record.display()
            );
        }
    } else {
        write_json(&record, settings)?;
    }
    let rungs = match settings.method {
        Method::Random => 1,
        Method::Halving { rungs, .. } => rungs,
    };
    let mut alive: Vec<usize> = (0..settings.trials).collect();
    let mut all: Vec<TrialResult> = Vec::new();
    for k in 0..rungs {
        let episodes = rung_episodes(settings.method, settings.episodes, k);
        let mut arms = Vec::with_capacity(alive.len());
        for &t in &alive {
            let mut config = configs[t].1.clone();
            config.episodes = episodes;
            let dir = match settings.method {
                Method::Random => run.out.join("trials"),
                Method::Halving { .. } => run.out.join(format!("rung-{k}")),
            }
            .join(format!("trial-{t:03}"));
            arms.push(Arm::new(
                format!("trial-{t:03}"),
                config,
                train.clone(),
                vec![validation.clone()],
                dir,
            )?);
        }
        let report = execute(&arms, &settings.seeds, run.shard, run.threads, run.quiet)?;
        let mut results = Vec::with_capacity(alive.len());
        let mut complete = true;
        for ((arm, summary), &t) in report.arms.iter().zip(&alive) {
            if summary.seeds.len() < settings.seeds.len() {
                complete = false;
                continue;
            }
            let s = summary.sets.get(&validation.set.name).with_context(|| {
                format!("{} has no {} score", arm.dir.display(), validation.set.name)
            })?;
            results.push(TrialResult {
                trial: t,
                rung: k,
                episodes,
                values: configs[t].0.clone(),
                success_mean: s.success_mean,
                success_std: s.success_std,
                steps_mean: s.steps_mean,
                diverged: summary.diverged.len(),
                dir: arm.dir.clone(),
            });
        }
        if !complete {
            outln!(
                "rung {k}: this shard's jobs are done; run the other shards, then this command again (any shard, or none) to go on"
            );
            return Ok(());
        }
        all.extend(results.iter().cloned());
        if let Method::Halving { eta, .. } = settings.method {
            if k + 1 < rungs {
                alive = promote(&results, eta);
            }
        }
    }
    finish(settings, &configs, &all, run.out)
}

/// `a = 1, b = 0.0001234` (fractions to 4 significant digits; `tune.json`
/// keeps every digit).
fn show_values(values: &BTreeMap<String, Value>) -> String {
    let show = |v: &Value| match v.as_f64() {
        Some(x) if v.is_f64() && x != 0.0 => {
            let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
            format!("{x:.digits$}")
        }
        _ => v.to_string(),
    };
    values
        .iter()
        .map(|(k, v)| format!("{k} = {}", show(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Writes `tune.md`, `tune.json` and `best.json` once every rung is done.
fn finish(
    settings: &TuneSettings,
    configs: &[(BTreeMap<String, Value>, agent::Config)],
    all: &[TrialResult],
    out: &Path,
) -> Result<()> {
    let last = all.iter().map(|r| r.rung).max().unwrap_or(0);
    let mut final_rung: Vec<TrialResult> = all.iter().filter(|r| r.rung == last).cloned().collect();
    final_rung.sort_by(rank_order);
    let Some(best) = final_rung.first() else {
        bail!("no trial finished");
    };
    let mut md = String::new();
    md.push_str(&format!(
        "### tune: {} on {} ({} training worlds)\n\n",
        settings.preset, settings.world, settings.train_worlds
    ));
    md.push_str(&format!(
        "{} trials ({}), seeds {:?}, scored on the validation set ({} held-out worlds from seeds 2^63 + 2^32 + i, 10 starts each; never the test set). Best first within each rung.\n\n",
        settings.trials,
        match settings.method {
            Method::Random => "random search".to_string(),
            Method::Halving { rungs, eta } => format!("successive halving, {rungs} rungs, eta {eta}"),
        },
        settings.seeds,
        settings.validation_worlds
    ));
    md.push_str("| rung | episodes | trial | values | validation: mean ± std | steps (successes) | diverged |\n|---|---|---|---|---|---|---|\n");
    for k in (0..=last).rev() {
        let mut rung: Vec<&TrialResult> = all.iter().filter(|r| r.rung == k).collect();
        rung.sort_by(|a, b| rank_order(a, b));
        for r in rung {
            md.push_str(&format!(
                "| {} | {} | {:03} | {} | {:.2} ± {:.2} | {} | {}/{} |\n",
                r.rung,
                r.episodes,
                r.trial,
                show_values(&r.values),
                r.success_mean,
                r.success_std,
                r.steps_mean.map_or("-".to_string(), |s| format!("{s:.1}")),
                r.diverged,
                settings.seeds.len()
            ));
        }
    }
    md.push_str(&format!(
        "\nBest: trial {:03} ({}), validation {:.2} ± {:.2}; its config is `best.json` (`bench-suite run --agent {} --world {}` scores it on the test set).\n",
        best.trial,
        show_values(&best.values),
        best.success_mean,
        best.success_std,
        out.join("best.json").display(),
        settings.world
    ));
    write_file(&out.join("tune.md"), md.as_bytes())?;
    #[derive(Serialize)]
    struct Record<'a> {
        settings: &'a TuneSettings,
        best: &'a TrialResult,
        trials: &'a [TrialResult],
    }
    write_json(
        &out.join("tune.json"),
        &Record {
            settings,
            best,
            trials: all,
        },
    )?;
    let mut config = configs[best.trial].1.clone();
    config.episodes = settings.episodes;
    write_file(&out.join("best.json"), (config.to_json() + "\n").as_bytes())?;
    out!("{md}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> agent::Config {
        agent::preset("best").unwrap()
    }

    fn check_refused(json: &str, want: &str) {
        let e = Space::parse(json, &base()).unwrap_err().to_string();
        assert!(e.contains(want), "{json}: {e}");
    }

    #[test]
    fn a_space_names_existing_number_fields_with_sound_ranges() {
        check_refused("{}", "names no field");
        check_refused(r#"{"dqn.nope": {"uniform": [0, 1]}}"#, "not a field");
        check_refused(r#"{"history": {"uniform": [0, 1]}}"#, "not a number");
        check_refused(r#"{"optimizer.lr": {"uniform": [1, 1]}}"#, "lo < hi");
        check_refused(r#"{"optimizer.lr": {"log-uniform": [0, 1]}}"#, "above 0");
        check_refused(r#"{"dqn.batch_size": {"int-uniform": [8, 4]}}"#, "lo <= hi");
        check_refused(r#"{"history": {"choice": []}}"#, "choices");
        check_refused(r#"{"optimizer.lr": {"normal": [0, 1]}}"#, "search space");
        let ok = r#"{"optimizer.lr": {"log-uniform": [1e-5, 1e-2]}, "history": {"choice": ["none", "average:4"]}}"#;
        assert_eq!(Space::parse(ok, &base()).unwrap().0.len(), 2);
    }

    #[test]
    fn draws_stay_in_range_and_depend_only_on_seed_and_trial() {
        let space = Space::parse(
            r#"{"optimizer.lr": {"log-uniform": [1e-5, 1e-2]}, "dqn.batch_size": {"int-uniform": [16, 64]}, "loss.l2": {"uniform": [0.0, 0.01]}}"#,
            &base(),
        )
        .unwrap();
        for t in 0..200 {
            let v = space.draw(7, t);
            let lr = v["optimizer.lr"].as_f64().unwrap();
            assert!((1e-5..1e-2).contains(&lr), "{lr}");
            let b = v["dqn.batch_size"].as_i64().unwrap();
            assert!((16..=64).contains(&b), "{b}");
            let l2 = v["loss.l2"].as_f64().unwrap();
            assert!((0.0..0.01).contains(&l2), "{l2}");
            assert_eq!(space.draw(7, t), v);
            let config = trial_config(&base(), &v).unwrap();
            assert_eq!(config.dqn.batch_size as i64, b);
        }
        assert_ne!(space.draw(7, 0), space.draw(7, 1));
        assert_ne!(space.draw(7, 0), space.draw(8, 0));
    }

    #[test]
    fn a_drawn_value_the_config_refuses_is_an_error_not_a_panic() {
        let space = Space::parse(r#"{"dqn.gamma": {"uniform": [1.5, 2.0]}}"#, &base()).unwrap();
        let e = trial_config(&base(), &space.draw(0, 0)).unwrap_err();
        assert!(e.to_string().contains("gamma"), "{e}");
    }

    fn result(trial: usize, success: f64) -> TrialResult {
        TrialResult {
            trial,
            rung: 0,
            episodes: 1,
            values: BTreeMap::new(),
            success_mean: success,
            success_std: 0.0,
            steps_mean: None,
            diverged: 0,
            dir: PathBuf::new(),
        }
    }

    #[test]
    fn halving_keeps_the_best_third_with_ties_to_the_lower_trial() {
        let rs = [0.1, 0.5, 0.3, 0.5, f64::NAN, 0.2, 0.9]
            .iter()
            .enumerate()
            .map(|(t, &s)| result(t, s))
            .collect::<Vec<_>>();
        assert_eq!(promote(&rs, 3), vec![1, 3, 6]);
        assert_eq!(promote(&rs, 2), vec![1, 2, 3, 6]);
        assert_eq!(promote(&rs[..1], 3), vec![0]);
    }

    #[test]
    fn values_are_shown_to_four_significant_digits() {
        let v: BTreeMap<String, Value> = [
            ("a".to_string(), Value::from(0.000123456)),
            ("b".to_string(), Value::from(32)),
            ("c".to_string(), Value::from(0.95123)),
            ("d".to_string(), Value::from("average:4")),
        ]
        .into_iter()
        .collect();
        assert_eq!(
            show_values(&v),
            "a = 0.0001235, b = 32, c = 0.9512, d = \"average:4\""
        );
    }

    #[test]
    fn rung_budgets_grow_by_eta_to_the_full_budget() {
        let m = Method::Halving { rungs: 3, eta: 3 };
        assert_eq!(
            (0..3).map(|k| rung_episodes(m, 900, k)).collect::<Vec<_>>(),
            vec![100, 300, 900]
        );
        assert_eq!(rung_episodes(m, 4, 0), 1);
        assert_eq!(rung_episodes(Method::Random, 900, 0), 900);
    }

    #[test]
    fn the_validation_set_is_disjoint_from_the_test_set() {
        let train = TrainWorlds::parse("multi-corner", "fresh").unwrap();
        let v = validation_set(&train, 5).unwrap();
        assert_eq!(v.set.name, "multi-corner-validation");
        let test = TestSet::builtin(
            "multi-corner",
            GeneratedSize::default(),
            &WorldParams::default(),
        )
        .unwrap();
        let seeds = |s: &TestSet| -> Vec<String> {
            s.worlds.iter().map(|w| format!("{:?}", w.source)).collect()
        };
        let (vs, ts) = (seeds(&v.set), seeds(&test));
        assert_eq!(vs.len(), 5);
        assert!(vs.iter().all(|w| !ts.contains(w)), "{vs:?}");
        let stat = TrainWorlds::parse("static", "fresh").unwrap();
        assert!(validation_set(&stat, 5).is_err());
    }
}
