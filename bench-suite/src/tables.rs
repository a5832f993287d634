//! What an experiment's table records and shares with the others.
//!
//! A table's JSON records the command that made it ([`RecordedCommand`]) and
//! what that command's training session did ([`Session`], the table's last
//! line), so a table is a pure function of its JSON's record and the stored
//! seeds: `redraw` rewrites it byte for byte ([`crate::redraw`]).

use crate::arm::Arm;
use crate::output::finish_run;
use crate::results::Summary;
use crate::seed_files::seeds_present;
use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The options of the `bench-suite experiment` command that wrote a table.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecordedCommand {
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
    pub command: RecordedCommand,
    /// Its training session.
    pub session: Session,
}

/// A table's JSON file: the record, then the rows.
#[derive(Serialize)]
pub struct TableFile<'a, R> {
    /// The command that wrote the table.
    pub command: RecordedCommand,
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
    why.map_or(String::new(), |w| format!("**{}.**\n\n", capitalize(w)))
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
        let s = finish_run(&arm.dir, &arm.label)?;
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
    let have = seeds_present(dir)?;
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

/// `s` with its first letter upper-case.
pub fn capitalize(s: &str) -> String {
    let mut c = s.chars();
    c.next().map_or(String::new(), |f| {
        f.to_uppercase().collect::<String>() + c.as_str()
    })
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
}
