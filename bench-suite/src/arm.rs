//! What one sweep arm is: an agent config (or a scripted reference policy)
//! on its training worlds, its test sets and its run folder ([`Arm`]); what
//! the folder's `config.json` records ([`RunConfig`]); and what `--agent`
//! names ([`AgentArg`]).

use crate::error::usage;
use crate::files::{remove_stale_temp_files, version_info, write_json};
use crate::seed_files::SEEDS_DIR;
use crate::sets::LoadedSet;
use crate::train_worlds::TrainWorlds;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The largest agent config file read (bytes); a config is a few KB.
pub const MAX_CONFIG_BYTES: u64 = 16 << 20;

/// The text of an agent config file, read up to [`MAX_CONFIG_BYTES`] (`-`:
/// standard input), so that `/dev/zero` or an endless pipe is refused.
fn read_config_text(name: &str) -> Result<String> {
    let bytes = worldgen::read_capped(Path::new(name), MAX_CONFIG_BYTES, "an agent config")?;
    String::from_utf8(bytes).with_context(|| format!("agent config {name} is not UTF-8 text"))
}

/// The scripted reference policies, named like agents (agent's
/// [`agent::scripted::Scripted`]).
pub use agent::scripted::Scripted;

/// The run config in `name` when it is a run folder's `config.json` (a JSON
/// object with the fields `agent` and `config`), `None` for anything else.
pub fn read_run_config_file(name: &str) -> Result<Option<RunConfig>> {
    if !name.ends_with(".json") || !Path::new(name).is_file() {
        return Ok(None);
    }
    let text = read_config_text(name)?;
    let value: serde_json::Value = match serde_json::from_str(&text) {
        Ok(v) => v,
        Err(_) => return Ok(None), // load_agent reports the parse error
    };
    if value.get("agent").is_none() || value.get("config").is_none() {
        return Ok(None);
    }
    let rc: RunConfig = serde_json::from_value(value)
        .with_context(|| format!("{name} looks like a run's config.json but is not one"))?;
    let rc = rc.resolved_from(Path::new(name).parent().unwrap_or(Path::new(".")));
    rc.config
        .validate()
        .with_context(|| format!("agent config in {name}"))?;
    Ok(Some(rc))
}

/// Checks that a rerun of `rc` is scored on exactly its test sets (names and
/// sha256, in order): the built-in sets of its training worlds plus the
/// `--testset` files given again.
pub fn check_rerun_sets(rc: &RunConfig, sets: &[LoadedSet]) -> Result<()> {
    let have: Vec<(String, String)> = sets
        .iter()
        .map(|s| (s.set.name.clone(), s.sha256.clone()))
        .collect();
    for (name, sha) in &rc.test_sets {
        if !have.iter().any(|(n, h)| n == name && h == sha) {
            bail!("the run was scored on test set {name} (sha256 {sha}); pass its file again with --testset");
        }
    }
    if have != rc.test_sets {
        let extra: Vec<&str> = have
            .iter()
            .filter(|h| !rc.test_sets.contains(h))
            .map(|(n, _)| n.as_str())
            .collect();
        bail!(
            "the run was not scored on {}; pass only its own test sets (in its order)",
            extra.join(", ")
        );
    }
    Ok(())
}

/// What `--agent` names, decided from its spelling alone: a path is a path, a
/// name is a name ([`parse_agent_arg`]).
#[derive(Clone, Debug, PartialEq)]
pub enum AgentArg {
    /// A preset of [`agent::preset`], with its name as label.
    Preset(String, agent::Config),
    /// A scripted reference policy, named `random`, `oracle` or `follow`.
    Reference(Scripted),
    /// A JSON config file (labelled by its file stem).
    File(String, agent::Config),
}

/// Parses `--agent`: `-` (standard input), or a value with a path separator or
/// ending in `.json`, is a file (and nothing else: `random.json` is a training config, never the
/// random policy); any other value is a preset or reference name, never a file
/// (a file `./best` does not replace the preset `best`). A bare name that is
/// also a file in the current folder is refused as ambiguous, with how to write
/// either.
pub fn parse_agent_arg(name: &str) -> Result<AgentArg> {
    let looks_like_path = name == "-" || name.ends_with(".json") || name.contains(['/', '\\']);
    if looks_like_path {
        let text = read_config_text(name)?;
        let config =
            agent::Config::from_json(&text).with_context(|| format!("agent config {name}"))?;
        let label = match name {
            "-" => "stdin".to_string(),
            _ => Path::new(name)
                .file_stem()
                .map_or("agent".into(), |s| s.to_string_lossy().into_owned()),
        };
        return Ok(AgentArg::File(label, config));
    }
    let known = Scripted::from_name(name).is_some() || agent::preset(name).is_ok();
    if known && Path::new(name).exists() {
        usage!(
            "--agent {name}: both a preset name and a file in this folder; write ./{name} for the file, or run from another folder for the preset"
        );
    }
    if let Some(r) = Scripted::from_name(name) {
        return Ok(AgentArg::Reference(r));
    }
    match agent::preset(name) {
        Ok(config) => Ok(AgentArg::Preset(name.to_string(), config)),
        Err(e) if Path::new(name).is_file() => {
            usage!("--agent {name}: not a preset; for the file write ./{name}: {e}")
        }
        Err(e) => usage!("{e}"),
    }
}

/// What a run folder's `config.json` holds; a resumed run must match it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct RunConfig {
    /// Agent label.
    pub agent: String,
    /// The exact agent config.
    pub config: agent::Config,
    /// Training worlds.
    pub train: TrainWorlds,
    /// Test sets: name and sha256 of their JSON.
    pub test_sets: Vec<(String, String)>,
    /// A scripted reference policy instead of a learned agent (the config then
    /// only gives the task's rules).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<Scripted>,
}

impl RunConfig {
    /// True when `other` is a run of the same config: equal in everything but
    /// the path of a training world's file, which is compared by its sha256.
    pub fn matches(&self, other: &RunConfig) -> bool {
        self.without_paths() == other.without_paths()
    }

    fn without_paths(&self) -> RunConfig {
        let mut rc = self.clone();
        if let TrainWorlds::File { path, .. } = &mut rc.train {
            path.clear();
        }
        rc
    }

    /// The config as `config.json` in the run folder `dir` holds it: a
    /// training world's file named relative to `dir`.
    pub fn stored_in(&self, dir: &Path) -> RunConfig {
        let mut rc = self.clone();
        if let TrainWorlds::File { path, .. } = &mut rc.train {
            if let (Ok(file), Ok(dir)) = (std::fs::canonicalize(&*path), std::fs::canonicalize(dir))
            {
                *path = relative_path(&dir, &file).to_string_lossy().into_owned();
            }
        }
        rc
    }

    /// The config of a `config.json` read from the folder `dir`: a training
    /// world's relative path made to open from the working directory.
    pub fn resolved_from(&self, dir: &Path) -> RunConfig {
        let mut rc = self.clone();
        if let TrainWorlds::File { path, .. } = &mut rc.train {
            if Path::new(path).is_relative() {
                *path = dir.join(&*path).to_string_lossy().into_owned();
            }
        }
        rc
    }
}

/// `to` as a path relative to the folder `from` (both absolute and
/// canonical), e.g. `../worlds/w.png`.
fn relative_path(from: &Path, to: &Path) -> PathBuf {
    let (a, b): (Vec<_>, Vec<_>) = (from.components().collect(), to.components().collect());
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..a.len() {
        out.push("..");
    }
    for c in &b[common..] {
        out.push(c);
    }
    out
}

/// Reads a run folder's `config.json`, a training world's file resolved
/// against the folder ([`RunConfig::resolved_from`]).
pub fn read_run_config(dir: &Path) -> Result<RunConfig> {
    let p = dir.join("config.json");
    let text = std::fs::read_to_string(&p).with_context(|| {
        format!(
            "cannot read {}; is {} a bench-suite run folder?",
            p.display(),
            dir.display()
        )
    })?;
    let rc: RunConfig = serde_json::from_str(&text)
        .with_context(|| format!("{} is not a run config", p.display()))?;
    Ok(rc.resolved_from(dir))
}

/// One agent config on one kind of world, its test sets and its run folder.
pub struct Arm {
    /// Label (preset name, file stem or experiment arm name).
    pub label: String,
    /// The agent config.
    pub config: agent::Config,
    /// Training worlds.
    pub train: TrainWorlds,
    /// Test sets with their worlds.
    pub sets: Arc<Vec<LoadedSet>>,
    /// Run folder.
    pub dir: PathBuf,
    /// A scripted reference policy instead of a learned agent.
    pub reference: Option<Scripted>,
    /// Write every checkpoint (and the final network) to `checkpoints/`.
    pub save_checkpoints: bool,
    /// Also score the final network on the run's own training worlds, as the
    /// test set `train-worlds` (see [`crate::sets::train_world_set`]); for random
    /// kinds only.
    pub score_train_worlds: bool,
}

impl Arm {
    /// Checks the config and prepares the run folder: a new folder gets
    /// `config.json` and `version.json`; an existing one must hold the same config.
    ///
    /// The config is fitted to the training worlds first: fresh worlds are met
    /// in order, and on random kinds (fresh or fixed) the code's start box
    /// (`env.start_rule: "code-box"`, preset `best`'s, made for Fig. 1's 70 x 70
    /// map) becomes `"uniform"` (every valid start; the code's sampler is
    /// uniform within its box), since a random world need not have a valid
    /// start in that box. `config.json` records the config as run.
    pub fn new(
        label: String,
        config: agent::Config,
        train: TrainWorlds,
        sets: Vec<LoadedSet>,
        dir: PathBuf,
    ) -> Result<Arm> {
        Arm::build(label, config, None, train, sets, dir)
    }

    /// An arm that scores the scripted policy `r` (labelled by its name) under
    /// the rules of the default config; nothing is trained. The only way to make
    /// one: a learner's label never turns it into a reference.
    pub fn reference(
        r: Scripted,
        train: TrainWorlds,
        sets: Vec<LoadedSet>,
        dir: PathBuf,
    ) -> Result<Arm> {
        Arm::build(
            r.name().to_string(),
            agent::Config::default(),
            Some(r),
            train,
            sets,
            dir,
        )
    }

    fn build(
        label: String,
        config: agent::Config,
        reference: Option<Scripted>,
        train: TrainWorlds,
        sets: Vec<LoadedSet>,
        dir: PathBuf,
    ) -> Result<Arm> {
        let mut config = config;
        if matches!(train, TrainWorlds::Fresh { .. }) {
            config.world_order = agent::WorldOrder::InOrder;
        }
        if matches!(train, TrainWorlds::Fresh { .. } | TrainWorlds::Fixed { .. })
            && config.env.start_rule == worldgen::task::StartRule::CodeBox
        {
            config.env.start_rule = worldgen::task::StartRule::Uniform;
        }
        config
            .validate()
            .with_context(|| format!("agent {label}"))?;
        let arm = Arm {
            label,
            config,
            train,
            sets: Arc::new(sets),
            dir,
            reference,
            save_checkpoints: false,
            score_train_worlds: false,
        };
        let rc = arm.run_config();
        let cfg_path = arm.dir.join("config.json");
        if cfg_path.exists() {
            remove_stale_temp_files(&arm.dir);
            let text = std::fs::read_to_string(&cfg_path)
                .with_context(|| format!("cannot read {}", cfg_path.display()))?;
            let old: RunConfig = serde_json::from_str(&text).with_context(|| {
                format!(
                    "{} is not a bench-suite run config; pass another --out",
                    cfg_path.display()
                )
            })?;
            if !old.matches(&rc) {
                bail!(
                    "{} holds a run of another config; pass another --out (or delete the folder)",
                    arm.dir.display()
                );
            }
        } else {
            std::fs::create_dir_all(arm.dir.join(SEEDS_DIR))
                .with_context(|| format!("cannot create {}", arm.dir.display()))?;
            write_json(&cfg_path, &rc.stored_in(&arm.dir))?;
            write_json(&arm.dir.join("version.json"), &version_info())?;
        }
        Ok(arm)
    }

    /// The config recorded in the run folder.
    pub fn run_config(&self) -> RunConfig {
        RunConfig {
            agent: self.label.clone(),
            config: self.config.clone(),
            train: self.train.clone(),
            test_sets: self
                .sets
                .iter()
                .map(|s| (s.set.name.clone(), s.sha256.clone()))
                .collect(),
            reference: self.reference,
        }
    }

    /// Path of a seed's result file.
    pub fn seed_path(&self, seed: u64) -> PathBuf {
        self.dir.join("seeds").join(format!("{seed}.json"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_worlds_replace_the_code_start_box_by_uniform_starts() {
        use worldgen::task::StartRule;
        let dir = std::env::temp_dir().join(format!("bench-arm-{}", std::process::id()));
        let best = agent::preset("best").unwrap();
        assert_eq!(best.env.start_rule, StartRule::CodeBox);
        let arm = |train: TrainWorlds, sub: &str| {
            Arm::new(
                "best".into(),
                best.clone(),
                train,
                Vec::new(),
                dir.join(sub),
            )
            .unwrap()
        };
        assert_eq!(arm(TrainWorlds::Static, "s").config, best);
        for (t, sub) in [("fresh", "f"), ("3", "x")] {
            let a = arm(TrainWorlds::parse("one-corner", t).unwrap(), sub);
            assert_eq!(a.config.env.start_rule, StartRule::Uniform, "{t}");
            let mut back = a.config.clone();
            back.env.start_rule = StartRule::CodeBox;
            back.world_order = best.world_order;
            assert_eq!(back, best, "{t}: nothing else changes");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Regression: runs on fresh worlds used to be refused beyond 100000
    /// episodes, when every episode's world was made before the first.
    #[test]
    fn runs_on_fresh_worlds_take_more_episodes_than_a_run_can_hold_worlds() {
        let dir = std::env::temp_dir().join(format!("bench-arm-big-{}", std::process::id()));
        let mut config = agent::preset("a2c-gru").unwrap();
        config.episodes = crate::train_worlds::MAX_TRAIN_WORLDS * 2;
        let train = TrainWorlds::parse("multi-corner", "fresh").unwrap();
        let arm = Arm::new("a2c-gru".into(), config, train, Vec::new(), dir.clone()).unwrap();
        assert_eq!(arm.config.episodes, 200_000);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_world_file_is_matched_by_its_sha256_and_stored_relative_to_the_folder() {
        let rc = |path: &str, sha: &str| RunConfig {
            agent: "best".into(),
            config: agent::Config::default(),
            train: TrainWorlds::File {
                path: path.into(),
                sha256: sha.into(),
            },
            test_sets: Vec::new(),
            reference: None,
        };
        // an old config.json with an absolute path matches the same world elsewhere
        assert!(rc("/old/machine/w.png", "ab").matches(&rc("../w.png", "ab")));
        assert!(!rc("/old/machine/w.png", "ab").matches(&rc("/old/machine/w.png", "cd")));
        let check = |from: &str, to: &str, want: &str| {
            assert_eq!(
                relative_path(Path::new(from), Path::new(to)),
                PathBuf::from(want),
                "{from} -> {to}"
            );
        };
        check("/a/b/run", "/a/b/w.png", "../w.png");
        check("/a/b/run", "/a/b/run/w.png", "w.png");
        check("/a/x/run", "/a/y/z/w.png", "../../y/z/w.png");
        assert_eq!(
            rc("../w.png", "ab")
                .resolved_from(Path::new("/a/run"))
                .train,
            rc("/a/run/../w.png", "ab").train
        );
        assert_eq!(
            rc("/abs/w.png", "ab")
                .resolved_from(Path::new("/a/run"))
                .train,
            rc("/abs/w.png", "ab").train
        );
    }
}
