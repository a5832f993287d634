//! Stored runs: `pack` (a run folder's seed files into one `seeds.jsonl.gz`,
//! dropping what can be redrawn), `unpack` (the reverse) and `redraw` (the
//! summaries, tables and figures of a run folder or an experiment root,
//! rebuilt from the stored seeds without training).
//!
//! An experiment's table JSON records the command that made it ([`Command`])
//! and what that command's training session did ([`Session`], the table's last
//! line), so a table is a pure function of its JSON's record and the stored
//! seeds: `redraw` rewrites it byte for byte. Tables written before the record
//! existed (a bare JSON list of rows) are read too: the experiment and base
//! from the file's name, the session from the last line of its `NAME.md`.

use crate::output::{self, read_run_config, read_seeds, PACKED, SEEDS_DIR};
use crate::results::Summary;
use crate::sweep::Arm;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The options of the `bench-suite experiment` command that wrote a table.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Command {
    /// The experiment's name (`table1`, ..., `generalization`).
    pub experiment: String,
    /// `--base`: `code` or `text` (always `code` for generalization).
    pub base: String,
    /// `--seeds` as given, e.g. `0..20`.
    pub seeds: String,
    /// `--episodes` (training episodes per run), when given.
    pub episodes: Option<u32>,
    /// generalization only: the kind of world (`rotated-any-angle` for
    /// `--kind rotated --any-angle`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// generalization only: the presets trained (`--variants`, or the default).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variants: Vec<String>,
}

/// What the command's training session did, as the table's last line says.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Session {
    /// Runs (arm, seed) trained by the session.
    pub ran: usize,
    /// Runs found finished and reused.
    pub skipped: usize,
    /// Wall time of the training, seconds.
    pub elapsed_s: f64,
    /// Worker threads.
    pub threads: usize,
}

/// The record a table's JSON carries beside its rows.
#[derive(Clone, Debug, PartialEq)]
pub struct Recorded {
    /// The command that wrote the table.
    pub command: Command,
    /// Its training session.
    pub session: Session,
}

/// A table's JSON file: the record, then the rows.
#[derive(Serialize)]
pub struct TableFile<'a, R> {
    /// The command that wrote the table.
    pub command: Command,
    /// Its training session.
    pub session: Session,
    /// Why the table cannot be set beside the report's numbers, when its runs
    /// differ from the report's protocol (20 seeds of 1000 episodes); left
    /// out when they do not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub not_comparable: Option<String>,
    /// The table's rows.
    pub rows: &'a [R],
}

/// The report's protocol (III-C): 20 agents per configuration, each trained
/// for 1000 episodes.
pub const REPORT_SEEDS: usize = 20;
/// See [`REPORT_SEEDS`].
pub const REPORT_EPISODES: u32 = 1000;

/// The bold line a table prints under its title when [`not_comparable`] gives
/// a reason, else nothing.
pub fn not_comparable_line(why: Option<&str>) -> String {
    why.map_or(String::new(), |w| {
        format!("**{}.**\n\n", crate::experiments::capitalize(w))
    })
}

/// `None` when every arm has the report's [`REPORT_SEEDS`] seeds of
/// [`REPORT_EPISODES`] episodes, else a sentence saying how the table differs,
/// which the table prints in bold under its title.
pub fn not_comparable(seeds: &[usize], episodes: &[u32]) -> Option<String> {
    let mut s: Vec<usize> = seeds.to_vec();
    s.sort_unstable();
    s.dedup();
    let mut e: Vec<u32> = episodes.to_vec();
    e.sort_unstable();
    e.dedup();
    if s == [REPORT_SEEDS] && e == [REPORT_EPISODES] {
        return None;
    }
    let list = |v: Vec<String>| v.join(" or ");
    Some(format!(
        "not comparable with the report: {} seeds of {} episodes per arm, the report's tables have {REPORT_SEEDS} seeds of {REPORT_EPISODES} episodes",
        list(s.iter().map(|x| x.to_string()).collect()),
        list(e.iter().map(|x| x.to_string()).collect()),
    ))
}

/// Summaries of run folders made during one redraw, so that an arm several
/// tables share is summarised once.
#[derive(Default)]
pub struct SummaryCache {
    done: BTreeMap<PathBuf, Summary>,
    /// Run folders summarised.
    pub folders: usize,
}

impl SummaryCache {
    /// The summary of `arm`'s folder, re-summarising it (files and figures)
    /// the first time.
    pub fn summary(&mut self, arm: &Arm) -> Result<Summary> {
        if let Some(s) = self.done.get(&arm.dir) {
            return Ok(s.clone());
        }
        let s = output::finish_run(&arm.dir, &arm.label)?;
        self.done.insert(arm.dir.clone(), s.clone());
        self.folders += 1;
        Ok(s)
    }
}

/// Checks that `dir` is a run folder holding every seed of `seeds`.
pub fn check_complete(dir: &Path, seeds: &[u64]) -> Result<()> {
    if !dir.join("config.json").is_file() {
        bail!(
            "{} is missing (no config.json): redraw needs every arm's stored run; train it with `bench-suite experiment`",
            dir.display()
        );
    }
    let have = output::seeds_present(dir)?;
    let missing: Vec<u64> = seeds
        .iter()
        .copied()
        .filter(|s| !have.contains(s))
        .collect();
    if !missing.is_empty() {
        bail!(
            "{} lacks seeds {missing:?} of the table; redraw never trains (run the experiment again to train them)",
            dir.display()
        );
    }
    Ok(())
}

/// Files of a run folder that `redraw` makes again from its seeds (PNG or SVG
/// for the figures).
const RUN_DERIVED: [&str; 4] = ["summary.csv", "scores.csv", "train.csv", "report.md"];
const RUN_FIGURES: [&str; 4] = ["learning_curve", "path", "qvalues", "start_map"];

/// True when `dir` is a run folder: a `config.json` with seeds beside it.
fn is_run_folder(dir: &Path) -> bool {
    dir.join("config.json").is_file() && (dir.join(SEEDS_DIR).is_dir() || output::is_packed(dir))
}

/// Every run folder under `dir` (itself included), in file-name order.
fn run_folders(dir: &Path) -> Result<Vec<PathBuf>> {
    if !dir.is_dir() {
        bail!("{} is not a folder", dir.display());
    }
    let mut out = Vec::new();
    let mut it = walkdir::WalkDir::new(dir).sort_by_file_name().into_iter();
    while let Some(e) = it.next() {
        let e = e.with_context(|| format!("cannot read {}", dir.display()))?;
        if e.file_type().is_dir() && is_run_folder(e.path()) {
            out.push(e.path().to_path_buf());
            it.skip_current_dir();
        }
    }
    Ok(out)
}

fn remove(p: &Path) -> Result<()> {
    match std::fs::remove_file(p) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e).with_context(|| format!("cannot remove {}", p.display())),
    }
}

/// Removes the files of a run folder that `redraw` makes again.
fn remove_run_derived(dir: &Path) -> Result<()> {
    for f in RUN_DERIVED {
        remove(&dir.join(f))?;
    }
    for f in RUN_FIGURES {
        for ext in ["png", "svg"] {
            remove(&dir.join(format!("{f}.{ext}")))?;
        }
    }
    Ok(())
}

/// Removes the seed files `results` came from and then `seeds/` (which must
/// then be empty).
fn remove_seed_files(dir: &Path, results: &[crate::results::SeedResult]) -> Result<()> {
    let seeds = dir.join(SEEDS_DIR);
    for r in results {
        remove(&seeds.join(format!("{}.json", r.seed)))?;
    }
    std::fs::remove_dir(&seeds).with_context(|| {
        format!(
            "cannot remove {} (it holds files other than seed results)",
            seeds.display()
        )
    })
}

/// What `pack` did to one folder.
#[derive(Debug, PartialEq, Eq)]
pub enum Packed {
    /// Its seed files became `seeds.jsonl.gz` (this many seeds).
    Now(usize),
    /// It was packed already.
    Already,
}

/// Packs one run folder: `seeds/*.json` into `seeds.jsonl.gz`
/// ([`output::pack_seeds`]), verified by reading it back, then removes the
/// seed files and what `redraw` makes again (summary.csv, scores.csv,
/// train.csv, report.md, the figures); keeps config.json, version.json and
/// summary.json.
pub fn pack_folder(dir: &Path) -> Result<Packed> {
    let loose = dir.join(SEEDS_DIR).is_dir();
    let status = if !loose {
        output::read_packed_seeds(dir)?;
        Packed::Already
    } else {
        let results = output::read_loose_seeds(dir)?;
        if output::is_packed(dir) {
            // both: read_seeds refuses unless they agree
            read_seeds(dir)?;
        } else {
            output::write_file(&dir.join(PACKED), &output::pack_seeds(&results)?)?;
            let back = output::read_packed_seeds(dir)?;
            if back != results {
                remove(&dir.join(PACKED))?;
                bail!(
                    "{}: the packed seeds do not read back equal to seeds/; nothing removed",
                    dir.display()
                );
            }
        }
        remove_seed_files(dir, &results)?;
        Packed::Now(results.len())
    };
    remove_run_derived(dir)?;
    Ok(status)
}

/// Unpacks one run folder: `seeds.jsonl.gz` into `seeds/SEED.json` (as a run
/// writes them), verified by reading them back, then removes the packed file.
/// Returns the number of seeds, or `None` for a folder that is not packed.
pub fn unpack_folder(dir: &Path) -> Result<Option<usize>> {
    if !output::is_packed(dir) {
        return Ok(None);
    }
    let results = output::read_packed_seeds(dir)?;
    let seeds = dir.join(SEEDS_DIR);
    if seeds.is_dir() {
        read_seeds(dir)?; // refuses unless seeds/ agrees
    }
    std::fs::create_dir_all(&seeds)
        .with_context(|| format!("cannot create {}", seeds.display()))?;
    for r in &results {
        let p = seeds.join(format!("{}.json", r.seed));
        if !p.exists() {
            output::write_file(&p, &output::seed_file_bytes(r)?)?;
        }
    }
    if output::read_loose_seeds(dir)? != results {
        bail!(
            "{}: seeds/ does not read back equal to {PACKED}; the packed file is kept",
            dir.display()
        );
    }
    remove(&dir.join(PACKED))?;
    Ok(Some(results.len()))
}

/// `bench-suite pack DIR...`: packs every run folder under each DIR and drops
/// the experiment files `redraw` makes again (`NAME-scores.csv` and the
/// figures of every table found).
pub fn pack(dirs: &[PathBuf]) -> Result<()> {
    for dir in dirs {
        let folders = run_folders(dir)?;
        if folders.is_empty() {
            bail!(
                "{} holds no run folder (config.json with seeds/ or {PACKED})",
                dir.display()
            );
        }
        let (mut now, mut already) = (0, 0);
        for f in &folders {
            match pack_folder(f)? {
                Packed::Now(_) => now += 1,
                Packed::Already => already += 1,
            }
        }
        for t in tables(dir)? {
            remove_table_derived(&t)?;
        }
        outln!(
            "{}: packed {now} run folders ({already} were packed already)",
            dir.display()
        );
    }
    Ok(())
}

/// `bench-suite unpack DIR...`: unpacks every packed run folder under each DIR.
pub fn unpack(dirs: &[PathBuf]) -> Result<()> {
    for dir in dirs {
        let folders = run_folders(dir)?;
        if folders.is_empty() {
            bail!(
                "{} holds no run folder (config.json with seeds/ or {PACKED})",
                dir.display()
            );
        }
        let mut n = 0;
        for f in &folders {
            if unpack_folder(f)?.is_some() {
                n += 1;
            }
        }
        outln!(
            "{}: unpacked {n} run folders ({} were not packed)",
            dir.display(),
            folders.len() - n
        );
    }
    Ok(())
}

/// A table found in an experiment root.
struct Table {
    /// The experiment root (the arms' folders are under it).
    root: PathBuf,
    /// The table's JSON file.
    json: PathBuf,
}

/// The tables of an experiment root `dir`: every `NAME.json` of `dir` that is
/// an experiment's table, and `generalization-KIND/generalization.json`; or,
/// for `dir` a `generalization-KIND` folder, its own table.
fn tables(dir: &Path) -> Result<Vec<Table>> {
    let mut out = Vec::new();
    let own = dir.join("generalization.json");
    if own.is_file() {
        let root = dir.parent().unwrap_or(Path::new(".")).to_path_buf();
        out.push(Table { root, json: own });
        return Ok(out);
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read {}", dir.display()))?
        .map(|e| e.map(|e| e.path()))
        .collect::<std::io::Result<_>>()
        .with_context(|| format!("cannot read {}", dir.display()))?;
    entries.sort();
    for p in entries {
        if p.is_file() && p.extension().is_some_and(|x| x == "json") && is_table_json(&p) {
            out.push(Table {
                root: dir.to_path_buf(),
                json: p,
            });
        } else if p.is_dir()
            && p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("generalization-"))
            && p.join("generalization.json").is_file()
        {
            out.push(Table {
                root: dir.to_path_buf(),
                json: p.join("generalization.json"),
            });
        }
    }
    Ok(out)
}

/// True for a table's JSON: an object with `command` and `rows`, or a list
/// of rows with `arm` and `row` (tables written before the record).
fn is_table_json(p: &Path) -> bool {
    let Ok(text) = std::fs::read_to_string(p) else {
        return false;
    };
    match serde_json::from_str::<serde_json::Value>(&text) {
        Ok(serde_json::Value::Object(o)) => o.contains_key("command") && o.contains_key("rows"),
        Ok(serde_json::Value::Array(a)) => a
            .first()
            .is_some_and(|r| r.get("arm").is_some() && r.get("row").is_some()),
        _ => false,
    }
}

/// Removes what redraw makes again of a table: `STEM-scores.csv` and the
/// figures `STEM.png`, `STEM-curves*.png` (and their SVGs).
fn remove_table_derived(t: &Table) -> Result<()> {
    let dir = t.json.parent().unwrap_or(Path::new("."));
    let stem = t
        .json
        .file_stem()
        .map_or(String::new(), |s| s.to_string_lossy().into_owned());
    remove(&dir.join(format!("{stem}-scores.csv")))?;
    for e in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let p = e?.path();
        let name = p
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into_owned());
        let figure = name.ends_with(".png") || name.ends_with(".svg");
        let base = name.trim_end_matches(".png").trim_end_matches(".svg");
        if figure && p.is_file() && (base == stem || base.starts_with(&format!("{stem}-curves"))) {
            remove(&p)?;
        }
    }
    Ok(())
}

/// The record of a table: from its JSON, or for a table written before the
/// record, from its file name, its arms' folders and its `.md`'s last line.
fn recorded(t: &Table) -> Result<Recorded> {
    let text = std::fs::read_to_string(&t.json)
        .with_context(|| format!("cannot read {}", t.json.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{} is not JSON", t.json.display()))?;
    if let serde_json::Value::Object(o) = &v {
        let get = |k: &str| o.get(k).cloned().unwrap_or_default();
        let command: Command = serde_json::from_value(get("command"))
            .with_context(|| format!("{}: bad `command`", t.json.display()))?;
        let session: Session = serde_json::from_value(get("session"))
            .with_context(|| format!("{}: bad `session`", t.json.display()))?;
        return Ok(Recorded { command, session });
    }
    legacy_recorded(t, &v)
}

fn legacy_recorded(t: &Table, rows: &serde_json::Value) -> Result<Recorded> {
    let md = t.json.with_extension("md");
    let text = std::fs::read_to_string(&md).with_context(|| {
        format!(
            "{} records no command and {} cannot be read",
            t.json.display(),
            md.display()
        )
    })?;
    let (seeds, session) = parse_last_line(&text).with_context(|| {
        format!(
            "{}: no `Seeds ...; N runs trained now ...` line",
            md.display()
        )
    })?;
    let stem = t
        .json
        .file_stem()
        .map_or(String::new(), |s| s.to_string_lossy().into_owned());
    let command = if stem == "generalization" {
        let folder = t
            .json
            .parent()
            .and_then(|p| p.file_name())
            .map_or(String::new(), |n| n.to_string_lossy().into_owned());
        let kind = folder
            .strip_prefix("generalization-")
            .with_context(|| format!("{}: not in a generalization-KIND folder", t.json.display()))?
            .to_string();
        let mut variants: Vec<String> = Vec::new();
        for r in rows.as_array().into_iter().flatten() {
            let v = r["variant"].as_str().unwrap_or_default();
            if r["train_worlds"] != "-" && !variants.iter().any(|x| x == v) {
                variants.push(v.to_string());
            }
        }
        let first = t
            .json
            .parent()
            .unwrap_or(Path::new("."))
            .join(variants.first().map_or("", |v| v.as_str()))
            .join("n-1");
        let episodes = stored_episodes(&first, variants.first().map_or("", |v| v.as_str()))?;
        Command {
            experiment: "generalization".into(),
            base: "code".into(),
            seeds,
            episodes,
            kind: Some(kind),
            variants,
        }
    } else {
        let (name, base) = match stem.strip_suffix("-text") {
            Some(n) if crate::experiments::LIST.iter().any(|(x, _)| *x == n) => (n, "text"),
            _ => (stem.as_str(), "code"),
        };
        let first = rows
            .as_array()
            .and_then(|a| a.first())
            .and_then(|r| r["arm"].as_str())
            .unwrap_or_default();
        let dir = t.root.join(first.replace('@', "-on-"));
        Command {
            experiment: name.to_string(),
            base: base.to_string(),
            seeds,
            episodes: crate::experiments::stored_episodes(name, base, &dir)?,
            kind: None,
            variants: Vec::new(),
        }
    };
    Ok(Recorded { command, session })
}

/// `--episodes` of a generalization run folder of `preset`: `None` when it
/// trained the preset's own number.
fn stored_episodes(dir: &Path, preset: &str) -> Result<Option<u32>> {
    let rc = read_run_config(dir)?;
    let own = agent::preset(preset)?.episodes;
    Ok((rc.config.episodes != own).then_some(rc.config.episodes))
}

/// The seeds and session of a table's last line: `Seeds S; R runs trained now
/// in E s elapsed on T threads (K already done and reused); ...`.
fn parse_last_line(md: &str) -> Option<(String, Session)> {
    let line = md
        .lines()
        .rev()
        .find(|l| l.starts_with("Seeds ") && l.contains(" runs trained now in "))?;
    let (seeds, rest) = line.strip_prefix("Seeds ")?.split_once("; ")?;
    let w: Vec<&str> = rest.split_whitespace().collect();
    let ok = w.get(1..5) == Some(&["runs", "trained", "now", "in"][..])
        && w.get(6..9) == Some(&["s", "elapsed", "on"][..])
        && w.get(10) == Some(&"threads");
    if !ok {
        return None;
    }
    Some((
        seeds.to_string(),
        Session {
            ran: w[0].parse().ok()?,
            elapsed_s: w[5].parse().ok()?,
            threads: w[9].parse().ok()?,
            skipped: w.get(11)?.trim_start_matches('(').parse().ok()?,
        },
    ))
}

/// `bench-suite redraw DIR...`: for a run folder, its summary, tidy tables,
/// report and figures; for an experiment root, every table found in it and
/// its arms' folders, all from the stored seeds without training. Every table
/// is checked (its record read, every arm folder holding every seed) before
/// anything is written.
pub fn redraw(dirs: &[PathBuf]) -> Result<()> {
    for dir in dirs {
        if dir.join("config.json").is_file() {
            let rc = read_run_config(dir)?;
            let summary = output::finish_run(dir, &rc.agent)?;
            outln!(
                "{}: redrew the run of {} ({} seeds)",
                dir.display(),
                rc.agent,
                summary.seeds.len()
            );
            continue;
        }
        let found = tables(dir)?;
        if found.is_empty() {
            bail!(
                "{} holds no run (config.json) and no experiment table (NAME.json); pass a run folder or an experiment root",
                dir.display()
            );
        }
        let mut plans = Vec::new();
        for t in &found {
            let rec = recorded(t)?;
            let folders = if rec.command.experiment == "generalization" {
                crate::generalization::folders(&t.root, &rec)?
            } else {
                crate::experiments::folders(&t.root, &rec)?
            };
            let seeds = crate::sweep::parse_seeds(&rec.command.seeds)?;
            for f in &folders {
                check_complete(f, &seeds).with_context(|| t.json.display().to_string())?;
            }
            plans.push((t, rec));
        }
        let mut cache = SummaryCache::default();
        for (t, rec) in &plans {
            if rec.command.experiment == "generalization" {
                crate::generalization::redraw(&t.root, rec, &mut cache)?;
            } else {
                crate::experiments::redraw(&t.root, rec, &mut cache)?;
            }
        }
        outln!(
            "{}: redrew {} tables and {} run folders",
            dir.display(),
            plans.len(),
            cache.folders
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_off_the_report_protocol_say_so() {
        assert_eq!(not_comparable(&[20, 20], &[1000, 1000]), None);
        let why = not_comparable(&[20, 5], &[1000]).unwrap();
        assert!(why.contains("5 or 20 seeds of 1000 episodes"), "{why}");
        let why = not_comparable(&[20], &[100]).unwrap();
        assert!(why.contains("20 seeds of 100 episodes"), "{why}");
    }

    #[test]
    fn the_last_line_of_a_table_gives_its_seeds_and_session() {
        let md = "### t\n\n| a |\n\nSeeds 0..20; 300 runs trained now in 585 s elapsed on 2 threads (220 already done and reused); run time summed over all 520 runs of the table: 2213 s.\n";
        let (seeds, s) = parse_last_line(md).unwrap();
        assert_eq!(seeds, "0..20");
        assert_eq!(
            s,
            Session {
                ran: 300,
                skipped: 220,
                elapsed_s: 585.0,
                threads: 2
            }
        );
        assert!(parse_last_line("Seeds 0..20; something else\n").is_none());
    }
}
