//! The command line: the subcommands and their options ([`Cli`]), the options
//! every training command shares ([`SweepArgs`], flattened into `run` and
//! `experiment`), and the value parsers, each written once and checked when
//! the command line is parsed.

use crate::train_worlds::MAX_RUN_SEED;
use anyhow::{bail, Result};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

macro_rules! examples {
    () => {
        "\
Examples:
  bench-suite run --agent best
  bench-suite run --agent prop-ah --seeds 0..4 --out results/prop-ah
  bench-suite run --agent my-config.json --world multi-corner --train-worlds fresh
  bench-suite run --agent best --shard 0/4 --out results/best-shard-0
  bench-suite merge results/best-shard-*/ --out results/best
  bench-suite experiment table1
  bench-suite experiment table1 --base text
  bench-suite show best
  bench-suite explain results/best-ckpt --start 15,44 --out results/explain
  bench-suite compare results/best results/text --out results/best-vs-text
  bench-suite list"
    };
}

macro_rules! compare_help {
    () => {
        "\
Runs are seeds, tasks are test sets (by default every set all folders share,
except train-worlds), the score is a seed's final success rate on a set. One
folder gives the aggregates and its profile; the probability of improvement
needs two or more (at most 8). Runs trained for different numbers of episodes
are compared with a warning.

Examples:
  bench-suite compare results/best results/text
  bench-suite compare results/best results/text --sets corner,below
  bench-suite compare results/experiments/ablation-code-minus-lr results/best --out results/lr"
    };
}

macro_rules! tune_help {
    () => {
        "\
The space is JSON: config field paths (as `bench-suite show PRESET` prints
them, keys joined by dots) and a distribution each:
  {\"optimizer.lr\": {\"log-uniform\": [1e-5, 1e-2]},
   \"dqn.batch_size\": {\"int-uniform\": [16, 64]},
   \"loss.l2\": {\"uniform\": [0.0, 0.001]},
   \"history\": {\"choice\": [\"none\", \"average:4\"]}}
Trial t draws from ChaCha8 stream t of --search-seed. Trials are scored on the
validation set: held-out worlds of the training kind from seeds 2^63 + 2^32 + i
(the test set is 2^63 + i), so nothing is tuned on the test set. Resume by
running the same command again; with --shard i/n run every shard, then the
command again, at each rung of --method halving.

Examples:
  bench-suite tune best --space space.json --trials 20 --seeds 0..3 --out results/tune-best
  bench-suite tune visit-trace --space space.json --trials 27 --method halving --rungs 3 --eta 3 --out results/tune-vt
  bench-suite run --agent results/tune-best/best.json --world multi-corner"

    };
}

macro_rules! explain_help {
    () => {
        "\
RUN is a run folder written with `run --checkpoints`. The episode is played
from --start on the run's world (Fig. 1 for static runs; for runs on random
worlds, world I of the kind's held-out set with --world I, or a PNG with
--world FILE.png), greedily unless --eval-epsilon is given (its draws from
stream 2^32 of the seed, as the evaluation's first start). Writes
explain.json (every step: position, action, Q-values, input, relevances),
explain.png and explain.svg to --out.

Examples:
  bench-suite run --agent best --seeds 0..4 --checkpoints --out results/best-ckpt
  bench-suite explain results/best-ckpt --start 15,44 --out results/explain
  bench-suite explain results/mc --world 3 --start 20,31 --method lrp-epsilon --out results/explain-mc"
    };
}

/// The exit codes, stated in every `--help`.
macro_rules! exit_status {
    () => {
        "\n\nExit status: 0 success; 1 runtime failure (a file that cannot be read or is not valid, a failed run); 2 usage error (bad arguments or values)."
    };
}

/// Trains agents of a preset or a config file over many seeds and scores them on
/// the report's test sets (success mean ± std, IQM with a 95% bootstrap interval,
/// mean steps), writing results, a report and PNG figures.
#[derive(Parser, Debug)]
#[command(name = "bench-suite", version, after_help = concat!(examples!(), exit_status!()))]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Train and score one agent over many seeds.
    #[command(
        after_help = concat!("Examples:\n  bench-suite run --agent best\n  bench-suite run --agent best --seeds 0..4 --episodes 300 --out results/quick", exit_status!())
    )]
    Run(RunArgs),
    /// Join the folders of shards (`run --shard i/n`) into one run folder.
    #[command(
        after_help = concat!("Example:\n  bench-suite merge results/best-shard-0 results/best-shard-1 --out results/best", exit_status!())
    )]
    Merge(MergeArgs),
    /// Run a named sweep of the report and write its table beside the report's numbers.
    #[command(
        after_help = concat!("Experiments: table1, table2, table3, regularization, portion, randomized, variants, l2-form, table3-batch-sum, generalization (see `bench-suite list`)\nExample:\n  bench-suite experiment table1 --out results/experiments", exit_status!())
    )]
    Experiment(ExperimentArgs),
    /// Compare run folders as rliable does: IQM, mean, median and optimality
    /// gap with 95% stratified bootstrap intervals, the probability of
    /// improvement of every pair, and performance profiles; per test set, the
    /// steps of successful episodes against the oracle's.
    #[command(after_help = concat!(compare_help!(), exit_status!()))]
    Compare(CompareArgs),
    /// List the agent presets and the experiments.
    #[command(after_help = exit_status!())]
    List,
    /// Pack every run folder under DIR: its seed files into one
    /// `seeds.jsonl.gz`, dropping what `redraw` makes again.
    #[command(after_help = concat!("Example:\n  bench-suite pack results/experiments", exit_status!()))]
    Pack(DirsArgs),
    /// Unpack every packed run folder under DIR back into `seeds/SEED.json`.
    #[command(after_help = concat!("Example:\n  bench-suite unpack bench-suite/runs/2026-12-16/fig1/best", exit_status!()))]
    Unpack(DirsArgs),
    /// Rebuild a run folder's summary and figures, or every table of an
    /// experiment root, from the stored seeds without training.
    #[command(after_help = concat!("Example:\n  bench-suite redraw bench-suite/runs/2026-12-16/fig1", exit_status!()))]
    Redraw(DirsArgs),
    /// Search hyperparameters of a preset (random search or successive
    /// halving), scoring every trial on held-out validation worlds that are
    /// never the test set, and write the best config as a file `--agent` takes.
    #[command(
        after_help = concat!(tune_help!(), exit_status!()),
        mut_arg("seeds", |a| a.default_value("0..3"))
    )]
    Tune(TuneArgs),
    /// Draw relevance maps along one episode of a run's checkpoint: at each
    /// step the 7 x 7 view, the relevance of every view pixel and memory
    /// feature for the Q-value of the action taken, and the Q-values.
    #[command(after_help = concat!(explain_help!(), exit_status!()))]
    Explain(ExplainArgs),
    /// Print a preset's full config as JSON (a file `--agent` accepts).
    #[command(
        after_help = concat!("Examples:\n  bench-suite show best\n  bench-suite show prop-ah --base text > prop-ah-text.json", exit_status!())
    )]
    Show(ShowArgs),
}

/// The options of `compare`.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Run folders (from `bench-suite run` or an experiment's arms), one
    /// algorithm each.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Also write compare.md, compare.json, compare.csv, profiles.png and
    /// profiles.svg (and, for two or more folders, poi.png and poi.svg; for
    /// each set some folder has checkpoints on, curves-SET.png and
    /// curves-SET.svg; for each set some folder succeeds on, steps-SET.png and
    /// steps-SET.svg, success against steps) to this folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// The test sets to compare over, comma-separated (default: every set all
    /// folders share, except train-worlds).
    #[arg(long, value_name = "A,B,..", value_delimiter = ',')]
    pub sets: Vec<String>,
    /// Bootstrap resamples per interval.
    #[arg(long, default_value_t = pathsearch_stats::BOOTSTRAP_REPS, value_name = "N", allow_hyphen_values = true, value_parser = reps_arg)]
    pub reps: usize,
    /// Seed of the bootstrap's ChaCha8 stream.
    #[arg(long, default_value_t = 0, value_name = "SEED", allow_hyphen_values = true, value_parser = whole_u64)]
    pub seed: u64,
    /// A goal to check in the steps tables and draw on the steps figures: a
    /// success IQM of at least SUCCESS (0..=1) with steps at most STEPS times
    /// the oracle's, such as 0.9,2.
    #[arg(long, value_name = "SUCCESS,STEPS", allow_hyphen_values = true, value_parser = crate::compare_steps::Goal::parse)]
    pub goal: Option<crate::compare_steps::Goal>,
}

/// The folders of `pack`, `unpack` and `redraw`.
#[derive(Args, Debug)]
pub struct DirsArgs {
    /// Run folders or experiment roots.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
}

/// The options of `show`.
#[derive(Args, Debug)]
pub struct ShowArgs {
    /// A preset name (see `bench-suite list`).
    pub preset: String,
    /// Build a table preset on `code` (the code-faithful `best`, default) or
    /// `text` (the text-literal `text`), as `experiment --base` does.
    #[arg(long, default_value = "code", value_name = "BASE")]
    pub base: String,
}

/// The options of the commands that train, `run` and `experiment`.
#[derive(Args, Debug, Clone)]
pub struct SweepArgs {
    /// Seeds: `A..B` (B excluded), `A..=B`, or a comma list `0,3,7`; each at
    /// most 2^31 - 1.
    #[arg(long, default_value = "0..20", value_name = "SEEDS", allow_hyphen_values = true, value_parser = seeds_arg)]
    pub seeds: Seeds,
    /// Training episodes per run (default: the config's, 1000).
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = positive_u32)]
    pub episodes: Option<u32>,
    /// Worker threads, 1..=1024 (default: every core). Results do not depend on it.
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = threads_arg)]
    pub threads: Option<usize>,
    /// Run only every n-th job, starting at job i (0 <= i < n): `--shard i/n`.
    #[arg(long, value_name = "I/N", value_parser = shard_arg)]
    pub shard: Option<(usize, usize)>,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
    /// The networks' kernel path: avx512, avx2-fma or portable (default: the
    /// fastest this machine supports). Only the speed depends on it; the results
    /// are the same bits on every path.
    #[arg(long, value_name = "PATH", value_parser = kernels_arg)]
    pub kernels: Option<agent::kernels::KernelPath>,
}

/// The options of `run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// A preset name, a reference policy (random, oracle, follow, guided,
    /// shortcut, frontier, frontier-sweep, planner, planner-sweep; see
    /// `bench-suite list`), a JSON config
    /// file, or a run folder's `config.json` (reruns that run: its agent,
    /// training worlds and test sets).
    #[arg(long, default_value = "best", value_name = "NAME|FILE.json")]
    pub agent: String,
    /// Training world: static, one-corner, rotated, rotated-any-angle,
    /// multi-corner, or a PNG file (scored only on the --testset files)
    /// [default: static].
    #[arg(long, value_name = "KIND")]
    pub world: Option<String>,
    /// For random kinds: `fresh` (a new world every episode, played in order; no
    /// episode meets a world twice and no two seeds share a world) or N (the
    /// training worlds of seeds 0..N, the same for every seed, one drawn per
    /// episode) [default: fresh].
    #[arg(long, value_name = "N|fresh")]
    pub train_worlds: Option<String>,
    /// Extra test set files (JSON from `worldgen testset`) to score on.
    #[arg(long, value_name = "FILE.json")]
    pub testset: Vec<PathBuf>,
    /// Output folder (default `results/<agent>-<UTC time>/`); an existing run
    /// folder of the same config is resumed.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Also write every checkpoint (each `checkpoint_every` episodes, and the final
    /// network) to `DIR/checkpoints/SEED-EPISODE.ckpt` (about 18 kB each).
    #[arg(long)]
    pub checkpoints: bool,
    /// The options every training command takes.
    #[command(flatten)]
    pub sweep: SweepArgs,
}

/// The options of `tune`.
#[derive(Args, Debug)]
pub struct TuneArgs {
    /// The preset whose config the trials vary (see `bench-suite list`).
    pub preset: String,
    /// The search space, a JSON file (see below).
    #[arg(long, value_name = "SPACE.json")]
    pub space: PathBuf,
    /// Trials to draw, 1..=10000.
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = trials_arg)]
    pub trials: usize,
    /// `random` (every trial for the full budget) or `halving` (successive
    /// halving over --rungs budgets, keeping the best 1/--eta at each).
    #[arg(long, default_value = "random", value_name = "METHOD")]
    pub method: String,
    /// halving: budgets, 2..=8; rung k trains --episodes / eta^(rungs-1-k).
    #[arg(long, default_value_t = 3, value_name = "R", value_parser = clap::value_parser!(u32).range(2..=8))]
    pub rungs: u32,
    /// halving: keep the best 1/eta of each rung, 2..=16.
    #[arg(long, default_value_t = 3, value_name = "E", value_parser = clap::value_parser!(u32).range(2..=16))]
    pub eta: u32,
    /// Seed of the trials' draws.
    #[arg(long, default_value_t = 0, value_name = "SEED", allow_hyphen_values = true, value_parser = whole_u64)]
    pub search_seed: u64,
    /// Training world kind (one with random worlds: its validation worlds are
    /// held out).
    #[arg(long, default_value = "multi-corner", value_name = "KIND")]
    pub world: String,
    /// `fresh` or N training worlds, as for `run`.
    #[arg(long, default_value = "fresh", value_name = "N|fresh")]
    pub train_worlds: String,
    /// Validation worlds, 1..=1000 (10 starts each).
    #[arg(long, default_value_t = 100, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub validation_worlds: u32,
    /// The search's folder (default `results/tune-<preset>-<UTC time>/`); an
    /// existing one of the same settings is resumed.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// The options every training command takes (`--seeds`: the seeds of
    /// every trial, default `0..3` here).
    #[command(flatten)]
    pub sweep: SweepArgs,
}

/// `--trials`: 1..=[`crate::tune::MAX_TRIALS`].
pub fn trials_arg(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if (1..=crate::tune::MAX_TRIALS).contains(&n) => Ok(n),
        _ => Err(format!(
            "must be a whole number of trials in 1..={}",
            crate::tune::MAX_TRIALS
        )),
    }
}

/// The options of `explain`.
#[derive(Args, Debug)]
pub struct ExplainArgs {
    /// A run folder with checkpoints (`bench-suite run --checkpoints`).
    #[arg(value_name = "RUN")]
    pub run: PathBuf,
    /// Start position `X,Y` in pixels: a valid start (its view shows the
    /// path and not the target).
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true, value_parser = start_arg)]
    pub start: (i32, i32),
    /// The run seed whose checkpoint is explained.
    #[arg(long, default_value_t = 0, value_name = "S", allow_hyphen_values = true, value_parser = whole_u64)]
    pub seed: u64,
    /// The checkpoint's training episode (default: the seed's last, the final
    /// network).
    #[arg(long, value_name = "E", allow_hyphen_values = true, value_parser = whole_u32)]
    pub episode: Option<u32>,
    /// The world: for a run on random worlds, I (world I of the kind's
    /// held-out set) or FILE.png; for a run on one world, FILE.png or
    /// nothing (the run's world).
    #[arg(long, value_name = "I|FILE.png")]
    pub world: Option<String>,
    /// grad-input (gradient x input), lrp-epsilon, or gradient (the
    /// sensitivity dQ/dx, not a decomposition of Q).
    #[arg(long, default_value = "grad-input", value_name = "METHOD", value_parser = method_arg)]
    pub method: agent::RelevanceMethod,
    /// Explain Q(s, a) - Q(s, b), b the best other action at each step,
    /// instead of Q(s, a): what decides the choice between close values.
    #[arg(long)]
    pub contrast: bool,
    /// The stabiliser of lrp-epsilon (> 0).
    #[arg(long, default_value_t = 0.01, value_name = "X", allow_hyphen_values = true, value_parser = positive_f64)]
    pub lrp_epsilon: f64,
    /// Exploration probability while playing the episode, in [0, 1] (0:
    /// greedy; the run's evaluation used its config's eval_epsilon).
    #[arg(long, default_value_t = 0.0, value_name = "P", allow_hyphen_values = true, value_parser = probability)]
    pub eval_epsilon: f32,
    /// The first step drawn (0-based); explain.json holds every step.
    #[arg(long, default_value_t = 0, value_name = "K", allow_hyphen_values = true, value_parser = whole_u32)]
    pub first: u32,
    /// How many steps the figure draws, 1..=64.
    #[arg(long, default_value_t = 12, value_name = "N", allow_hyphen_values = true, value_parser = steps_arg)]
    pub steps: u32,
    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// `--start X,Y`: two whole numbers (either may be negative: a start off
/// the map is refused later, naming the map's size).
pub fn start_arg(s: &str) -> Result<(i32, i32), String> {
    let bad = || format!("'{s}' is not X,Y (two whole numbers, e.g. 15,44)");
    let (x, y) = s.split_once(',').ok_or_else(bad)?;
    Ok((
        x.trim().parse().map_err(|_| bad())?,
        y.trim().parse().map_err(|_| bad())?,
    ))
}

/// `--method`: a relevance method's name.
pub fn method_arg(s: &str) -> Result<agent::RelevanceMethod, String> {
    s.parse().map_err(|e: agent::RelevanceError| e.to_string())
}

/// A whole number >= 0 that fits 32 bits.
pub fn whole_u32(s: &str) -> Result<u32, String> {
    let n = whole_u64(s)?;
    u32::try_from(n).map_err(|_| format!("'{s}' is larger than {}", u32::MAX))
}

/// A positive finite number (`--lrp-epsilon`).
pub fn positive_f64(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("'{s}' is not a positive number (e.g. 0.01)")),
    }
}

/// A probability in [0, 1] (`--eval-epsilon`).
pub fn probability(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!("'{s}' is not a probability in [0, 1]")),
    }
}

/// The most steps `explain --steps` draws.
pub const MAX_EXPLAIN_STEPS: u32 = 64;

/// `--steps` of `explain`: 1..=[`MAX_EXPLAIN_STEPS`].
pub fn steps_arg(s: &str) -> Result<u32, String> {
    match whole_u32(s)? {
        n if (1..=MAX_EXPLAIN_STEPS).contains(&n) => Ok(n),
        _ => Err(format!("must be in 1..={MAX_EXPLAIN_STEPS}")),
    }
}

/// The options of `merge`.
#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Shard folders.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Merged folder to write.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// The options of `experiment`.
#[derive(Args, Debug)]
pub struct ExperimentArgs {
    /// table1, table2, table3, regularization, portion, randomized, variants,
    /// l2-form, table3-batch-sum, or generalization (with --kind).
    pub name: String,
    /// generalization only: the kind of world, one-corner, rotated,
    /// rotated-any-angle or multi-corner.
    #[arg(long, value_name = "KIND")]
    pub kind: Option<String>,
    /// generalization only: with --kind rotated, turn by any angle (the same as
    /// --kind rotated-any-angle).
    #[arg(long)]
    pub any_angle: bool,
    /// generalization only: the presets to train, comma-separated (default
    /// best,visit-trace).
    #[arg(long, value_name = "A,B,..", value_delimiter = ',')]
    pub variants: Vec<String>,
    /// Root folder: one run folder per arm, shared between experiments so that an
    /// arm two experiments have in common is trained once (default `results/experiments`).
    #[arg(long, default_value = "results/experiments", value_name = "DIR")]
    pub out: PathBuf,
    /// What the table presets are variants of: `code` (the code-faithful
    /// `best`, default) or `text` (the text-literal `text`; the arms' folders
    /// and the table's files then carry `text`). Not for the ablation, which
    /// holds both, nor generalization (name the presets with --variants).
    #[arg(long, default_value = "code", value_name = "BASE")]
    pub base: String,
    /// The options every training command takes.
    #[command(flatten)]
    pub sweep: SweepArgs,
}

/// A whole number >= 1 for `--episodes` (a clear message for `-1` or `0`).
pub fn positive_u32(s: &str) -> Result<u32, String> {
    match s.trim().parse::<u32>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(_) if s.trim_start().starts_with('-') => {
            Err("must be a whole number >= 1, not negative".into())
        }
        Err(_) => Err(format!(
            "'{s}' is not a whole number (at most {})",
            u32::MAX
        )),
    }
}

/// The most worker threads `--threads` takes.
pub const MAX_THREADS: usize = 1024;

/// `--threads`: 1..=[`MAX_THREADS`].
pub fn threads_arg(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_THREADS).contains(&n) => Ok(n),
        _ => Err(format!(
            "must be a whole number of threads in 1..={MAX_THREADS}"
        )),
    }
}

/// `--shard i/n`, parsed by [`parse_shard`].
pub fn shard_arg(s: &str) -> Result<(usize, usize), String> {
    parse_shard(s).map_err(|e| e.to_string())
}

/// `--kernels`: a kernel path's name (whether this machine supports it is
/// checked when it is set).
pub fn kernels_arg(s: &str) -> Result<agent::kernels::KernelPath, String> {
    agent::kernels::KernelPath::from_name(s).ok_or_else(|| {
        let names: Vec<&str> = agent::kernels::KernelPath::ALL
            .iter()
            .map(|p| p.name())
            .collect();
        format!("unknown path (use one of {})", names.join(", "))
    })
}

/// `--seeds` as written and as the seeds it names.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Seeds {
    /// As written, e.g. `0..20` (a table's JSON records it so).
    pub text: String,
    /// The seeds, ascending and distinct ([`parse_seeds`]).
    pub list: Vec<u64>,
}

/// `--seeds`, parsed by [`parse_seeds`] (the message without the option's
/// name, which clap adds).
pub fn seeds_arg(s: &str) -> Result<Seeds, String> {
    let list = parse_seeds(s).map_err(|e| {
        let e = e.to_string();
        e.strip_prefix(&format!("--seeds '{s}': "))
            .unwrap_or(&e)
            .to_string()
    })?;
    Ok(Seeds {
        text: s.to_string(),
        list,
    })
}

/// A whole number >= 0 (a clear message for `-1`, which clap would call an
/// unexpected argument).
pub fn whole_u64(s: &str) -> Result<u64, String> {
    if s.trim_start().starts_with('-') {
        return Err("must be a whole number >= 0, not negative".into());
    }
    s.trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a whole number >= 0"))
}

/// `--reps`: a whole number >= 1.
pub fn reps_arg(s: &str) -> Result<usize, String> {
    if s.trim_start().starts_with('-') {
        return Err("must be a whole number >= 1, not negative".into());
    }
    match whole_u64(s)? {
        0 => Err("must be at least 1".into()),
        n => usize::try_from(n).map_err(|_| "too large".into()),
    }
}

/// Parses `A..B`, `A..=B` or `a,b,c` into ascending, distinct seeds.
pub fn parse_seeds(s: &str) -> Result<Vec<u64>> {
    let bad = || anyhow::anyhow!("--seeds '{s}': expected A..B, A..=B or a list like 0,3,7");
    let mut seeds: Vec<u64> = if let Some((a, b)) = s.split_once("..") {
        let a: u64 = a.trim().parse().map_err(|_| bad())?;
        let (b, inclusive) = match b.strip_prefix('=') {
            Some(b) => (b, true),
            None => (b, false),
        };
        let b: u64 = b.trim().parse().map_err(|_| bad())?;
        let end = if inclusive {
            b.checked_add(1).ok_or_else(bad)?
        } else {
            b
        };
        if end <= a {
            bail!("--seeds '{s}' is empty");
        }
        if end - a > 100_000 {
            bail!("--seeds '{s}' has more than 100000 seeds");
        }
        (a..end).collect()
    } else {
        s.split(',')
            .map(|x| x.trim().parse::<u64>().map_err(|_| bad()))
            .collect::<Result<_>>()?
    };
    seeds.sort_unstable();
    seeds.dedup();
    if let Some(&big) = seeds.iter().find(|&&x| x > MAX_RUN_SEED) {
        bail!("--seeds '{s}': seed {big} is above the largest run seed {MAX_RUN_SEED} (2^31 - 1), which keeps every run's fresh training worlds its own");
    }
    Ok(seeds)
}

/// Parses `i/n` with `0 <= i < n`.
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let bad = || anyhow::anyhow!("--shard '{s}': expected I/N with 0 <= I < N, e.g. 0/4");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// `config` with its training episodes set to `episodes` (`--episodes`, or a
/// table's recorded value), when given; at least 1.
pub fn set_episodes(config: &mut agent::Config, episodes: Option<u32>) -> Result<()> {
    if let Some(e) = episodes {
        if e == 0 {
            bail!("--episodes must be at least 1");
        }
        config.episodes = e;
    }
    Ok(())
}

/// The base of `--base` (or of a table's record): `code` or `text`.
pub fn base_from_name(name: &str) -> Option<agent::Base> {
    match name {
        "code" => Some(agent::Base::Code),
        "text" => Some(agent::Base::Text),
        _ => None,
    }
}

/// The name of a base in `--base` and in a table's record (`code`, `text`).
pub fn base_name(base: agent::Base) -> &'static str {
    match base {
        agent::Base::Code => "code",
        agent::Base::Text => "text",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_parse_as_ranges_and_lists() {
        assert_eq!(parse_seeds("0..3").unwrap(), vec![0, 1, 2]);
        assert_eq!(parse_seeds("2..=4").unwrap(), vec![2, 3, 4]);
        assert_eq!(parse_seeds("7, 3,3").unwrap(), vec![3, 7]);
        assert!(parse_seeds("5..5").is_err());
        assert!(parse_seeds("a..b").is_err());
        assert!(parse_seeds("1,x").is_err());
    }

    /// Seeds s and s + 2^31 used to get the same fresh training worlds (the
    /// world seed `s << 32` was cut to 63 bits): such seeds are refused now.
    #[test]
    fn run_seeds_that_would_share_fresh_worlds_are_refused() {
        assert_eq!(parse_seeds("2147483647").unwrap(), vec![MAX_RUN_SEED]);
        for bad in ["2147483648", "0,2147483648", "2147483640..2147483650"] {
            let e = parse_seeds(bad).unwrap_err().to_string();
            assert!(e.contains("largest run seed 2147483647"), "{bad}: {e}");
        }
    }

    #[test]
    fn shards_parse_and_reject_out_of_range() {
        assert_eq!(parse_shard("1/4").unwrap(), (1, 4));
        assert!(parse_shard("4/4").is_err());
        assert!(parse_shard("0/0").is_err());
        assert!(parse_shard("1-4").is_err());
    }
}
