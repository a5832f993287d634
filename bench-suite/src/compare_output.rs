//! `bench-suite compare`: reads the run folders, prints the comparison and,
//! with `--out`, writes its files (tables and figures).

use crate::compare::{labels, select_sets, CompareError, Comparison, Input, MAX_INPUTS};
use crate::compare_plot;
use crate::compare_steps::Goal;
use crate::files::{say, write_file};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// The files of `--out`, name and bytes, in writing order (`poi.png` and
/// `poi.svg` only for two or more folders; `curves-SET.png` and `.svg` for
/// each compared set some folder has checkpoints on, and `steps-SET.png` and
/// `.svg` for each set some folder has a successful episode on, `SET` with every
/// character other than a letter, digit, `-`, `_` or `.` written `_`, and
/// the set's position added where two sets come out the same).
pub fn files(c: &Comparison, inputs: &[Input]) -> Result<Vec<(String, Vec<u8>)>> {
    let json = serde_json::to_string_pretty(c).context("serialising the comparison")? + "\n";
    let (png, svg) = compare_plot::profiles(c)?;
    let mut files = vec![
        ("compare.md".to_string(), c.to_markdown().into_bytes()),
        ("compare.json".into(), json.into_bytes()),
        ("compare.csv".into(), c.to_csv()?),
        ("profiles.png".into(), png),
        ("profiles.svg".into(), svg.into_bytes()),
    ];
    if let Some((png, svg)) = compare_plot::poi(c)? {
        files.push(("poi.png".into(), png));
        files.push(("poi.svg".into(), svg.into_bytes()));
    }
    let labels = labels(inputs);
    let mut taken = std::collections::BTreeSet::new();
    for (k, set) in c.sets.iter().enumerate() {
        let mut name: String = set
            .chars()
            .map(|ch| {
                if ch.is_ascii_alphanumeric() || "-_.".contains(ch) {
                    ch
                } else {
                    '_'
                }
            })
            .collect();
        if !taken.insert(name.clone()) {
            // two sets that differ only in such characters
            name = format!("{name}-{k}");
        }
        if let Some((png, svg)) = compare_plot::curves(inputs, &labels, set, c.seed)? {
            files.push((format!("curves-{name}.png"), png));
            files.push((format!("curves-{name}.svg"), svg.into_bytes()));
        }
        if let Some((png, svg)) = compare_plot::steps(c, set)? {
            files.push((format!("steps-{name}.png"), png));
            files.push((format!("steps-{name}.svg"), svg.into_bytes()));
        }
    }
    Ok(files)
}

/// `bench-suite compare`: reads the folders, prints the tables (checking
/// `goal` where given) and, with `out`, writes the files (all computed
/// before the first is written).
pub fn run(
    dirs: &[PathBuf],
    requested_sets: &[String],
    reps: usize,
    seed: u64,
    goal: Option<Goal>,
    out: Option<&Path>,
) -> Result<()> {
    if dirs.len() > MAX_INPUTS {
        return Err(CompareError::TooMany(dirs.len()).into());
    }
    if reps == 0 {
        return Err(CompareError::NoReps.into());
    }
    for (k, d) in dirs.iter().enumerate() {
        if dirs[..k].contains(d) {
            return Err(CompareError::Duplicate(d.display().to_string()).into());
        }
    }
    let inputs: Vec<Input> = dirs.iter().map(|d| Input::read(d)).collect::<Result<_>>()?;
    let (sets, warnings) = select_sets(&inputs, requested_sets)?;
    for w in &warnings {
        eprintln!("bench-suite: warning: {w}");
    }
    let oracle = crate::compare::oracles(&inputs, &sets);
    let c = Comparison {
        goal,
        ..Comparison::new(&inputs, &sets, &oracle, reps, seed)?
    };
    let mut report = c.to_markdown();
    if let Some(out) = out {
        let files = files(&c, &inputs)?;
        std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
        for (name, bytes) in &files {
            write_file(&out.join(name), bytes)?;
        }
        let names: Vec<&str> = files.iter().map(|f| f.0.as_str()).collect();
        report += &format!("\nwrote {} to {}\n", names.join(", "), out.display());
    }
    say(&report);
    Ok(())
}
