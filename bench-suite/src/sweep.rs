//! Arms, seeds and shards: what a sweep runs, and running it.
//!
//! An [`Arm`] is one agent config trained on one kind of world, scored on a list
//! of test sets, stored in one run folder. [`execute`] runs the (arm, seed) jobs
//! of one or more arms on a rayon pool. Each job is a pure function of its arm
//! and seed, and results are gathered by seed, so the thread count never changes
//! a result.

use crate::job::{run_job, LoadedSet};
use crate::output;
use crate::progress::Progress;
use crate::results::Summary;
use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;
use worldgen::testset::{GeneratedSize, TestSet};
use worldgen::{Kind, WorldParams, WorldSpec};

/// The worlds a run trains on.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum TrainWorlds {
    /// The static world of Fig. 1.
    Static,
    /// Fig. 1 with its target drawn in another shape (the ablation's
    /// target-shape arm; `Plus` is [`TrainWorlds::Static`]). Scored on the four
    /// static sets of that world, which hold Fig. 1's starts.
    StaticTarget {
        /// The target's shape.
        target: worldgen::TargetShape,
    },
    /// A new world of `kind` every episode: episode `i` of the run with seed `s`
    /// plays world seed `s * 2^32 + i` (all in the training range, below 2^63;
    /// the arm sets the config's `world_order` to `in-order`), so no episode
    /// meets a world twice and no two runs share a world.
    Fresh {
        /// Kind of world.
        kind: Kind,
        /// `rotated --any-angle`.
        any_angle: bool,
    },
    /// The `n` training worlds of seeds `0..n` (the same for every run seed, as
    /// Procgen's `num_levels`), one drawn per episode.
    Fixed {
        /// Kind of world.
        kind: Kind,
        /// `rotated --any-angle`.
        any_angle: bool,
        /// Number of training worlds.
        n: u32,
    },
    /// One world from a PNG file (`--world FILE.png`), for example the static
    /// world with another geometry; it is read again, and checked against its
    /// sha256, when each run starts. It has no built-in test set. A run folder
    /// is known by the world's sha256, not by where its file lies: a copied or
    /// moved folder still matches.
    File {
        /// The file: in a run folder's `config.json` relative to that folder
        /// (older configs hold an absolute path, still read); in memory, a
        /// path that opens from the working directory.
        path: String,
        /// sha256 of the world's pixels ([`worldgen::World::sha256`]).
        sha256: String,
    },
}

impl TrainWorlds {
    /// From `--world` and `--train-worlds`.
    pub fn parse(world: &str, train_worlds: &str) -> Result<TrainWorlds> {
        if world.ends_with(".png") {
            let path = std::fs::canonicalize(world)
                .with_context(|| format!("--world {world}: cannot read it"))?;
            let w = read_world(&path.to_string_lossy())?;
            return Ok(TrainWorlds::File {
                path: path.to_string_lossy().into_owned(),
                sha256: w.sha256(),
            });
        }
        let (kind_name, any_angle) = match world.strip_suffix("-any-angle") {
            Some(k) => (k, true),
            None => (world, false),
        };
        let kind: Kind = kind_name
            .parse()
            .map_err(|_| Usage(format!("unknown --world '{world}'; use static, one-corner, rotated, rotated-any-angle or multi-corner")))?;
        if any_angle && kind != Kind::Rotated {
            usage!("unknown --world '{world}'; only rotated takes -any-angle");
        }
        if kind == Kind::Static {
            return Ok(TrainWorlds::Static);
        }
        if train_worlds == "fresh" {
            return Ok(TrainWorlds::Fresh { kind, any_angle });
        }
        let n: u32 = train_worlds
            .parse()
            .ok()
            .filter(|&n| (1..=MAX_TRAIN_WORLDS).contains(&n))
            .ok_or_else(|| Usage(format!("--train-worlds '{train_worlds}' must be 'fresh' or a whole number of worlds in 1..={MAX_TRAIN_WORLDS}")))?;
        Ok(TrainWorlds::Fixed { kind, any_angle, n })
    }

    /// A short description, e.g. `multi-corner (a new world every episode)`.
    pub fn describe(&self) -> String {
        match self {
            TrainWorlds::Static => "the static world".into(),
            TrainWorlds::StaticTarget { target } => {
                format!("the static world with a {target} target")
            }
            TrainWorlds::Fresh { kind, any_angle } => {
                format!(
                    "{}{} (a new world every episode)",
                    kind,
                    if *any_angle { "-any-angle" } else { "" }
                )
            }
            TrainWorlds::Fixed { kind, any_angle, n } => {
                format!(
                    "{}{} ({n} training worlds)",
                    kind,
                    if *any_angle { "-any-angle" } else { "" }
                )
            }
            TrainWorlds::File { path, .. } => format!("the world of {path}"),
        }
    }

    /// The training worlds of run `seed` (`episodes` of them for `Fresh`).
    pub fn worlds(&self, seed: u64, episodes: u32) -> Result<Vec<worldgen::World>> {
        if let TrainWorlds::File { path, sha256 } = self {
            let w = read_world(path)?;
            if &w.sha256() != sha256 {
                bail!("the training world {path} changed since the run folder was made (sha256 differs); pass another --out");
            }
            return Ok(vec![w]);
        }
        Ok(self
            .specs(seed, episodes)
            .iter()
            .map(|s| s.generate())
            .collect())
    }

    /// The specs of the training worlds of run `seed` (`episodes` of them for
    /// `Fresh`; none for a world from a file).
    pub fn specs(&self, seed: u64, episodes: u32) -> Vec<WorldSpec> {
        let params = |any_angle: bool| WorldParams {
            any_angle,
            ..WorldParams::default()
        };
        let spec = |kind: Kind, any_angle: bool, s: u64| {
            WorldSpec::new(kind, s, &params(any_angle)).expect("default parameters are valid")
        };
        match *self {
            TrainWorlds::Static => vec![WorldSpec::static_world()],
            TrainWorlds::StaticTarget { target } => vec![WorldSpec::static_with(target)],
            TrainWorlds::Fresh { kind, any_angle } => (0..episodes)
                .map(|e| spec(kind, any_angle, fresh_world_seed(seed, e)))
                .collect(),
            TrainWorlds::Fixed { kind, any_angle, n } => {
                (0..n as u64).map(|s| spec(kind, any_angle, s)).collect()
            }
            TrainWorlds::File { .. } => Vec::new(),
        }
    }

    /// True for Fig. 1's one world, with either target.
    pub fn is_static(&self) -> bool {
        matches!(self, TrainWorlds::Static | TrainWorlds::StaticTarget { .. })
    }

    /// Name of the built-in held-out test set of this kind.
    pub fn heldout_set(&self) -> Option<String> {
        match self {
            TrainWorlds::Static | TrainWorlds::StaticTarget { .. } | TrainWorlds::File { .. } => {
                None
            }
            TrainWorlds::Fresh { kind, any_angle }
            | TrainWorlds::Fixed {
                kind, any_angle, ..
            } => Some(format!(
                "{}{}",
                kind,
                if *any_angle { "-any-angle" } else { "" }
            )),
        }
    }
}

/// Reads and validates a PNG world.
fn read_world(path: &str) -> Result<worldgen::World> {
    // size-capped read, the PNG header checked before any pixel is decoded
    Ok(worldgen::World::read_png(Path::new(path), None)?)
}

/// The largest agent config file read (bytes); a config is a few KB.
pub const MAX_CONFIG_BYTES: u64 = 16 << 20;

/// The text of an agent config file, read up to [`MAX_CONFIG_BYTES`] (`-`:
/// standard input), so that `/dev/zero` or an endless pipe is refused.
fn read_config_text(name: &str) -> Result<String> {
    let bytes = worldgen::read_capped(Path::new(name), MAX_CONFIG_BYTES, "an agent config")?;
    String::from_utf8(bytes).with_context(|| format!("agent config {name} is not UTF-8 text"))
}

/// The test sets a run is scored on by default: the four static-world sets for
/// the static world, the held-out set of the kind otherwise.
pub fn default_sets(train: &TrainWorlds) -> Result<Vec<LoadedSet>> {
    let names: Vec<String> = match train.heldout_set() {
        None if matches!(train, TrainWorlds::File { .. }) => Vec::new(),
        None => ["standard", "corner", "above", "below"]
            .map(String::from)
            .to_vec(),
        Some(name) => vec![name],
    };
    names
        .iter()
        .map(|n| {
            let params = match train {
                TrainWorlds::StaticTarget { target } => WorldParams {
                    target: *target,
                    ..WorldParams::default()
                },
                _ => WorldParams::default(),
            };
            let set = TestSet::builtin(n, GeneratedSize::default(), &params)?;
            LoadedSet::new(set)
        })
        .collect()
}

/// Reads a test set file and the worlds it names (regenerated from their specs or
/// read from their PNG files), checking each world's sha256.
pub fn load_testset(path: &Path) -> Result<LoadedSet> {
    // size-capped read ('-' is standard input), parsed and checked like any set
    let set = TestSet::read(path)?;
    LoadedSet::from_file_set(set, path.parent().unwrap_or(Path::new(".")))
}

/// The scripted reference policies, named like agents.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Reference {
    /// A uniformly random move every step.
    Random,
    /// A shortest route, knowing the whole world.
    Oracle,
    /// Follows the path by view and own track, turning back at dead ends.
    Follow,
}

impl Reference {
    /// Every reference policy.
    pub const ALL: [Reference; 3] = [Reference::Random, Reference::Oracle, Reference::Follow];

    /// Its name: `random`, `oracle` or `follow`.
    pub fn name(self) -> &'static str {
        match self {
            Reference::Random => "random",
            Reference::Oracle => "oracle",
            Reference::Follow => "follow",
        }
    }

    /// The reference policy called `name`, if any.
    pub fn parse(name: &str) -> Option<Reference> {
        match name {
            "random" => Some(Reference::Random),
            "oracle" => Some(Reference::Oracle),
            "follow" => Some(Reference::Follow),
            _ => None,
        }
    }
}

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

/// A usage error: a bad argument or value of the command line, refused before
/// anything runs. `main` exits with code 2 for it (1 for every other error).
#[derive(Debug)]
pub struct Usage(pub String);

impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Usage {}

/// `bail!` for a [`Usage`] error.
macro_rules! usage {
    ($($t:tt)*) => { return Err(anyhow::Error::new($crate::sweep::Usage(format!($($t)*)))) };
}
pub(crate) use usage;

/// What `--agent` names, decided from its spelling alone: a path is a path, a
/// name is a name ([`parse_agent_arg`]).
#[derive(Clone, Debug, PartialEq)]
pub enum AgentArg {
    /// A preset of [`agent::preset`], with its name as label.
    Preset(String, agent::Config),
    /// A scripted reference policy, named `random`, `oracle` or `follow`.
    Reference(Reference),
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
    let known = Reference::parse(name).is_some() || agent::preset(name).is_ok();
    if known && Path::new(name).exists() {
        usage!(
            "--agent {name}: both a preset name and a file in this folder; write ./{name} for the file, or run from another folder for the preset"
        );
    }
    if let Some(r) = Reference::parse(name) {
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

/// Parses `A..B`, `A..=B` or `a,b,c` into ascending, distinct seeds.
pub fn parse_seeds(s: &str) -> Result<Vec<u64>> {
    let bad = || anyhow::anyhow!("--seeds '{s}': expected A..B, A..=B or a list like 0,3,7");
    let mut seeds: Vec<u64> = if let Some((a, b)) = s.split_once("..") {
        let a: u64 = a.trim().parse().map_err(|_| bad())?;
        let (b, inclusive) = match b.strip_prefix('=') {
            Some(b) => (b, true),
            None => (b, false),
        };
        let b: u64 = b.trim().parse().map_err(|_| bad())?;
        let end = if inclusive {
            b.checked_add(1).ok_or_else(bad)?
        } else {
            b
        };
        if end <= a {
            bail!("--seeds '{s}' is empty");
        }
        if end - a > 100_000 {
            bail!("--seeds '{s}' has more than 100000 seeds");
        }
        (a..end).collect()
    } else {
        s.split(',')
            .map(|x| x.trim().parse::<u64>().map_err(|_| bad()))
            .collect::<Result<_>>()?
    };
    seeds.sort_unstable();
    seeds.dedup();
    if let Some(&big) = seeds.iter().find(|&&x| x > MAX_RUN_SEED) {
        bail!("--seeds '{s}': seed {big} is above the largest run seed {MAX_RUN_SEED} (2^31 - 1), which keeps every run's fresh training worlds its own");
    }
    Ok(seeds)
}

/// The most training worlds a run holds in memory (`--train-worlds N`, or the
/// episodes of a run on fresh worlds, which are generated when it starts):
/// about 5 KB each on a 70 x 70 map.
pub const MAX_TRAIN_WORLDS: u32 = 100_000;

/// The largest run seed, 2^31 - 1: run seed `s` trains on fresh world seeds
/// `s * 2^32 + i` ([`fresh_world_seed`]), which for `s < 2^31` and any episode
/// `i < 2^32` are distinct for distinct `(s, i)` and stay in the training range
/// below 2^63 ([`worldgen::TEST_SEED_BASE`]).
pub const MAX_RUN_SEED: u64 = (1 << 31) - 1;

/// The world seed of episode `episode` of run seed `seed` on fresh worlds:
/// `seed * 2^32 + episode`, injective on seeds up to [`MAX_RUN_SEED`].
pub fn fresh_world_seed(seed: u64, episode: u32) -> u64 {
    debug_assert!(seed <= MAX_RUN_SEED, "run seed {seed} above MAX_RUN_SEED");
    ((seed << 32) | u64::from(episode)) & (worldgen::TEST_SEED_BASE - 1)
}

/// Parses `i/n` with `0 <= i < n`.
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let bad = || anyhow::anyhow!("--shard '{s}': expected I/N with 0 <= I < N, e.g. 0/4");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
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
    pub reference: Option<Reference>,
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
    pub reference: Option<Reference>,
    /// Write every checkpoint (and the final network) to `checkpoints/`.
    pub save_checkpoints: bool,
    /// Also score the final network on the run's own training worlds, as the
    /// test set `train-worlds` (see [`crate::job::train_world_set`]); for random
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
        r: Reference,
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
        reference: Option<Reference>,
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
        if matches!(train, TrainWorlds::Fresh { .. }) && config.episodes > MAX_TRAIN_WORLDS {
            bail!(
                "agent {label}: {} episodes on fresh worlds; at most {MAX_TRAIN_WORLDS} (each episode's world is generated when the run starts)",
                config.episodes
            );
        }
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
            pathsearch_cli::remove_stale_temp_files(&[&arm.dir, &arm.dir.join(output::SEEDS_DIR)]);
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
            std::fs::create_dir_all(arm.dir.join(output::SEEDS_DIR))
                .with_context(|| format!("cannot create {}", arm.dir.display()))?;
            output::write_json(&cfg_path, &rc.stored_in(&arm.dir))?;
            output::write_json(&arm.dir.join("version.json"), &output::version_info())?;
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

/// What [`execute`] did.
pub struct Report<'a> {
    /// Each arm with the summary of all its finished seeds.
    pub arms: Vec<(&'a Arm, Summary)>,
    /// Jobs run now.
    pub ran: usize,
    /// Jobs skipped because their seed file existed.
    pub skipped: usize,
    /// Elapsed wall time, seconds.
    pub elapsed_s: f64,
}

/// Runs every (arm, seed) job of `arms` x `seeds` (in that order; with `shard =
/// (i, n)` only jobs `i, i + n, ...`), skipping seeds already finished, on
/// `threads` workers; then summarises each arm's folder. A packed folder
/// (`seeds.jsonl.gz`) holding every seed asked for is only re-summarised; one
/// lacking a seed is refused before anything runs (unpack it first).
pub fn execute<'a>(
    arms: &'a [Arm],
    seeds: &[u64],
    shard: Option<(usize, usize)>,
    threads: Option<usize>,
    quiet: bool,
) -> Result<Report<'a>> {
    let all: Vec<(usize, u64)> = (0..arms.len())
        .flat_map(|a| seeds.iter().map(move |&s| (a, s)))
        .collect();
    let mine: Vec<(usize, u64)> = all
        .into_iter()
        .enumerate()
        .filter(|(k, _)| shard.is_none_or(|(i, n)| k % n == i))
        .map(|(_, j)| j)
        .collect();
    // a packed folder (seeds.jsonl.gz) is complete or refused: new seed files
    // are never mixed into it
    let mut packed = Vec::new();
    for arm in arms {
        packed.push(if output::is_packed(&arm.dir) {
            Some(output::seeds_present(&arm.dir)?)
        } else {
            None
        });
    }
    for &(a, s) in &mine {
        if packed[a].as_ref().is_some_and(|p| !p.contains(&s)) {
            let d = arms[a].dir.display();
            bail!("{d} is packed (seeds.jsonl.gz) and lacks seed {s}; run `bench-suite unpack {d}` before training more seeds into it");
        }
    }
    let todo: Vec<(usize, u64)> = mine
        .iter()
        .copied()
        .filter(|&(a, s)| packed[a].is_none() && !arms[a].seed_path(s).exists())
        .collect();
    let skipped = mine.len() - todo.len();
    let episodes: u64 = todo
        .iter()
        .map(|&(a, _)| arms[a].config.episodes as u64)
        .sum();
    let progress = Progress::new(todo.len(), episodes, quiet);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .context("cannot start worker threads")?;
    let start = Instant::now();
    let outcomes: Vec<Result<()>> = pool.install(|| {
        todo.par_iter()
            .map(|&(a, seed)| {
                let arm = &arms[a];
                let (result, checkpoints) = run_job(arm, seed, &|n| progress.episodes(n))?;
                if arm.save_checkpoints && !checkpoints.is_empty() {
                    let dir = arm.dir.join("checkpoints");
                    std::fs::create_dir_all(&dir)
                        .with_context(|| format!("cannot create {}", dir.display()))?;
                    for (episode, bytes) in &checkpoints {
                        output::write_file(&dir.join(format!("{seed}-{episode}.ckpt")), bytes)?;
                    }
                }
                // the seed file last: its presence means the seed is complete
                output::write_json(&arm.seed_path(seed), &result)?;
                progress.run_done(&arm.label, seed, &result);
                Ok(())
            })
            .collect()
    });
    progress.finish();
    for o in outcomes {
        o?;
    }
    let elapsed_s = start.elapsed().as_secs_f64();
    let mut summaries = Vec::new();
    for arm in arms {
        summaries.push((arm, output::finish_run(&arm.dir, &arm.label)?));
    }
    Ok(Report {
        arms: summaries,
        ran: todo.len(),
        skipped,
        elapsed_s,
    })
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

    #[test]
    fn seeds_parse_as_ranges_and_lists() {
        assert_eq!(parse_seeds("0..3").unwrap(), vec![0, 1, 2]);
        assert_eq!(parse_seeds("2..=4").unwrap(), vec![2, 3, 4]);
        assert_eq!(parse_seeds("7, 3,3").unwrap(), vec![3, 7]);
        assert!(parse_seeds("5..5").is_err());
        assert!(parse_seeds("a..b").is_err());
        assert!(parse_seeds("1,x").is_err());
    }

    /// Seeds s and s + 2^31 used to get the same fresh training worlds (the
    /// world seed `s << 32` was cut to 63 bits): such seeds are refused now.
    #[test]
    fn run_seeds_that_would_share_fresh_worlds_are_refused() {
        assert_eq!(parse_seeds("2147483647").unwrap(), vec![MAX_RUN_SEED]);
        for bad in ["2147483648", "0,2147483648", "2147483640..2147483650"] {
            let e = parse_seeds(bad).unwrap_err().to_string();
            assert!(e.contains("largest run seed 2147483647"), "{bad}: {e}");
        }
    }

    proptest::proptest! {
        /// Distinct (run seed, episode) pairs within the accepted range never
        /// share a fresh world, and every world seed is a training seed.
        #[test]
        fn fresh_world_seeds_are_distinct_and_below_the_test_range(
            s1 in 0..=MAX_RUN_SEED, e1: u32, s2 in 0..=MAX_RUN_SEED, e2: u32,
        ) {
            let (a, b) = (fresh_world_seed(s1, e1), fresh_world_seed(s2, e2));
            proptest::prop_assert!(a < worldgen::TEST_SEED_BASE && b < worldgen::TEST_SEED_BASE);
            proptest::prop_assert_eq!(a == b, (s1, e1) == (s2, e2));
            // neighbours too: the same seed, the next episode; the next seed
            proptest::prop_assert_ne!(fresh_world_seed(s1, e1), fresh_world_seed((s1 + 1) & MAX_RUN_SEED, e1));
        }
    }

    #[test]
    fn shards_parse_and_reject_out_of_range() {
        assert_eq!(parse_shard("1/4").unwrap(), (1, 4));
        assert!(parse_shard("4/4").is_err());
        assert!(parse_shard("0/0").is_err());
        assert!(parse_shard("1-4").is_err());
    }

    #[test]
    fn train_worlds_parse() {
        assert_eq!(
            TrainWorlds::parse("static", "fresh").unwrap(),
            TrainWorlds::Static
        );
        assert_eq!(
            TrainWorlds::parse("rotated-any-angle", "10").unwrap(),
            TrainWorlds::Fixed {
                kind: Kind::Rotated,
                any_angle: true,
                n: 10
            }
        );
        assert!(TrainWorlds::parse("one-corner-any-angle", "fresh").is_err());
        assert!(TrainWorlds::parse("maze", "fresh").is_err());
        assert!(TrainWorlds::parse("one-corner", "0").is_err());
        assert!(TrainWorlds::parse("one-corner", "100000").is_ok());
        let e = TrainWorlds::parse("one-corner", "100001")
            .unwrap_err()
            .to_string();
        assert!(e.contains("1..=100000"), "{e}");
    }

    #[test]
    fn fresh_training_worlds_stay_in_the_training_range_and_differ_by_seed() {
        let t = TrainWorlds::Fresh {
            kind: Kind::MultiCorner,
            any_angle: false,
        };
        let a = t.specs(1, 5);
        let b = t.specs(2, 5);
        assert_eq!(a.len(), 5);
        for s in a.iter().chain(&b) {
            assert!(!worldgen::testset::is_test_seed(s.seed()));
        }
        assert!(a.iter().all(|x| !b.contains(x)));
    }
}
