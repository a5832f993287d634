//! The generalization experiment, after Procgen's protocol: train on
//! N worlds of a kind (N in 1, 10, 100, 1000, and a new world every episode), all
//! from the training seed range, and score the final network on the held-out set
//! of the kind (100 worlds x 10 starts from the test range, every start's route
//! passing a corner) and on its own training worlds (the generalization gap).
//!
//! Every (variant, N) point is an arm with its own run folder under
//! `ROOT/generalization-KIND/VARIANT/n-N` (or `.../fresh`), so an interrupted
//! experiment resumes where it stopped and a point can be inspected like any
//! `bench-suite run`. The reference policies `random`, `oracle` and `follow` are
//! scored on the same held-out set.

use crate::args::{parse_seeds, set_episodes, SweepArgs};
use crate::arm::{Arm, Scripted};
use crate::error::usage;
use crate::files::{write_file, write_json};
use crate::plots;
use crate::results::{iqm_ci, pm, SetSummary, Summary};
use crate::sets::{default_sets, TRAIN_WORLDS};
use crate::sweep::execute;
use crate::tables::{
    check_complete, not_comparable, not_comparable_line, Recorded, RecordedCommand, Session,
    SummaryCache, TableFile,
};
use crate::train_worlds::TrainWorlds;
use anyhow::{bail, Context, Result};
use serde::Serialize;
use std::path::Path;

/// The training-world counts of the curve; `None` is a new world every episode.
pub const POINTS: [Option<u32>; 5] = [Some(1), Some(10), Some(100), Some(1000), None];

/// The variants trained when `--variants` is not given.
pub const DEFAULT_VARIANTS: [&str; 2] = ["best", "visit-trace"];

/// What the report says about random worlds of a kind (IV-D), as text.
fn report_figure(world: &str) -> &'static str {
    match world {
        "one-corner" => "about 0.35 (one-corner worlds)",
        "multi-corner" => "about 0.20",
        "rotated" | "rotated-any-angle" => "about 0.35 on one-corner worlds",
        _ => "-",
    }
}

/// One row of the experiment's table and JSON.
#[derive(Clone, Debug, Serialize)]
struct GeneralizationRow {
    /// Preset or reference policy.
    variant: String,
    /// Training worlds: the count, or `fresh`.
    train_worlds: String,
    /// Seeds summarised.
    seeds: usize,
    /// Seeds that diverged.
    diverged: usize,
    /// The held-out set's summary.
    heldout: Option<SetSummary>,
    /// The summary on the run's own training worlds.
    train: Option<SetSummary>,
    /// Run time of all seeds together, seconds.
    run_time_s: f64,
}

/// Runs the experiment for `world` (a kind, or `rotated-any-angle`) with the
/// presets `variants`.
pub fn run(world: &str, variants: &[String], root: &Path, sweep: &SweepArgs) -> Result<()> {
    let plan = plan(world, variants, root, sweep.episodes, None)?;
    let report = execute(
        &plan.arms,
        &sweep.seeds.list,
        sweep.shard,
        sweep.threads,
        sweep.quiet,
    )?;
    let recorded = Recorded {
        command: RecordedCommand {
            experiment: "generalization".into(),
            base: "code".into(),
            seeds: sweep.seeds.text.clone(),
            episodes: sweep.episodes,
            kind: Some(world.to_string()),
            variants: variants.to_vec(),
        },
        session: Session {
            ran: report.ran,
            skipped: report.skipped,
            elapsed_s: report.elapsed_s,
            threads: sweep.threads.unwrap_or_else(rayon::current_num_threads),
        },
    };
    let md = write_table(&plan, &report.arms, &recorded)?;
    out!("{md}");
    outln!("figure: {}", plan.base.join("generalization.png").display());
    Ok(())
}

/// Redraws `ROOT/generalization-KIND/generalization.*` from the stored seeds of
/// the command `recorded`, without training: every point's folder must exist
/// and hold every seed. Returns the table's Markdown.
pub fn redraw(root: &Path, recorded: &Recorded, cache: &mut SummaryCache) -> Result<String> {
    let c = &recorded.command;
    let Some(world) = c.kind.as_deref() else {
        bail!("a generalization table without its kind; its JSON must record command.kind");
    };
    let seeds = parse_seeds(&c.seeds)?;
    let plan = plan(world, &c.variants, root, c.episodes, Some(&seeds))?;
    let mut summaries = Vec::new();
    for arm in &plan.arms {
        summaries.push((arm, cache.summary(arm)?));
    }
    write_table(&plan, &summaries, recorded)
}

/// The run folders of the generalization table the command `recorded` wrote
/// under `root`.
pub fn folders(root: &Path, recorded: &Recorded) -> Result<Vec<std::path::PathBuf>> {
    let Some(world) = recorded.command.kind.as_deref() else {
        bail!("a generalization table without its kind; its JSON must record command.kind");
    };
    let base = root.join(format!("generalization-{world}"));
    let mut out = Vec::new();
    for v in &recorded.command.variants {
        for p in POINTS {
            out.push(base.join(v).join(match p {
                Some(n) => format!("n-{n}"),
                None => "fresh".to_string(),
            }));
        }
    }
    for r in Scripted::REFERENCES {
        out.push(base.join(r.name()));
    }
    Ok(out)
}

/// The arms of one generalization experiment and what its table needs.
struct Plan {
    world: String,
    variants: Vec<String>,
    heldout: String,
    base: std::path::PathBuf,
    episodes: u32,
    arms: Vec<Arm>,
    labels: Vec<(String, String)>,
}

/// Checks every argument, then makes the arms (their run folders where
/// missing; with `complete`, every folder must exist and hold those seeds).
fn plan(
    world: &str,
    variants: &[String],
    root: &Path,
    episodes: Option<u32>,
    complete: Option<&[u64]>,
) -> Result<Plan> {
    if variants.is_empty() {
        bail!("--variants needs at least one preset");
    }
    let probe = TrainWorlds::parse(world, "1")?;
    if probe == TrainWorlds::Static {
        bail!("--kind static has one world; use one-corner, rotated, rotated-any-angle or multi-corner");
    }
    let heldout = probe
        .heldout_set()
        .expect("a random kind has a held-out set");
    let base = root.join(format!("generalization-{world}"));
    // every argument is checked before the first run folder is made
    let mut configs = Vec::new();
    for v in variants {
        if Scripted::from_name(v).is_some() {
            usage!("--variants takes presets; the reference policies are always scored");
        }
        let mut config = match agent::preset(v) {
            Ok(c) => c,
            Err(e) => usage!("--variants: {e}"),
        };
        set_episodes(&mut config, episodes)?;
        config.validate().with_context(|| format!("agent {v}"))?;
        configs.push(config);
    }
    let mut points = Vec::new();
    for (v, config) in variants.iter().zip(&configs) {
        for p in POINTS {
            let (tw, folder) = match p {
                Some(n) => (n.to_string(), format!("n-{n}")),
                None => ("fresh".to_string(), "fresh".to_string()),
            };
            points.push((v.clone(), config.clone(), tw, base.join(v).join(folder)));
        }
    }
    for r in Scripted::REFERENCES {
        points.push((
            r.name().to_string(),
            agent::Config::default(),
            "-".to_string(),
            base.join(r.name()),
        ));
    }
    if let Some(seeds) = complete {
        for (_, _, _, dir) in &points {
            check_complete(dir, seeds)?;
        }
    }
    let mut arms = Vec::new();
    let mut labels = Vec::new();
    for (v, config, tw, dir) in points {
        let reference = tw == "-";
        let train = TrainWorlds::parse(world, if reference { "1" } else { &tw })?;
        let sets = default_sets(&train)?;
        let mut arm = match Scripted::from_name(&v).filter(|_| reference) {
            Some(r) => Arm::reference(r, train, sets, dir)?,
            None => Arm::new(v.clone(), config, train, sets, dir)?,
        };
        arm.score_train_worlds = !reference;
        arms.push(arm);
        labels.push((v, tw));
    }
    Ok(Plan {
        world: world.to_string(),
        variants: variants.to_vec(),
        heldout,
        base,
        episodes: episodes.unwrap_or(agent::Config::default().episodes),
        arms,
        labels,
    })
}

/// Writes `generalization.{md,json,png}` and `generalization-scores.csv` of a
/// plan from its arms' summaries; returns the Markdown.
fn write_table(plan: &Plan, arms: &[(&Arm, Summary)], recorded: &Recorded) -> Result<String> {
    let (world, variants, heldout, base, episodes, labels) = (
        plan.world.as_str(),
        &plan.variants,
        &plan.heldout,
        &plan.base,
        plan.episodes,
        &plan.labels,
    );
    let threads = recorded.session.threads;
    let rows: Vec<GeneralizationRow> = arms
        .iter()
        .zip(labels)
        .map(|((_, s), (v, tw))| row(v, tw, s, heldout))
        .collect();
    let mut md = format!(
        "### generalization: {world}\n\nTrained on N {world} training worlds (seeds 0..N; `fresh`: a new world every episode) for {episodes} episodes, scored with epsilon 0.1 on the held-out set `{heldout}` (100 worlds from the test seed range x up to 10 starts whose route passes a corner) and on the run's training worlds (`train`: up to 100 of them, up to 1000 starts in all, same start rule). The report's figure for random worlds: {}.\n\n",
        report_figure(world)
    );
    // the learners' runs (the reference policies train nothing)
    let learners: Vec<(&GeneralizationRow, &Arm)> = rows
        .iter()
        .zip(arms)
        .filter(|(r, _)| r.train_worlds != "-")
        .map(|(r, (a, _))| (r, *a))
        .collect();
    let not_comparable = not_comparable(
        &learners.iter().map(|(r, _)| r.seeds).collect::<Vec<_>>(),
        &learners
            .iter()
            .map(|(_, a)| a.config.episodes)
            .collect::<Vec<_>>(),
    );
    md += &not_comparable_line(not_comparable.as_deref());
    md += &table(&rows);
    md += &format!(
        "\nSeeds {}; {} runs trained now in {:.0} s elapsed on {threads} threads ({} already done and reused); run time summed over all runs: {:.0} s.\n",
        recorded.command.seeds,
        recorded.session.ran,
        recorded.session.elapsed_s,
        recorded.session.skipped,
        rows.iter().map(|r| r.run_time_s).sum::<f64>()
    );
    write_file(&base.join("generalization.md"), md.as_bytes())?;
    write_json(
        &base.join("generalization.json"),
        &TableFile {
            command: recorded.command.clone(),
            session: recorded.session.clone(),
            not_comparable,
            rows: &rows,
        },
    )?;
    write_file(
        &base.join("generalization-scores.csv"),
        &crate::tidy::experiment_scores(arms.iter().zip(labels).map(|((a, _), (v, tw))| {
            let name = if tw == "-" {
                v.clone()
            } else {
                format!("{v}/{tw}")
            };
            (name, a.dir.as_path())
        }))?,
    )?;
    plot(world, episodes, variants, &rows)?.save(&base.join("generalization.png"))?;
    Ok(md)
}

fn row(variant: &str, train_worlds: &str, s: &Summary, heldout: &str) -> GeneralizationRow {
    GeneralizationRow {
        variant: variant.into(),
        train_worlds: train_worlds.into(),
        seeds: s.seeds.len(),
        diverged: s.diverged.len(),
        heldout: s.sets.get(heldout).cloned(),
        train: s.sets.get(TRAIN_WORLDS).cloned(),
        run_time_s: s.wall_s,
    }
}

fn table(rows: &[GeneralizationRow]) -> String {
    let oracle = rows
        .iter()
        .find(|r| r.variant == "oracle")
        .and_then(|r| r.heldout.as_ref())
        .map(|h| h.steps_all_mean);
    let mut s = String::from(
        "| agent | training worlds | train: mean ± std | held-out: mean ± std | held-out: IQM [95% CI] | gap (train - held-out) | held-out steps (successes) | steps / oracle | run time, s (all seeds) | diverged |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let f = |v: Option<f64>, d: usize| v.map_or("-".to_string(), |v| format!("{v:.d$}"));
    for r in rows {
        let h = r.heldout.as_ref();
        let t = r.train.as_ref();
        let steps = h.and_then(|h| h.steps_mean);
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {:.0} | {}/{} |\n",
            r.variant,
            r.train_worlds,
            t.map_or("-".into(), |t| pm(t.success_mean, t.success_std)),
            h.map_or("-".into(), |h| pm(h.success_mean, h.success_std)),
            h.map_or("-".into(), |h| iqm_ci(
                h.success_iqm,
                h.success_iqm_lo,
                h.success_iqm_hi
            )),
            f(t.zip(h).map(|(t, h)| t.success_mean - h.success_mean), 2),
            f(steps, 1),
            f(steps.zip(oracle).map(|(s, o)| s / o), 2),
            r.run_time_s,
            r.diverged,
            r.seeds,
        );
    }
    s
}

/// Held-out IQM and train-world IQM (each with its 95% stratified bootstrap
/// band) against the number of training worlds, one colour per variant
/// (held-out solid, training worlds dashed); `fresh` is a triangle at
/// x = episodes (the number of distinct worlds it met), with its own legend
/// entry; the reference policies are horizontal lines of their own colour
/// and dash pattern each (follow long dashes, random short dashes, oracle
/// dots, drawn in that order so that equal lines all show).
fn plot(
    world: &str,
    episodes: u32,
    variants: &[String],
    rows: &[GeneralizationRow],
) -> Result<plots::Figure> {
    let x = |tw: &str| -> f64 {
        if tw == "fresh" {
            f64::from(episodes)
        } else {
            tw.parse().unwrap_or(f64::NAN)
        }
    };
    let x_max = f64::from(episodes).max(1000.0);
    let seeds = rows.iter().map(|r| r.seeds).max().unwrap_or(0);
    let band_label = format!("bands: 95% bootstrap CI of the IQM over {seeds} seeds");
    let mut series = Vec::new();
    let iqm = |s: Option<&SetSummary>| s.map_or(f64::NAN, |h| h.success_iqm);
    let band = |fixed: &[&GeneralizationRow],
                pick: fn(&GeneralizationRow) -> Option<&SetSummary>| {
        fixed
            .iter()
            .map(|r| {
                let h = pick(r);
                (
                    x(&r.train_worlds),
                    h.map_or(f64::NAN, |h| h.success_iqm_lo),
                    h.map_or(f64::NAN, |h| h.success_iqm_hi),
                )
            })
            .collect()
    };
    for (i, v) in variants.iter().enumerate() {
        let mine: Vec<&GeneralizationRow> = rows.iter().filter(|r| &r.variant == v).collect();
        let fixed: Vec<&GeneralizationRow> = mine
            .iter()
            .copied()
            .filter(|r| r.train_worlds != "fresh")
            .collect();
        series.push(plots::Series {
            label: format!("{v}: held-out"),
            points: fixed
                .iter()
                .map(|r| (x(&r.train_worlds), iqm(r.heldout.as_ref())))
                .collect(),
            band: Some(band(&fixed, |r| r.heldout.as_ref())),
            band_label: (i == 0).then(|| band_label.clone()),
            color: Some(i),
            stroke: plots::Stroke::Solid,
        });
        series.push(plots::Series {
            label: format!("{v}: training worlds"),
            points: fixed
                .iter()
                .map(|r| (x(&r.train_worlds), iqm(r.train.as_ref())))
                .collect(),
            band: Some(band(&fixed, |r| r.train.as_ref())),
            band_label: None,
            color: Some(i),
            stroke: plots::Stroke::Dashed,
        });
        if let Some(r) = mine.iter().find(|r| r.train_worlds == "fresh") {
            series.push(plots::Series {
                label: format!("{v}: a fresh world every episode ({episodes} worlds), held-out"),
                points: vec![(x("fresh"), iqm(r.heldout.as_ref()))],
                color: Some(i),
                stroke: plots::Stroke::Marker,
                ..Default::default()
            });
        }
    }
    // follow, random, then oracle (dotted) on top, so equal lines all show
    let rank = |v: &str| match v {
        "follow" => 0,
        "oracle" => 2,
        _ => 1,
    };
    let mut refs: Vec<&GeneralizationRow> = rows.iter().filter(|r| r.train_worlds == "-").collect();
    refs.sort_by_key(|r| rank(&r.variant));
    for (k, r) in refs.into_iter().enumerate() {
        if let Some(h) = &r.heldout {
            let stroke = match r.variant.as_str() {
                "follow" => plots::Stroke::LongDash,
                "oracle" => plots::Stroke::Dotted,
                _ => plots::Stroke::Dashed,
            };
            series.push(plots::Series {
                label: format!("{} (reference policy)", r.variant),
                points: vec![(1.0, h.success_iqm), (x_max, h.success_iqm)],
                color: Some(variants.len() + k),
                stroke,
                ..Default::default()
            });
        }
    }
    plots::multi_line(
        &format!("generalization on {world}: IQM success over seeds"),
        "training worlds (log scale)",
        "success (IQM over seeds)",
        &series,
        true,
        // a little above 1, so lines at 1 do not hide in the frame
        Some((0.0, 1.04)),
    )
}
