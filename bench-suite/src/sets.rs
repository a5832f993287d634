//! Test sets with their worlds in memory ([`LoadedSet`]): the built-in sets a
//! run is scored on by default, test set files, and a run's own training
//! worlds as a set.

use crate::train_worlds::TrainWorlds;
use anyhow::Result;
use std::path::Path;
use worldgen::testset::{GeneratedSize, StartFilter, TestSet, WorldSource};
use worldgen::{World, WorldParams};

/// A test set with its worlds in memory.
#[derive(Clone)]
pub struct LoadedSet {
    /// The set.
    pub set: TestSet,
    /// Its worlds, in `set.worlds` order.
    pub worlds: Vec<World>,
    /// sha256 of the set's JSON.
    pub sha256: String,
}

impl LoadedSet {
    /// A set whose worlds are all generated from specs.
    pub fn new(set: TestSet) -> Result<LoadedSet> {
        LoadedSet::from_file_set(set, Path::new("."))
    }

    /// A set whose worlds are generated from specs or read from PNG files (paths as
    /// written, else relative to `base`, the set file's folder); every world's
    /// sha256 must match the set.
    pub fn from_file_set(set: TestSet, base: &Path) -> Result<LoadedSet> {
        // each world's sha256, and every start inside its map, obeying the
        // set's start rule, with its recorded distance and corners
        let worlds = set.load_worlds(base)?;
        let sha256 = worldgen::sha256_hex(set.to_json().as_bytes());
        Ok(LoadedSet {
            set,
            worlds,
            sha256,
        })
    }
}

/// Name of the score of a run on its own training worlds.
pub const TRAIN_WORLDS: &str = "train-worlds";

/// Most worlds and most starts in all of a [`train_world_set`].
pub const TRAIN_SET_WORLDS: usize = 100;
/// See [`TRAIN_SET_WORLDS`].
pub const TRAIN_SET_STARTS: usize = 1000;

/// Training worlds as a test set, built like the held-out sets: the first (up to)
/// 100 of `worlds`, each with up to `1000 / worlds` starts (at least 10) whose
/// route passes a corner, drawn as [`TestSet::from_worlds`] does. So one training
/// world gives up to 1000 starts and 100 or more give 10 each. A run scores the
/// first 100 of a fixed set of training worlds, or the last 100 fresh ones it met.
pub fn train_world_set(worlds: &[World]) -> Result<LoadedSet> {
    let n = worlds.len().min(TRAIN_SET_WORLDS);
    let per_world = (TRAIN_SET_STARTS / n.max(1)).max(10);
    let ws: Vec<(WorldSource, World)> = worlds[..n]
        .iter()
        .enumerate()
        .map(|(i, w)| (WorldSource::File(format!("training world {i}")), w.clone()))
        .collect();
    let set = TestSet::from_worlds(
        TRAIN_WORLDS,
        "the run's own training worlds",
        ws,
        StartFilter::Corner,
        Some(per_world),
    )?;
    let sha256 = worldgen::sha256_hex(set.to_json().as_bytes());
    Ok(LoadedSet {
        set,
        worlds: worlds[..n].to_vec(),
        sha256,
    })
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
