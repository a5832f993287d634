//! Run folders on disk: the summary, report and figures of a folder, and
//! merging shard folders.

use crate::arm::{read_run_config, RunConfig};
use crate::files::{version_info, write_file, write_json};
use crate::plots;
use crate::results::{SeedResult, Summary};
use crate::seed_files::{is_packed, read_seeds, seed_file_bytes, PACKED, SEEDS_DIR};
use crate::tidy;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use worldgen::testset::WorldSource;
use worldgen::World;

/// Summarises a run folder from its seed files: writes `summary.json`,
/// `summary.csv`, the tidy `scores.csv` and `train.csv` ([`crate::tidy`]),
/// `report.md` and the figures, and returns the summary.
pub fn finish_run(dir: &Path, label: &str) -> Result<Summary> {
    let results = read_seeds(dir)?;
    let summary = Summary::new(label, &results);
    let rc = read_run_config(dir)?;
    write_json(&dir.join("summary.json"), &summary)?;
    write_file(&dir.join("summary.csv"), &summary.to_csv()?)?;
    write_file(
        &dir.join("scores.csv"),
        &crate::files::to_csv(&tidy::score_rows(label, &results))?,
    )?;
    let eps = &rc.config.epsilon;
    let episodes = rc.config.episodes;
    // the actor-critic explores by sampling its policy: no epsilon
    let greedy_share = rc.config.actor_critic.is_none();
    let epsilon_at = |e| {
        if greedy_share {
            eps.at(e, episodes)
        } else {
            0.0
        }
    };
    write_file(
        &dir.join("train.csv"),
        &crate::files::to_csv(&tidy::train_rows(label, &results, epsilon_at))?,
    )?;
    let (figures, no_curve) = draw_figures(dir, &rc, &summary, &results, rc.reference.is_some())?;
    let mut md = format!(
        "# {label}\n\nTrained on {} for {} episodes; {} seeds ({}).\n\n",
        rc.train.describe(),
        rc.config.episodes,
        summary.seeds.len(),
        seed_list(&summary.seeds)
    );
    md += &summary.to_markdown();
    md += &format!(
        "\nTraining: {} environment steps, {:.1} s of run time in all (summed over seeds), mean final max |Q| {:.3}.\n\n",
        summary.env_steps, summary.wall_s, summary.final_max_q_mean
    );
    if let Some(line) = every_start_line(&results) {
        md += &line;
    }
    md += "Success is the share of a test set's starts from which an agent reached the target (evaluation with the config's epsilon); mean ± std are over seeds (population std, as the report); IQM is the interquartile mean over seeds with a 95% percentile bootstrap interval over the seeds of that test set (2000 resamples; one stratum, so a plain bootstrap); steps are the mean length of successful episodes (the report's statistic) and of all episodes.\n\n";
    md += no_curve.as_deref().unwrap_or("");
    for (file, caption) in &figures {
        md += &format!("![{caption}]({file})\n\n");
    }
    md += &format!("## Config\n\n```json\n{}\n```\n", rc.config.to_json());
    write_file(&dir.join("report.md"), md.as_bytes())?;
    Ok(summary)
}

fn seed_list(seeds: &[u64]) -> String {
    match (seeds.first(), seeds.last()) {
        (Some(a), Some(b)) if (b - a) as usize + 1 == seeds.len() => format!("{a}..={b}"),
        _ => format!("{seeds:?}"),
    }
}

/// The world a seed result names; a file that is not where the result says (a
/// copied or moved run folder) is looked for where the run's config names its
/// training world, and must have the sha256 recorded there.
fn world_of(source: &WorldSource, dir: &Path, rc: &RunConfig) -> Option<World> {
    match source {
        WorldSource::Spec(spec) => Some(spec.generate()),
        WorldSource::File(f) => {
            let p = PathBuf::from(f);
            let p = if p.is_absolute() { p } else { dir.join(p) };
            if let Some(w) = std::fs::read(p)
                .ok()
                .and_then(|b| World::from_png(&b, None).ok())
            {
                return Some(w);
            }
            match &rc.train {
                crate::train_worlds::TrainWorlds::File { path, sha256 } => {
                    let w = World::from_png(&std::fs::read(path).ok()?, None).ok()?;
                    (&w.sha256() == sha256).then_some(w)
                }
                _ => None,
            }
        }
    }
}

/// `From every valid start ...: mean ± std over N seeds.` for runs on one world.
fn every_start_line(results: &[SeedResult]) -> Option<String> {
    let maps: Vec<Vec<(glam::IVec2, bool)>> = results
        .iter()
        .filter_map(|r| r.start_map.as_ref())
        .map(|m| m.outcomes())
        .filter(|o| !o.is_empty())
        .collect();
    let n = maps.first()?.len();
    let rates: Vec<f64> = maps
        .iter()
        .map(|o| o.iter().filter(|x| x.1).count() as f64 / o.len() as f64)
        .collect();
    let (mean, std) = pathsearch_stats::mean_std(&rates);
    Some(format!(
        "From every valid start of the training world ({n} starts; `start_map.png` shows where): success {} over {} seeds.\n\n",
        crate::results::pm(mean, std),
        rates.len()
    ))
}

/// The per-start success rates over the seeds whose start maps agree with the
/// lowest seed's (same world, same starts): (world, starts, rates, seeds).
fn start_rates(
    results: &[SeedResult],
    dir: &Path,
    rc: &RunConfig,
) -> Option<(World, Vec<glam::IVec2>, Vec<f64>, usize)> {
    let first = results.iter().find_map(|r| r.start_map.as_ref())?;
    let maps: Vec<_> = results
        .iter()
        .filter_map(|r| r.start_map.as_ref())
        .filter(|m| m.same_starts(first))
        .collect();
    let world = world_of(&first.world, dir, rc)?;
    let starts: Vec<glam::IVec2> = first.outcomes().into_iter().map(|(p, _)| p).collect();
    if starts.is_empty() {
        return None;
    }
    let mut rates = vec![0.0; starts.len()];
    for m in &maps {
        for (r, (_, ok)) in rates.iter_mut().zip(m.outcomes()) {
            *r += f64::from(u8::from(ok));
        }
    }
    for r in &mut rates {
        *r /= maps.len() as f64;
    }
    Some((world, starts, rates, maps.len()))
}

/// A run's figures as (file, caption) for report.md, and a note on a figure
/// left out.
type Figures = (Vec<(String, String)>, Option<String>);

/// Seed of the bootstrap bands of the learning curve.
const CURVE_BOOTSTRAP_SEED: u64 = 0x5EED_C0DE;

/// Draws the run's figures (each as PNG and SVG) and returns their files and
/// captions for report.md; a reference policy (`reference`) gets no
/// learning curve, and the returned note says so.
fn draw_figures(
    dir: &Path,
    rc: &RunConfig,
    summary: &Summary,
    results: &[SeedResult],
    reference: bool,
) -> Result<Figures> {
    let mut figures = Vec::new();
    let mut note = None;
    // Fig. 4: learning curve on `standard`, else the first test set
    let first = summary
        .sets
        .keys()
        .find(|k| *k == "standard")
        .or(summary.sets.keys().next());
    if let (Some(set), true) = (first, reference) {
        note = Some(format!(
            "No learning curve: {} is a reference policy; it does not learn, so it has one score per seed, not a curve (its scores on {set} are above).\n\n",
            summary.agent
        ));
    } else if let Some(set) = first {
        // per checkpoint, every seed's success and steps (successful episodes)
        let mut per: std::collections::BTreeMap<u32, (Vec<f64>, Vec<f64>)> = Default::default();
        for r in results {
            for c in &r.curve {
                if let Some(sc) = c.sets.get(set) {
                    let e = per.entry(c.episode).or_default();
                    e.0.push(sc.success);
                    e.1.extend(sc.steps_success);
                }
            }
        }
        if !per.is_empty() {
            let n = summary.seeds.len();
            let succ: Vec<(f64, Vec<f64>)> = per
                .iter()
                .map(|(e, v)| (f64::from(*e), v.0.clone()))
                .collect();
            let steps: Vec<(f64, Vec<f64>)> = per
                .iter()
                .map(|(e, v)| (f64::from(*e), v.1.clone()))
                .collect();
            // success over seeds at each x, with its bootstrap band
            let success_series = |per_x: &[(f64, Vec<f64>)]| {
                let (points, band) = plots::bootstrap_mean(per_x, CURVE_BOOTSTRAP_SEED);
                plots::Series {
                    label: format!("success on {set}: mean over {n} seeds"),
                    points,
                    band: Some(band),
                    band_label: Some(plots::bootstrap_label(n)),
                    ..Default::default()
                }
            };
            let success = success_series(&succ);
            let (points, band) = plots::bootstrap_mean(&steps, CURVE_BOOTSTRAP_SEED);
            let steps = plots::Series {
                label: "steps of successful episodes: mean over seeds".into(),
                points,
                band: Some(band),
                band_label: Some("95% bootstrap CI".into()),
                color: Some(1),
                ..Default::default()
            };
            let title = format!("{}: learning curve on {set}", summary.agent);
            let lower = (!steps.points.is_empty()).then_some(&steps);
            plots::learning_curve(&title, "episode", &success, lower)?
                .save(&dir.join("learning_curve.png"))?;
            figures.push((
                "learning_curve.png".into(),
                "learning curve (Fig. 4)".into(),
            ));
            // the same success against environment steps, where every seed
            // file records them: x is the mean over seeds at each checkpoint
            let env: Vec<(f64, Vec<f64>)> = summary
                .curve
                .iter()
                .filter(|c| &c.set == set)
                .filter_map(|c| Some((c.env_steps_mean?, per.get(&c.episode)?.0.clone())))
                .collect();
            let recorded = results
                .iter()
                .all(|r| r.curve.iter().all(|c| c.env_steps.is_some()));
            if recorded && !env.is_empty() {
                let success = success_series(&env);
                let title = format!("{}: success on {set} against training steps", summary.agent);
                plots::learning_curve(
                    &title,
                    "environment steps (mean over seeds at each checkpoint)",
                    &success,
                    None,
                )?
                .save(&dir.join("learning_curve_env_steps.png"))?;
                figures.push((
                    "learning_curve_env_steps.png".into(),
                    "success against environment steps".into(),
                ));
            }
        }
    }
    // Fig. 5: the lowest seed's example episode
    if let Some((seed, ex)) = results.iter().find_map(|r| {
        r.example
            .as_ref()
            .filter(|e| !e.path.is_empty())
            .map(|e| (r.seed, e))
    }) {
        if let Some(world) = world_of(&ex.world, dir, rc) {
            let path: Vec<glam::IVec2> = ex
                .path
                .iter()
                .map(|p| glam::IVec2::new(p[0], p[1]))
                .collect();
            let steps = path.len() - 1;
            let caption = format!(
                "{}, seed {seed}, test set {}, start {}: {} after {steps} step{}",
                summary.agent,
                ex.set,
                ex.start,
                if ex.success {
                    "reached the target"
                } else {
                    "failed"
                },
                if steps == 1 { "" } else { "s" }
            );
            plots::path_figure(&world, &path, 10, 7, 8, &caption)?.save(&dir.join("path.png"))?;
            figures.push((
                "path.png".into(),
                format!("path from a {} start (Fig. 5a)", ex.set),
            ));
            let actions: Vec<usize> = ex.actions.iter().map(|&a| a as usize).collect();
            if !ex.q.is_empty() {
                // the actor-critic's 4 preferences are its action logits
                let (what, label) = if rc.config.actor_critic.is_some() {
                    ("Action logits", "logit")
                } else {
                    ("Q-values", "Q-value")
                };
                let title = format!("{what} along that path (seed {seed})");
                plots::qvalue_figure(&title, label, &ex.q, &actions)?
                    .save(&dir.join("qvalues.png"))?;
                figures.push((
                    "qvalues.png".into(),
                    format!("{what} along that path (Fig. 5b)"),
                ));
            }
        }
    }
    if let Some((world, starts, rates, n)) = start_rates(results, dir, rc) {
        let title = format!(
            "{}: success from each of the {} starts, mean over {n} seed{}",
            summary.agent,
            starts.len(),
            if n == 1 { "" } else { "s" }
        );
        plots::start_map_figure(&world, &starts, &rates, &title, 8)?
            .save(&dir.join("start_map.png"))?;
        figures.push((
            "start_map.png".into(),
            "success from every valid start of the training world".into(),
        ));
    }
    Ok((figures, note))
}

/// Joins shard folders: every seed file is copied into `out` (a seed present in two
/// shards must be identical), then `out` is summarised. All shards must hold the
/// same config.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<()> {
    let first = read_run_config(&dirs[0])?;
    for d in &dirs[1..] {
        if !read_run_config(d)?.matches(&first) {
            bail!(
                "{} holds another config than {}; only shards of one run can be merged",
                d.display(),
                dirs[0].display()
            );
        }
    }
    if out.join("config.json").exists() {
        if !read_run_config(out)?.matches(&first) {
            bail!("{} holds another run; pass another --out", out.display());
        }
    } else {
        std::fs::create_dir_all(out.join("seeds"))
            .with_context(|| format!("cannot create {}", out.display()))?;
        write_json(&out.join("config.json"), &first.stored_in(out))?;
        write_json(&out.join("version.json"), &version_info())?;
    }
    // a packed folder takes no new seed files (formats are never mixed): it
    // must already hold every seed of the shards
    let existing: std::collections::BTreeMap<u64, SeedResult> =
        if out.join(SEEDS_DIR).is_dir() || is_packed(out) {
            read_seeds(out)?.into_iter().map(|r| (r.seed, r)).collect()
        } else {
            Default::default()
        };
    let packed = is_packed(out);
    let mut n = 0;
    for d in dirs {
        for r in read_seeds(d)? {
            if let Some(old) = existing.get(&r.seed) {
                if !same_result(old, &r)? {
                    bail!("seed {} of {} differs from the one in {}; results of one config and seed must be identical (wall time aside)", r.seed, d.display(), out.display());
                }
                continue;
            }
            if packed {
                bail!(
                    "{} is packed ({PACKED}) and lacks seed {}; run `bench-suite unpack {}` first",
                    out.display(),
                    r.seed,
                    out.display()
                );
            }
            let dest = out.join(SEEDS_DIR).join(format!("{}.json", r.seed));
            if dest.exists() {
                let old = read_seed_file(&dest)?;
                if !same_result(&old, &r)? {
                    bail!("seed {} of {} differs from {}; results of one config and seed must be identical (wall time aside)", r.seed, d.display(), dest.display());
                }
                continue;
            }
            // the shard's file byte for byte (read_seeds validated it); a packed
            // shard's seed as the run writes it
            let src = d.join(SEEDS_DIR).join(format!("{}.json", r.seed));
            let bytes = match std::fs::read(&src) {
                Ok(b) => b,
                Err(_) => seed_file_bytes(&r)?,
            };
            write_file(&dest, &bytes)?;
            n += 1;
        }
    }
    let summary = finish_run(out, &first.agent)?;
    outln!(
        "merged {n} seeds from {} folders into {}",
        dirs.len(),
        out.display()
    );
    out!("{}", summary.to_markdown());
    Ok(())
}

/// One seed file, parsed (the error names the file).
fn read_seed_file(p: &Path) -> Result<SeedResult> {
    let text =
        std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{} is not a seed result", p.display()))
}

/// True when two results of one seed agree in every field but the wall time
/// (the only one that depends on the machine and its load).
fn same_result(a: &SeedResult, b: &SeedResult) -> Result<bool> {
    let strip = |r: &SeedResult| -> Result<serde_json::Value> {
        let mut v = serde_json::to_value(r).context("serialising a seed result")?;
        if let Some(o) = v.as_object_mut() {
            o.remove("wall_s");
        }
        Ok(v)
    };
    Ok(strip(a)? == strip(b)?)
}
