//! `redraw`: the summaries, tables and figures of a run folder or an
//! experiment root, rebuilt from the stored seeds without training.
//!
//! Tables written before their JSON held a record (a bare JSON list of rows)
//! are read too: the experiment and base from the file's name, the session
//! from the last line of its `NAME.md`.

use crate::args::parse_seeds;
use crate::arm::read_run_config;
use crate::output::finish_run;
use crate::store::{tables, Table};
use crate::tables::{check_complete, Recorded, RecordedCommand, Session, SummaryCache};
use crate::{experiments, generalization};
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// The record of a table: from its JSON, or for a table written before the
/// record, from its file name, its arms' folders and its `.md`'s last line.
fn recorded(t: &Table) -> Result<Recorded> {
    let text = std::fs::read_to_string(&t.json)
        .with_context(|| format!("cannot read {}", t.json.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{} is not JSON", t.json.display()))?;
    if let serde_json::Value::Object(o) = &v {
        let get = |k: &str| o.get(k).cloned().unwrap_or_default();
        let command: RecordedCommand = serde_json::from_value(get("command"))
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
        RecordedCommand {
            experiment: "generalization".into(),
            base: "code".into(),
            seeds,
            episodes,
            kind: Some(kind),
            variants,
        }
    } else {
        let (name, base) = match stem.strip_suffix("-text") {
            Some(n) if experiments::find(n).is_some() => (n, "text"),
            _ => (stem.as_str(), "code"),
        };
        let first = rows
            .as_array()
            .and_then(|a| a.first())
            .and_then(|r| r["arm"].as_str())
            .unwrap_or_default();
        let dir = t.root.join(first.replace('@', "-on-"));
        RecordedCommand {
            experiment: name.to_string(),
            base: base.to_string(),
            seeds,
            episodes: experiments::stored_episodes(name, base, &dir)?,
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
            let summary = finish_run(dir, &rc.agent)?;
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
                generalization::folders(&t.root, &rec)?
            } else {
                experiments::folders(&t.root, &rec)?
            };
            let seeds = parse_seeds(&rec.command.seeds)?;
            for f in &folders {
                check_complete(f, &seeds).with_context(|| t.json.display().to_string())?;
            }
            plans.push((t, rec));
        }
        let mut cache = SummaryCache::default();
        for (t, rec) in &plans {
            if rec.command.experiment == "generalization" {
                generalization::redraw(&t.root, rec, &mut cache)?;
            } else {
                experiments::redraw(&t.root, rec, &mut cache)?;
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
