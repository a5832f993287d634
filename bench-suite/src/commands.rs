//! The subcommands: [`run`] does what the parsed command line ([`Cli`]) asks,
//! calling the modules that do the work.

use crate::args::{
    base_from_name, set_episodes, Cli, Command, ExperimentArgs, ExplainArgs, RunArgs, TuneArgs,
};
use crate::arm::{check_rerun_sets, parse_agent_arg, read_run_config_file, AgentArg, Arm};
use crate::error::usage;
use crate::files::utc_stamp;
use crate::redraw;
use crate::sets::{default_sets, load_testset};
use crate::sweep::execute;
use crate::train_worlds::TrainWorlds;
use crate::{compare_output, experiments, explain, generalization, output, store, tune};
use anyhow::{bail, Context, Result};
use std::path::PathBuf;

/// Runs the command `cli` names.
pub fn run(cli: Cli) -> Result<()> {
    match &cli.command {
        Command::Run(a) => set_kernels(a.sweep.kernels)?,
        Command::Experiment(a) => set_kernels(a.sweep.kernels)?,
        Command::Tune(a) => set_kernels(a.sweep.kernels)?,
        _ => {}
    }
    match cli.command {
        Command::Run(a) => run_cmd(a),
        Command::Merge(a) => output::merge(&a.dirs, &a.out),
        Command::Compare(a) => {
            compare_output::run(&a.dirs, &a.sets, a.reps, a.seed, a.goal, a.out.as_deref())
        }
        Command::Experiment(a) => experiment_cmd(a),
        Command::Tune(a) => tune_cmd(a),
        Command::Pack(a) => store::pack(&a.dirs),
        Command::Unpack(a) => store::unpack(&a.dirs),
        Command::Redraw(a) => redraw::redraw(&a.dirs),
        Command::Explain(a) => explain_cmd(a),
        Command::Show(a) => {
            let base = parse_base(&a.base)?;
            let config = match agent::preset_on(&a.preset, base) {
                Ok(c) => c,
                Err(e) => usage!("{e}"),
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
            outln!("aliases (names the report's tables give a preset above):");
            for (alias, preset) in agent::ALIASES {
                outln!("  {alias:<19} = {preset}");
            }
            outln!("reference policies (scored like agents, nothing trained):");
            for r in agent::scripted::Scripted::ALL {
                outln!("  {:<15} {}", r.name(), r.description());
            }
            outln!("experiments:");
            for e in &experiments::EXPERIMENTS {
                outln!("  {:<15} {}", e.name, e.description);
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
    match base_from_name(base) {
        Some(b) => Ok(b),
        None => usage!("--base '{base}': use code or text"),
    }
}

/// `bench-suite experiment`.
fn experiment_cmd(a: ExperimentArgs) -> Result<()> {
    if a.name != "generalization" {
        if a.kind.is_some() || a.any_angle || !a.variants.is_empty() {
            usage!(
                "--kind, --any-angle and --variants belong to the generalization experiment only"
            );
        }
        return experiments::run(&a.name, parse_base(&a.base)?, &a.out, &a.sweep);
    }
    if a.base != "code" {
        usage!("--base belongs to the table experiments; for generalization name the presets with --variants (for example --variants text)");
    }
    let Some(kind) = a.kind else {
        usage!(
            "generalization needs --kind: one-corner, rotated, rotated-any-angle or multi-corner"
        );
    };
    const KINDS: [&str; 4] = ["one-corner", "rotated", "rotated-any-angle", "multi-corner"];
    if !KINDS.contains(&kind.as_str()) {
        usage!(
            "--kind '{kind}' is not a kind with random worlds; use one of: {}",
            KINDS.join(", ")
        );
    }
    let world = match (a.any_angle, kind.as_str()) {
        (false, _) => kind,
        (true, "rotated") => "rotated-any-angle".to_string(),
        (true, other) => usage!("--any-angle applies to --kind rotated only, not '{other}'"),
    };
    let variants = if a.variants.is_empty() {
        generalization::DEFAULT_VARIANTS.map(String::from).to_vec()
    } else {
        a.variants
    };
    generalization::run(&world, &variants, &a.out, &a.sweep)
}

/// `bench-suite explain`.
fn explain_cmd(a: ExplainArgs) -> Result<()> {
    let req = explain::Request {
        run: a.run,
        start: glam::IVec2::new(a.start.0, a.start.1),
        seed: a.seed,
        episode: a.episode,
        world: a.world,
        method: a.method,
        contrast: a.contrast,
        lrp_epsilon: a.lrp_epsilon,
        eval_epsilon: a.eval_epsilon,
        first: a.first,
        steps: a.steps,
    };
    let (e, world) = explain::explain(&req)?;
    let figure = crate::explain_plot::figure(&e, &world, req.first, req.steps)?;
    let out = &a.out;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    crate::files::write_json(&out.join("explain.json"), &e)?;
    figure.save(&out.join("explain.png"))?;
    outln!(
        "{} steps from ({}, {}), {}: {}",
        e.steps.len(),
        e.start[0],
        e.start[1],
        e.outcome,
        a.out.join("explain.png").display()
    );
    Ok(())
}

/// `bench-suite run`.
fn run_cmd(a: RunArgs) -> Result<()> {
    let rerun = read_run_config_file(&a.agent)?;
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
            let (label, config, reference) = match parse_agent_arg(&a.agent)? {
                AgentArg::Preset(l, c) | AgentArg::File(l, c) => (l, c, None),
                AgentArg::Reference(r) => (r.name().to_string(), agent::Config::default(), Some(r)),
            };
            let train = TrainWorlds::parse(
                a.world.as_deref().unwrap_or("static"),
                a.train_worlds.as_deref().unwrap_or("fresh"),
            )?;
            (label, config, reference, train)
        }
    };
    set_episodes(&mut config, a.sweep.episodes)?;
    let mut sets = default_sets(&train)?;
    for f in &a.testset {
        let set = load_testset(f).with_context(|| format!("test set {}", f.display()))?;
        // scores are kept by set name: a second set of the same name would
        // take the first one's place in every table
        if sets.iter().any(|s| s.set.name == set.set.name) {
            bail!(
                "test set {}: its name {:?} is taken by another set of this run (scores are kept by name); give it another \"name\" in the file (worldgen testset --name NAME), or leave it out if it is that set",
                f.display(),
                set.set.name
            );
        }
        sets.push(set);
    }
    if let Some(rc) = &rerun {
        check_rerun_sets(rc, &sets).with_context(|| format!("--agent {}", a.agent))?;
    }
    if sets.is_empty() {
        bail!("a world from a file has no built-in test set; pass --testset FILE.json (from `worldgen testset --from-dir DIR`)");
    }
    let out = a
        .out
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{label}-{}", utc_stamp())));
    let mut arm = match reference {
        Some(r) => Arm::reference(r, train, sets, out)?,
        None => Arm::new(label, config, train, sets, out)?,
    };
    arm.save_checkpoints = a.checkpoints;
    let arms = [arm];
    let report = execute(
        &arms,
        &a.sweep.seeds.list,
        a.sweep.shard,
        a.sweep.threads,
        a.sweep.quiet,
    )?;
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

/// `bench-suite tune`.
fn tune_cmd(a: TuneArgs) -> Result<()> {
    let base = match agent::preset(&a.preset) {
        Ok(c) => c,
        Err(e) => usage!("{e}"),
    };
    let method = match a.method.as_str() {
        "random" => tune::Method::Random,
        "halving" => tune::Method::Halving {
            rungs: a.rungs,
            eta: a.eta,
        },
        other => usage!("--method '{other}': use random or halving"),
    };
    let space = tune::Space::read(&a.space, &base)?;
    let seeds = a.sweep.seeds.list.clone();
    let episodes = a.sweep.episodes.unwrap_or(base.episodes);
    let settings = tune::TuneSettings {
        preset: a.preset.clone(),
        space: serde_json::to_value(&space.0)?,
        trials: a.trials,
        method,
        search_seed: a.search_seed,
        world: a.world.clone(),
        train_worlds: a.train_worlds.clone(),
        seeds,
        episodes,
        validation_worlds: a.validation_worlds,
    };
    let out = a.out.unwrap_or_else(|| {
        PathBuf::from("results").join(format!("tune-{}-{}", a.preset, utc_stamp()))
    });
    tune::tune(
        &settings,
        &base,
        &space,
        tune::TuneRun {
            out: &out,
            shard: a.sweep.shard,
            threads: a.sweep.threads,
            quiet: a.sweep.quiet,
        },
    )
}

/// Sets the kernel path of `--kernels` for the whole process.
fn set_kernels(path: Option<agent::kernels::KernelPath>) -> Result<()> {
    if let Some(path) = path {
        agent::kernels::set_default_path(path)?;
    }
    Ok(())
}
