//! Stored runs: `pack` (a run folder's seed files into one `seeds.jsonl.gz`,
//! dropping what can be redrawn) and `unpack` (the reverse); and finding the
//! run folders and experiment tables under a folder.

use crate::files::write_file;
use crate::seed_files::{
    is_packed, pack_seeds, read_loose_seeds, read_packed_seeds, read_seeds, seed_file_bytes,
    PACKED, SEEDS_DIR,
};
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// Files of a run folder that `redraw` makes again from its seeds (PNG or SVG
/// for the figures).
const RUN_DERIVED: [&str; 4] = ["summary.csv", "scores.csv", "train.csv", "report.md"];
const RUN_FIGURES: [&str; 5] = [
    "learning_curve",
    "learning_curve_env_steps",
    "path",
    "qvalues",
    "start_map",
];

/// True when `dir` is a run folder: a `config.json` with seeds beside it.
fn is_run_folder(dir: &Path) -> bool {
    dir.join("config.json").is_file() && (dir.join(SEEDS_DIR).is_dir() || is_packed(dir))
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
/// ([`pack_seeds`]), verified by reading it back, then removes the
/// seed files and what `redraw` makes again (summary.csv, scores.csv,
/// train.csv, report.md, the figures); keeps config.json, version.json and
/// summary.json.
pub fn pack_folder(dir: &Path) -> Result<Packed> {
    let loose = dir.join(SEEDS_DIR).is_dir();
    let status = if !loose {
        read_packed_seeds(dir)?;
        Packed::Already
    } else {
        let results = read_loose_seeds(dir)?;
        if is_packed(dir) {
            // both: read_seeds refuses unless they agree
            read_seeds(dir)?;
        } else {
            write_file(&dir.join(PACKED), &pack_seeds(&results)?)?;
            let back = read_packed_seeds(dir)?;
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
    if !is_packed(dir) {
        return Ok(None);
    }
    let results = read_packed_seeds(dir)?;
    let seeds = dir.join(SEEDS_DIR);
    if seeds.is_dir() {
        read_seeds(dir)?; // refuses unless seeds/ agrees
    }
    std::fs::create_dir_all(&seeds)
        .with_context(|| format!("cannot create {}", seeds.display()))?;
    for r in &results {
        let p = seeds.join(format!("{}.json", r.seed));
        if !p.exists() {
            write_file(&p, &seed_file_bytes(r)?)?;
        }
    }
    if read_loose_seeds(dir)? != results {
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
pub struct Table {
    /// The experiment root (the arms' folders are under it).
    pub root: PathBuf,
    /// The table's JSON file.
    pub json: PathBuf,
}

/// The tables of an experiment root `dir`: every `NAME.json` of `dir` that is
/// an experiment's table, and `generalization-KIND/generalization.json`; or,
/// for `dir` a `generalization-KIND` folder, its own table.
pub fn tables(dir: &Path) -> Result<Vec<Table>> {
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
