//! The worlds a run trains on ([`TrainWorlds`]) and the seeds of fresh
//! training worlds ([`fresh_world_seed`]).

use crate::error::{usage, Usage};
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;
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

    /// The training worlds of run `seed` as the agent takes them: fresh ones
    /// made one at a time as episodes need them (a run of any length holds
    /// one world, not `episodes`), any other kind listed in `held`, which
    /// the result borrows. The same worlds as [`TrainWorlds::worlds`].
    pub fn supply<'a>(
        &self,
        seed: u64,
        episodes: u32,
        held: &'a mut Vec<worldgen::World>,
    ) -> Result<agent::Worlds<'a>> {
        if let TrainWorlds::Fresh { kind, any_angle } = *self {
            return Ok(agent::Worlds::Made {
                count: episodes.max(1) as usize,
                make: std::sync::Arc::new(move |e| {
                    spec(kind, any_angle, fresh_world_seed(seed, e as u32)).generate()
                }),
            });
        }
        *held = self.worlds(seed, episodes)?;
        Ok(agent::Worlds::Listed(held))
    }

    /// The specs of the training worlds of run `seed` (`episodes` of them for
    /// `Fresh`; none for a world from a file).
    pub fn specs(&self, seed: u64, episodes: u32) -> Vec<WorldSpec> {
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

/// The spec of a random world of `kind` with world seed `s`, default
/// parameters otherwise.
fn spec(kind: Kind, any_angle: bool, s: u64) -> WorldSpec {
    let params = WorldParams {
        any_angle,
        ..WorldParams::default()
    };
    WorldSpec::new(kind, s, &params).expect("default parameters are valid")
}

/// Reads and validates a PNG world.
fn read_world(path: &str) -> Result<worldgen::World> {
    // size-capped read, the PNG header checked before any pixel is decoded
    Ok(worldgen::World::read_png(Path::new(path), None)?)
}

/// The most training worlds a run holds in memory (`--train-worlds N`):
/// about 45 kB each on a 70 x 70 map, with its environment and start sampler.
/// Runs on fresh worlds make them one at a time, so their episodes have no
/// such bound.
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

#[cfg(test)]
mod tests {
    use super::*;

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

    /// Fresh worlds are made one at a time, the same as the listed ones and
    /// with no bound on their count; other kinds are listed.
    #[test]
    fn fresh_worlds_are_supplied_one_at_a_time_as_the_listed_ones() {
        let t = TrainWorlds::parse("multi-corner", "fresh").unwrap();
        let listed = t.worlds(4, 6).unwrap();
        let mut held = Vec::new();
        match t.supply(4, 6, &mut held).unwrap() {
            agent::Worlds::Made { count, make } => {
                assert_eq!(count, 6);
                for (i, w) in listed.iter().enumerate() {
                    assert_eq!(&make(i), w, "world {i}");
                }
            }
            other => panic!("fresh worlds listed: {other:?}"),
        }
        assert!(held.is_empty());
        // more episodes than a run could hold as listed worlds
        let big = MAX_TRAIN_WORLDS + 1;
        match t.supply(4, big, &mut held).unwrap() {
            agent::Worlds::Made { count, make } => {
                assert_eq!(count, big as usize);
                let last = make(big as usize - 1);
                let spec = &t.specs(4, big)[big as usize - 1];
                assert_eq!(last, spec.generate());
            }
            other => panic!("fresh worlds listed: {other:?}"),
        }
        let fixed = TrainWorlds::parse("one-corner", "3").unwrap();
        match fixed.supply(0, 10, &mut held).unwrap() {
            agent::Worlds::Listed(w) => assert_eq!(w, &fixed.worlds(0, 10).unwrap()[..]),
            other => panic!("fixed worlds made: {other:?}"),
        }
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
