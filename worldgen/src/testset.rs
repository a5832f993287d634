//! [`TestSet`]s: lists of (world, start) on which any agent can be scored.
//!
//! A world in a set is named by its [`WorldSpec`] and the sha256 of its PNG, so a
//! set can be checked against the generator byte for byte. Every start obeys the
//! start rule ([`crate::is_valid_start`]) and carries its shortest distance to the
//! target and the number of corners on its route along the path.
//!
//! Seeds are split once for the whole project: training worlds use seeds below
//! [`TEST_SEED_BASE`] = 2^63, held-out test worlds use `TEST_SEED_BASE + i`. The
//! two ranges are disjoint by construction.

use crate::path::{distances_to_target, is_valid_start, Layout};
use crate::spec::{Kind, TargetShape, WorldParams, WorldSpec};
use crate::world::World;
use crate::SpecError;
use glam::IVec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// First seed of the held-out test range; training seeds are `0..TEST_SEED_BASE`.
pub const TEST_SEED_BASE: u64 = 1 << 63;
/// The view size all built-in sets assume.
pub const VIEW: u32 = 7;
/// Number of starts in the `standard` set (III-C).
pub const STANDARD_STARTS: usize = 33;

const STREAM_STANDARD: u64 = 10;
const STREAM_STARTS: u64 = 20;

/// True if `seed` belongs to the held-out test range.
pub fn is_test_seed(seed: u64) -> bool {
    seed >= TEST_SEED_BASE
}

/// Where a world of a test set comes from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WorldSource {
    /// Generated from a spec.
    Spec(WorldSpec),
    /// Read from a PNG file (path as given when the set was made).
    File(String),
}

/// One world of a test set.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct WorldRef {
    /// How to obtain the world.
    pub source: WorldSource,
    /// Lowercase hex sha256 of the world's PNG bytes.
    pub sha256: String,
}

/// One start of a test set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Start {
    /// Index into [`TestSet::worlds`].
    pub world: usize,
    /// Column of the start, in pixels.
    pub x: i32,
    /// Row of the start, in pixels.
    pub y: i32,
    /// Shortest number of moves to the target (see [`crate::distances_to_target`]).
    pub distance: u32,
    /// Corners on the route along the path from the start to the target.
    pub corners: u32,
}

impl Start {
    /// The start as a point.
    pub fn point(&self) -> IVec2 {
        IVec2::new(self.x, self.y)
    }
}

/// A named list of (world, start).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TestSet {
    /// Short name, for example `standard`.
    pub name: String,
    /// What the set tests and how it was made.
    pub description: String,
    /// View size (odd) the start rule was applied with.
    pub view: u32,
    /// The worlds.
    pub worlds: Vec<WorldRef>,
    /// The starts, grouped by world, row-major within a world.
    pub starts: Vec<Start>,
}

/// Which starts of a world a set keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StartFilter {
    /// Every valid start.
    Any,
    /// Starts whose route along the path to the target passes at least one corner.
    Corner,
    /// Valid starts inside an inclusive rectangle of the map, in pixels (the
    /// areas of Fig. 6: [`AREA_1`], [`AREA_2`]).
    Area(Area),
}

/// An inclusive rectangle of pixels, `x0..=x1` by `y0..=y1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Area {
    /// First column.
    pub x0: i32,
    /// Last column (included).
    pub x1: i32,
    /// First row.
    pub y0: i32,
    /// Last row (included).
    pub y1: i32,
}

impl Area {
    /// True if `p` lies in the rectangle.
    pub fn contains(&self, p: IVec2) -> bool {
        (self.x0..=self.x1).contains(&p.x) && (self.y0..=self.y1).contains(&p.y)
    }
}

/// Area 1 of Fig. 6 on Fig. 1: x 12..=18, y 14..=36, the vertical leg above the
/// target up to the corner.
pub const AREA_1: Area = Area {
    x0: 12,
    x1: 18,
    y0: 14,
    y1: 36,
};
/// Area 2 of Fig. 6 on Fig. 1: x 12..=18, y 37..=56, the vertical leg below the
/// target to its end.
pub const AREA_2: Area = Area {
    x0: 12,
    x1: 18,
    y0: 37,
    y1: 56,
};

/// The names of the built-in sets, as accepted by [`TestSet::builtin`].
pub const BUILTIN: [&str; 9] = [
    "standard",
    "corner",
    "above",
    "below",
    "one-corner",
    "rotated",
    "rotated-any-angle",
    "multi-corner",
    "multi-corner-code",
];

/// Size of a generated set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GeneratedSize {
    /// Number of worlds, from seeds `TEST_SEED_BASE + first .. + first + worlds`.
    pub worlds: u32,
    /// Starts per world (fewer where a world has fewer qualifying starts).
    pub starts: u32,
    /// Offset of the first seed within the test range.
    pub first: u64,
}

impl Default for GeneratedSize {
    fn default() -> Self {
        GeneratedSize {
            worlds: 100,
            starts: 10,
            first: 0,
        }
    }
}

/// Errors of building a test set.
#[derive(Debug, thiserror::Error)]
pub enum TestSetError {
    /// The set name is not a built-in set.
    #[error("unknown test set '{0}'; use one of: standard, corner, above, below, one-corner, rotated, rotated-any-angle, multi-corner, multi-corner-code")]
    Unknown(String),
    /// The world parameters were refused.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// A world's path cannot be read as a line (needed for corner routes).
    #[error("world {label}: {source}")]
    Layout {
        /// Which world.
        label: String,
        /// What is wrong with it.
        source: crate::path::LayoutError,
    },
}

impl TestSet {
    /// A built-in set by name. `size` and `params` apply to the generated sets
    /// (`one-corner`, `rotated`, `multi-corner`) only.
    pub fn builtin(
        name: &str,
        size: GeneratedSize,
        params: &WorldParams,
    ) -> Result<TestSet, TestSetError> {
        let target = params.target;
        let static_world = || {
            let spec = WorldSpec::static_with(target);
            let world = spec.generate();
            vec![(WorldSource::Spec(spec), world)]
        };
        match name {
            "standard" => Ok(TestSet::standard_with(target)),
            "corner" => TestSet::from_worlds(
                "corner",
                "static world, every start whose route along the path turns the corner",
                static_world(),
                StartFilter::Corner,
                None,
            ),
            "above" => TestSet::from_worlds(
                "above",
                "static world, area 1 of Fig. 6 (x 12..18, y 14..36, above the target): every valid start in it",
                static_world(),
                StartFilter::Area(AREA_1),
                None,
            ),
            "below" => TestSet::from_worlds(
                "below",
                "static world, area 2 of Fig. 6 (x 12..18, y 37..56, below the target): every valid start in it",
                static_world(),
                StartFilter::Area(AREA_2),
                None,
            ),
            "one-corner" => TestSet::generated(Kind::OneCorner, size, params),
            "rotated" => TestSet::generated(Kind::Rotated, size, params),
            "rotated-any-angle" => {
                let params = WorldParams {
                    any_angle: true,
                    ..params.clone()
                };
                TestSet::generated(Kind::Rotated, size, &params)
            }
            "multi-corner" => TestSet::generated(Kind::MultiCorner, size, params),
            "multi-corner-code" => {
                let params = WorldParams {
                    generator: crate::spec::Generator::Code,
                    corners: None,
                    ..params.clone()
                };
                TestSet::generated(Kind::MultiCorner, size, &params)
            }
            other => Err(TestSetError::Unknown(other.to_string())),
        }
    }

    /// The `standard` set: the static world with 33 distinct starts drawn by the
    /// code's training rule ([`crate::task::StartRule::CodeBox`]: x, then y,
    /// uniform in [15, 54], redrawn until the 7 x 7 view shows path and no target
    /// pixel, and here also until the start is new) from a fixed ChaCha8 stream
    /// (seed 0, stream 10). The report's own 33 starts are not known.
    pub fn standard() -> TestSet {
        TestSet::standard_with(TargetShape::Plus)
    }

    /// [`TestSet::standard`] on Fig. 1 with the target drawn as `target` (the
    /// same rule and stream; with a line target the valid starts, and so the
    /// starts drawn, are the same as with Fig. 1's plus).
    pub fn standard_with(target: TargetShape) -> TestSet {
        let spec = WorldSpec::static_with(target);
        let world = spec.generate();
        let layout = Layout::from_world(&world).expect("the static world is a line");
        let dist = distances_to_target(&world);
        let sampler =
            crate::task::StartSampler::with_rule(&world, VIEW, 0, crate::task::StartRule::CodeBox)
                .expect("Fig. 1 has valid starts in the code's box");
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        rng.set_stream(STREAM_STANDARD);
        let mut picked: Vec<IVec2> = Vec::with_capacity(STANDARD_STARTS);
        while picked.len() < STANDARD_STARTS.min(sampler.len()) {
            let p = sampler.sample(0, &mut rng);
            if !picked.contains(&p) {
                picked.push(p);
            }
        }
        picked.sort_by_key(|p| (p.y, p.x));
        let starts = picked
            .into_iter()
            .map(|p| make_start(0, p, &world, &layout, &dist))
            .collect();
        TestSet {
            name: "standard".into(),
            description: "static world, 33 distinct starts drawn by the code's training rule (x, y uniform in [15, 54], redrawn until the view shows path and no target; ChaCha8 seed 0, stream 10)".into(),
            view: VIEW,
            worlds: vec![WorldRef {
                source: WorldSource::Spec(spec),
                sha256: world.sha256(),
            }],
            starts,
        }
    }

    /// A set from `n` held-out worlds of `kind` (seeds from the test range) with up
    /// to `m` starts each, drawn from the starts whose route passes a corner.
    pub fn generated(
        kind: Kind,
        size: GeneratedSize,
        params: &WorldParams,
    ) -> Result<TestSet, TestSetError> {
        let mut worlds = Vec::with_capacity(size.worlds as usize);
        for i in 0..size.worlds as u64 {
            let spec = WorldSpec::new(kind, TEST_SEED_BASE + size.first + i, params)?;
            let world = spec.generate();
            worlds.push((WorldSource::Spec(spec), world));
        }
        let mut label = kind.name().to_string();
        if params.any_angle {
            label += "-any-angle";
        }
        if params.generator == crate::spec::Generator::Code {
            label += "-code";
        }
        let description = format!(
            "{} held-out {label} worlds (seeds 2^63+{}..2^63+{}), up to {} starts each whose route passes at least one corner",
            size.worlds,
            size.first,
            size.first + size.worlds as u64,
            size.starts
        );
        TestSet::from_worlds(
            &label,
            &description,
            worlds,
            StartFilter::Corner,
            Some(size.starts as usize),
        )
    }

    /// A set from given worlds: the starts of each that pass `filter`, all of them
    /// or, with `per_world = Some(m)`, `m` drawn without replacement from a ChaCha8
    /// stream seeded with the world's index (stream 20).
    pub fn from_worlds(
        name: &str,
        description: &str,
        worlds: Vec<(WorldSource, World)>,
        filter: StartFilter,
        per_world: Option<usize>,
    ) -> Result<TestSet, TestSetError> {
        let mut refs = Vec::with_capacity(worlds.len());
        let mut starts = Vec::new();
        for (wi, (source, world)) in worlds.into_iter().enumerate() {
            let layout = Layout::from_world(&world).map_err(|e| TestSetError::Layout {
                label: match &source {
                    WorldSource::Spec(s) => s.label(),
                    WorldSource::File(f) => f.clone(),
                },
                source: e,
            })?;
            let dist = distances_to_target(&world);
            let mut pool: Vec<IVec2> = world
                .points()
                .filter(|&p| is_valid_start(&world, p, VIEW))
                .filter(|&p| {
                    let corners = layout.corners_on_route(layout.nearest_index(p));
                    match filter {
                        StartFilter::Any => true,
                        StartFilter::Corner => corners >= 1,
                        StartFilter::Area(a) => a.contains(p),
                    }
                })
                .collect();
            let mut picked = match per_world {
                None => pool,
                Some(m) => {
                    let mut rng = ChaCha8Rng::seed_from_u64(wi as u64);
                    rng.set_stream(STREAM_STARTS);
                    sample(&mut rng, &mut pool, m)
                }
            };
            picked.sort_by_key(|p| (p.y, p.x));
            starts.extend(
                picked
                    .into_iter()
                    .map(|p| make_start(wi, p, &world, &layout, &dist)),
            );
            refs.push(WorldRef {
                source,
                sha256: world.sha256(),
            });
        }
        Ok(TestSet {
            name: name.into(),
            description: description.into(),
            view: VIEW,
            worlds: refs,
            starts,
        })
    }

    /// Mean shortest distance from the starts to the target, in moves.
    pub fn mean_distance(&self) -> f64 {
        if self.starts.is_empty() {
            return 0.0;
        }
        self.starts.iter().map(|s| s.distance as f64).sum::<f64>() / self.starts.len() as f64
    }

    /// The set as pretty JSON with a trailing newline.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a test set serialises") + "\n"
    }
}

fn make_start(world: usize, p: IVec2, w: &World, layout: &Layout, dist: &[u32]) -> Start {
    Start {
        world,
        x: p.x,
        y: p.y,
        distance: dist[w.index(p)],
        corners: layout.corners_on_route(layout.nearest_index(p)) as u32,
    }
}

/// `m` items drawn without replacement (a partial Fisher-Yates shuffle), in draw order.
fn sample<T: Copy>(rng: &mut ChaCha8Rng, pool: &mut [T], m: usize) -> Vec<T> {
    let m = m.min(pool.len());
    for i in 0..m {
        let j = rng.random_range(i..pool.len());
        pool.swap(i, j);
    }
    pool[..m].to_vec()
}
