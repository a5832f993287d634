//! `bench-suite`: trains and scores agents over many seeds in parallel and
//! reproduces the report's tables and figures.
//!
//! The flow: the command line becomes [`sweep::Arm`]s (an agent config, a training
//! world, test sets and a run folder) and their seeds; [`sweep::execute`] runs
//! every (arm, seed) job on a rayon pool, each job a pure function of its arm and
//! seed ([`job::run_job`]); each finished seed is written atomically to its run
//! folder; [`output::finish_run`] summarises the folder ([`results::Summary`]) and
//! draws the figures ([`plots`]); [`experiments`] turn several arms into one of
//! the report's tables.
//!
//! A thin binary: `main` maps errors to exit codes, `run` does the work.

mod compare;
mod compare_plot;
/// `print!` that never panics: a closed pipe ends the output quietly
/// ([`output::say`]).
macro_rules! out {
    ($($t:tt)*) => { $crate::output::say(&format!($($t)*)) };
}

/// `println!` that never panics ([`output::say`]).
macro_rules! outln {
    () => { $crate::output::say("\n") };
    ($($t:tt)*) => { $crate::output::say(&format!("{}\n", format_args!($($t)*))) };
}

mod experiments;
mod generalization;
mod job;
mod output;
mod plots;
mod progress;
mod results;
mod schema;
mod stats;
mod store;
mod sweep;
mod tidy;

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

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
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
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
    /// improvement of every pair, and performance profiles.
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
    /// Print a preset's full config as JSON (a file `--agent` accepts).
    #[command(
        after_help = concat!("Examples:\n  bench-suite show best\n  bench-suite show prop-ah --base text > prop-ah-text.json", exit_status!())
    )]
    Show(ShowArgs),
}

#[derive(Args, Debug)]
struct CompareArgs {
    /// Run folders (from `bench-suite run` or an experiment's arms), one
    /// algorithm each.
    #[arg(required = true, value_name = "DIR")]
    dirs: Vec<PathBuf>,
    /// Also write compare.md, compare.json, compare.csv, profiles.png and
    /// profiles.svg (and, for two or more folders, poi.png and poi.svg) to
    /// this folder.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// The test sets to compare over, comma-separated (default: every set all
    /// folders share, except train-worlds).
    #[arg(long, value_name = "A,B,..", value_delimiter = ',')]
    sets: Vec<String>,
    /// Bootstrap resamples per interval.
    #[arg(long, default_value_t = stats::BOOTSTRAP_REPS, value_name = "N", allow_hyphen_values = true, value_parser = reps_arg)]
    reps: usize,
    /// Seed of the bootstrap's ChaCha8 stream.
    #[arg(long, default_value_t = 0, value_name = "SEED", allow_hyphen_values = true, value_parser = whole_u64)]
    seed: u64,
}

#[derive(Args, Debug)]
struct DirsArgs {
    /// Run folders or experiment roots.
    #[arg(required = true, value_name = "DIR")]
    dirs: Vec<PathBuf>,
}

#[derive(Args, Debug)]
struct ShowArgs {
    /// A preset name (see `bench-suite list`).
    preset: String,
    /// Build a table preset on `code` (the code-faithful `best`, default) or
    /// `text` (the text-literal `text`), as `experiment --base` does.
    #[arg(long, default_value = "code", value_name = "BASE")]
    base: String,
}

/// Options shared by `run` and `experiment`.
#[derive(Args, Debug, Clone)]
pub struct Common {
    /// Seeds: `A..B` (B excluded), `A..=B`, or a comma list `0,3,7`; each at
    /// most 2^31 - 1.
    #[arg(long, default_value = "0..20", value_name = "SEEDS", allow_hyphen_values = true, value_parser = seeds_arg)]
    pub seeds: String,
    /// Training episodes per run (default: the config's, 1000).
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = positive_u32)]
    pub episodes: Option<u32>,
    /// Worker threads, 1..=1024 (default: every core). Results do not depend on it.
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = threads_arg)]
    pub threads: Option<usize>,
    /// Run only every n-th job, starting at job i (0 <= i < n): `--shard i/n`.
    #[arg(long, value_name = "I/N", value_parser = shard_arg)]
    pub shard: Option<String>,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
    /// The networks' kernel path: avx512, avx2-fma or portable (default: the
    /// fastest this machine supports). Only the speed depends on it; the results
    /// are the same bits on every path.
    #[arg(long, value_name = "PATH", value_parser = kernels_arg)]
    pub kernels: Option<String>,
}

/// Sets the kernel path of `--kernels` for the whole process.
fn set_kernels(name: Option<&str>) -> Result<()> {
    let Some(name) = name else {
        return Ok(());
    };
    let names: Vec<&str> = agent::kernels::KernelPath::ALL
        .iter()
        .map(|p| p.name())
        .collect();
    let path = agent::kernels::KernelPath::from_name(name).ok_or_else(|| {
        anyhow::anyhow!(
            "--kernels: unknown path '{name}' (use one of {})",
            names.join(", ")
        )
    })?;
    agent::kernels::set_default_path(path)?;
    Ok(())
}

#[derive(Args, Debug)]
struct RunArgs {
    /// A preset name, a reference policy (random, oracle, follow; see
    /// `bench-suite list`), a JSON config file, or a run folder's
    /// `config.json` (reruns that run: its agent, training worlds and test
    /// sets).
    #[arg(long, default_value = "best", value_name = "NAME|FILE.json")]
    agent: String,
    /// Training world: static, one-corner, rotated, rotated-any-angle,
    /// multi-corner, or a PNG file (scored only on the --testset files)
    /// [default: static].
    #[arg(long, value_name = "KIND")]
    world: Option<String>,
    /// For random kinds: `fresh` (a new world every episode, played in order; no
    /// episode meets a world twice and no two seeds share a world) or N (the
    /// training worlds of seeds 0..N, the same for every seed, one drawn per
    /// episode) [default: fresh].
    #[arg(long, value_name = "N|fresh")]
    train_worlds: Option<String>,
    /// Extra test set files (JSON from `worldgen testset`) to score on.
    #[arg(long, value_name = "FILE.json")]
    testset: Vec<PathBuf>,
    /// Output folder (default `results/<agent>-<UTC time>/`); an existing run
    /// folder of the same config is resumed.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Also write every checkpoint (each `checkpoint_every` episodes, and the final
    /// network) to `DIR/checkpoints/SEED-EPISODE.ckpt` (about 18 kB each).
    #[arg(long)]
    checkpoints: bool,
    #[command(flatten)]
    common: Common,
}

#[derive(Args, Debug)]
struct MergeArgs {
    /// Shard folders.
    #[arg(required = true, value_name = "DIR")]
    dirs: Vec<PathBuf>,
    /// Merged folder to write.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

#[derive(Args, Debug)]
struct ExperimentArgs {
    /// table1, table2, table3, regularization, portion, randomized, variants,
    /// l2-form, table3-batch-sum, or generalization (with --kind).
    name: String,
    /// generalization only: the kind of world, one-corner, rotated,
    /// rotated-any-angle or multi-corner.
    #[arg(long, value_name = "KIND")]
    kind: Option<String>,
    /// generalization only: with --kind rotated, turn by any angle (the same as
    /// --kind rotated-any-angle).
    #[arg(long)]
    any_angle: bool,
    /// generalization only: the presets to train, comma-separated (default
    /// best,visit-trace).
    #[arg(long, value_name = "A,B,..", value_delimiter = ',')]
    variants: Vec<String>,
    /// Root folder: one run folder per arm, shared between experiments so that an
    /// arm two experiments have in common is trained once (default `results/experiments`).
    #[arg(long, default_value = "results/experiments", value_name = "DIR")]
    out: PathBuf,
    /// What the table presets are variants of: `code` (the code-faithful
    /// `best`, default) or `text` (the text-literal `text`; the arms' folders
    /// and the table's files then carry `text`). Not for the ablation, which
    /// holds both, nor generalization (name the presets with --variants).
    #[arg(long, default_value = "code", value_name = "BASE")]
    base: String,
    #[command(flatten)]
    common: Common,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                // help on a closed pipe is still a success
                let mut text = e.render().to_string();
                if !text.ends_with('\n') {
                    text.push('\n');
                }
                output::say(&text);
                return ExitCode::SUCCESS;
            }
            eprintln!(
                "bench-suite: {} (see bench-suite --help)",
                worldgen::fsutil::one_line(&pathsearch_cli::usage_message(&e.render().to_string()))
            );
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // each cause once: a typed error that prints its source inline
            // would otherwise repeat it
            let mut msg = String::new();
            for c in e.chain().map(|c| c.to_string()) {
                if !msg.contains(&c) {
                    if !msg.is_empty() {
                        msg += ": ";
                    }
                    msg += &c;
                }
            }
            eprintln!("bench-suite: {}", worldgen::fsutil::one_line(&msg));
            let usage = e.chain().any(|c| c.is::<sweep::Usage>());
            ExitCode::from(if usage { 2 } else { 1 })
        }
    }
}

/// A whole number >= 1 for `--episodes` (a clear message for `-1` or `0`).
fn positive_u32(s: &str) -> Result<u32, String> {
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
const MAX_THREADS: usize = 1024;

/// `--threads`: 1..=[`MAX_THREADS`].
fn threads_arg(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_THREADS).contains(&n) => Ok(n),
        _ => Err(format!(
            "must be a whole number of threads in 1..={MAX_THREADS}"
        )),
    }
}

/// `--shard`, checked when parsed ([`sweep::parse_shard`]).
fn shard_arg(s: &str) -> Result<String, String> {
    sweep::parse_shard(s).map_err(|e| e.to_string())?;
    Ok(s.to_string())
}

/// `--kernels`, checked when parsed: a path name (whether this machine
/// supports it is checked when it is set).
fn kernels_arg(s: &str) -> Result<String, String> {
    let names: Vec<&str> = agent::kernels::KernelPath::ALL
        .iter()
        .map(|p| p.name())
        .collect();
    match agent::kernels::KernelPath::from_name(s) {
        Some(_) => Ok(s.to_string()),
        None => Err(format!("unknown path (use one of {})", names.join(", "))),
    }
}

/// `--seeds`, checked when parsed ([`sweep::parse_seeds`]) and kept as written.
fn seeds_arg(s: &str) -> Result<String, String> {
    sweep::parse_seeds(s).map_err(|e| {
        let e = e.to_string();
        e.strip_prefix(&format!("--seeds '{s}': "))
            .unwrap_or(&e)
            .to_string()
    })?;
    Ok(s.to_string())
}

/// A whole number >= 0 (a clear message for `-1`, which clap would call an
/// unexpected argument).
fn whole_u64(s: &str) -> Result<u64, String> {
    if s.trim_start().starts_with('-') {
        return Err("must be a whole number >= 0, not negative".into());
    }
    s.trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a whole number >= 0"))
}

/// `--reps`: a whole number >= 1.
fn reps_arg(s: &str) -> Result<usize, String> {
    if s.trim_start().starts_with('-') {
        return Err("must be a whole number >= 1, not negative".into());
    }
    match whole_u64(s)? {
        0 => Err("must be at least 1".into()),
        n => usize::try_from(n).map_err(|_| "too large".into()),
    }
}

fn run(cli: Cli) -> Result<()> {
    match &cli.command {
        Command::Run(a) => set_kernels(a.common.kernels.as_deref())?,
        Command::Experiment(a) => set_kernels(a.common.kernels.as_deref())?,
        _ => {}
    }
    match cli.command {
        Command::Run(a) => run_cmd(a),
        Command::Merge(a) => output::merge(&a.dirs, &a.out),
        Command::Compare(a) => compare::run(&a.dirs, &a.sets, a.reps, a.seed, a.out.as_deref()),
        Command::Experiment(a) => experiment_cmd(a),
        Command::Pack(a) => store::pack(&a.dirs),
        Command::Unpack(a) => store::unpack(&a.dirs),
        Command::Redraw(a) => store::redraw(&a.dirs),
        Command::Show(a) => {
            let base = parse_base(&a.base)?;
            let config = match agent::preset_on(&a.preset, base) {
                Ok(c) => c,
                Err(e) => sweep::usage!("{e}"),
            };
            outln!("{}", config.to_json());
            Ok(())
        }
        Command::List => {
            outln!("agents (presets; or pass a JSON config file):");
            outln!("  best            the report's best agent as the authors' code ran it (the default)");
            outln!("  text            the same agent as the report's text describes it (Table IV)");
            outln!("  clean           the code's optimiser and episode rules, textbook replay semantics");
            outln!("  (the table presets below are variants of the code-faithful best)");
            for p in agent::preset_names() {
                if !["best", "text", "clean"].contains(p) {
                    outln!("  {p}");
                }
            }
            outln!("reference policies (scored like agents, nothing trained):");
            outln!("  random          a uniformly random move every step");
            outln!("  oracle          a shortest route, knowing the whole world");
            outln!(
                "  follow          follows the path by view and own track, turns back at dead ends"
            );
            outln!("experiments:");
            for (name, what) in experiments::LIST {
                outln!("  {name:<15} {what}");
            }
            outln!(
                "  {:<15} held-out and training-world success against 1, 10, 100, 1000 and fresh training worlds (--kind KIND [--variants A,B])",
                "generalization"
            );
            Ok(())
        }
    }
}

/// `--base code|text`.
fn parse_base(base: &str) -> Result<agent::Base> {
    match base {
        "code" => Ok(agent::Base::Code),
        "text" => Ok(agent::Base::Text),
        other => sweep::usage!("--base '{other}': use code or text"),
    }
}

fn experiment_cmd(a: ExperimentArgs) -> Result<()> {
    if a.name != "generalization" {
        if a.kind.is_some() || a.any_angle || !a.variants.is_empty() {
            sweep::usage!(
                "--kind, --any-angle and --variants belong to the generalization experiment only"
            );
        }
        return experiments::run(&a.name, parse_base(&a.base)?, &a.out, &a.common);
    }
    if a.base != "code" {
        sweep::usage!("--base belongs to the table experiments; for generalization name the presets with --variants (for example --variants text)");
    }
    let Some(kind) = a.kind else {
        sweep::usage!(
            "generalization needs --kind: one-corner, rotated, rotated-any-angle or multi-corner"
        );
    };
    const KINDS: [&str; 4] = ["one-corner", "rotated", "rotated-any-angle", "multi-corner"];
    if !KINDS.contains(&kind.as_str()) {
        sweep::usage!(
            "--kind '{kind}' is not a kind with random worlds; use one of: {}",
            KINDS.join(", ")
        );
    }
    let world = match (a.any_angle, kind.as_str()) {
        (false, _) => kind,
        (true, "rotated") => "rotated-any-angle".to_string(),
        (true, other) => sweep::usage!("--any-angle applies to --kind rotated only, not '{other}'"),
    };
    let variants = if a.variants.is_empty() {
        generalization::DEFAULT_VARIANTS.map(String::from).to_vec()
    } else {
        a.variants
    };
    generalization::run(&world, &variants, &a.out, &a.common)
}

fn run_cmd(a: RunArgs) -> Result<()> {
    let rerun = sweep::read_run_config_file(&a.agent)?;
    let (label, mut config, reference, train) = match &rerun {
        Some(rc) => {
            if a.world.is_some() || a.train_worlds.is_some() {
                bail!("--agent {}: a run's config.json names its training worlds; leave out --world and --train-worlds", a.agent);
            }
            (
                rc.agent.clone(),
                rc.config.clone(),
                rc.reference,
                rc.train.clone(),
            )
        }
        None => {
            let (label, config, reference) = match sweep::parse_agent_arg(&a.agent)? {
                sweep::AgentArg::Preset(l, c) | sweep::AgentArg::File(l, c) => (l, c, None),
                sweep::AgentArg::Reference(r) => {
                    (r.name().to_string(), agent::Config::default(), Some(r))
                }
            };
            let train = sweep::TrainWorlds::parse(
                a.world.as_deref().unwrap_or("static"),
                a.train_worlds.as_deref().unwrap_or("fresh"),
            )?;
            (label, config, reference, train)
        }
    };
    if let Some(e) = a.common.episodes {
        if e == 0 {
            bail!("--episodes must be at least 1");
        }
        config.episodes = e;
    }
    let mut sets = sweep::default_sets(&train)?;
    for f in &a.testset {
        sets.push(sweep::load_testset(f).with_context(|| format!("test set {}", f.display()))?);
    }
    if let Some(rc) = &rerun {
        sweep::check_rerun_sets(rc, &sets).with_context(|| format!("--agent {}", a.agent))?;
    }
    if sets.is_empty() {
        bail!("a world from a file has no built-in test set; pass --testset FILE.json (from `worldgen testset --from-dir DIR`)");
    }
    let seeds = sweep::parse_seeds(&a.common.seeds)?;
    let shard = a
        .common
        .shard
        .as_deref()
        .map(sweep::parse_shard)
        .transpose()?;
    let out = a.out.unwrap_or_else(|| {
        PathBuf::from("results").join(format!("{label}-{}", output::utc_stamp()))
    });
    let mut arm = match reference {
        Some(r) => sweep::Arm::reference(r, train, sets, out)?,
        None => sweep::Arm::new(label, config, train, sets, out)?,
    };
    arm.save_checkpoints = a.checkpoints;
    let threads = a.common.threads;
    let arms = [arm];
    let report = sweep::execute(&arms, &seeds, shard, threads, a.common.quiet)?;
    for (arm, summary) in &report.arms {
        outln!(
            "{} on {}: {}",
            arm.label,
            arm.train.describe(),
            arm.dir.display()
        );
        out!("{}", summary.to_markdown());
    }
    outln!(
        "{} runs in {:.1} s elapsed ({} skipped as already done)",
        report.ran,
        report.elapsed_s,
        report.skipped
    );
    Ok(())
}
