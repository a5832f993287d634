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
use std::path::Path;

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
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum WorldSource {
    /// Generated from a spec.
    Spec(WorldSpec),
    /// Read from a PNG file (path as given when the set was made).
    File(String),
}

/// One world of a test set.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WorldRef {
    /// How to obtain the world.
    pub source: WorldSource,
    /// Lowercase hex sha256 of the world's PNG bytes.
    pub sha256: String,
}

/// One start of a test set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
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
///
/// Read from JSON (serde, [`TestSet::from_json`], [`TestSet::read`]) a set is
/// checked as it is parsed ([`TestSet::check_shape`]): at least one world and
/// at most [`MAX_SET_WORLDS`], a name of 1..=[`MAX_NAME_CHARS`] characters
/// without control characters, at least one start and at most
/// [`MAX_STARTS_PER_WORLD`] per world, every start naming a world of the set,
/// an odd view of at most [`crate::task::MAX_VIEW`] pixels, every sha256 64
/// lowercase hex digits, every world spec checked by [`WorldSpec::new`]. The
/// checks that need the worlds (each world's sha256, each start inside its map,
/// obeying the start rule, with the right distance and corner count) are
/// [`TestSet::load_worlds`] and [`TestSet::check_starts`].
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(try_from = "RawTestSet")]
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

/// The fields of a [`TestSet`] as read, before [`TestSet::check_shape`].
#[derive(Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "TestSet")]
struct RawTestSet {
    /// Short name, for example `standard` (1..=200 characters, no control characters).
    name: String,
    /// What the set tests and how it was made.
    description: String,
    /// View size (odd, pixels) the start rule was applied with.
    view: u32,
    /// The worlds (1..=10000).
    worlds: Vec<WorldRef>,
    /// The starts, grouped by world, row-major within a world (1..=10000 per world).
    starts: Vec<Start>,
}

impl TryFrom<RawTestSet> for TestSet {
    type Error = TestSetError;
    fn try_from(r: RawTestSet) -> Result<TestSet, TestSetError> {
        let set = TestSet {
            name: r.name,
            description: r.description,
            view: r.view,
            worlds: r.worlds,
            starts: r.starts,
        };
        set.check_shape()?;
        Ok(set)
    }
}

/// Most characters in a test set's name.
pub const MAX_NAME_CHARS: usize = 200;
/// Most worlds in one test set (read or generated).
pub const MAX_SET_WORLDS: usize = 10_000;
/// Most starts of one world in a test set (read or generated).
pub const MAX_STARTS_PER_WORLD: usize = 10_000;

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

/// Errors of building, reading or checking a test set.
#[derive(Debug, thiserror::Error)]
pub enum TestSetError {
    /// The file could not be read, or is larger than [`crate::fsutil::MAX_TESTSET_BYTES`].
    #[error(transparent)]
    Read(#[from] crate::fsutil::ReadError),
    /// The text is not JSON of a test set (serde's message, with line and column;
    /// it holds the message of a check made while parsing).
    #[error("{path}: not a test set ({message}); make one with `worldgen testset`")]
    Json {
        /// The file, as given.
        path: String,
        /// What serde found wrong.
        message: String,
    },
    /// The set's name is empty, longer than [`MAX_NAME_CHARS`] or holds a
    /// control character (it names the set in every message and table).
    #[error("test set name '{name}' must be 1..=200 characters with no control characters")]
    BadName {
        /// The name given (its first 80 characters, control characters escaped).
        name: String,
    },
    /// The set has no world or no start.
    #[error("test set {name} has no {what}; a set needs at least one world and one start")]
    Empty {
        /// The set's name.
        name: String,
        /// `world` or `start`.
        what: &'static str,
    },
    /// The set has more worlds, or a world more starts, than the limit.
    #[error("test set {name} has {count} {what}, more than the limit of {max}")]
    TooMany {
        /// The set's name.
        name: String,
        /// What is counted, for example `worlds`.
        what: String,
        /// How many there are.
        count: usize,
        /// The limit.
        max: usize,
    },
    /// The view is even, zero or larger than [`crate::task::MAX_VIEW`].
    #[error(
        "test set {name}: view {view} must be odd and in 1..={}",
        crate::task::MAX_VIEW
    )]
    BadView {
        /// The set's name.
        name: String,
        /// The view given, in pixels.
        view: u32,
    },
    /// A world's sha256 is not 64 lowercase hex digits.
    #[error("test set {name}: world {index} has sha256 '{sha256}', not 64 lowercase hex digits")]
    BadSha {
        /// The set's name.
        name: String,
        /// Index of the world in the set.
        index: usize,
        /// The text given.
        sha256: String,
    },
    /// A start names a world the set does not have.
    #[error("test set {name}: start {index} names world {world}, but the set has {worlds} worlds")]
    StartWorld {
        /// The set's name.
        name: String,
        /// Index of the start in the set.
        index: usize,
        /// The world it names.
        world: usize,
        /// Number of worlds in the set.
        worlds: usize,
    },
    /// A start is outside its world's map.
    #[error("test set {name}: start {index} ({x}, {y}) is outside its {w}x{h} world")]
    StartOutside {
        /// The set's name.
        name: String,
        /// Index of the start in the set.
        index: usize,
        /// Column of the start.
        x: i32,
        /// Row of the start.
        y: i32,
        /// Width of the world, in pixels.
        w: u32,
        /// Height of the world, in pixels.
        h: u32,
    },
    /// A start breaks the start rule ([`crate::is_valid_start`]).
    #[error("test set {name}: start {index} ({x}, {y}) breaks the start rule: {why}")]
    StartRule {
        /// The set's name.
        name: String,
        /// Index of the start in the set.
        index: usize,
        /// Column of the start.
        x: i32,
        /// Row of the start.
        y: i32,
        /// Which part of the rule: on the target, a target pixel in view, no path in view.
        why: &'static str,
    },
    /// A start's recorded distance or corner count differs from its world's.
    #[error(
        "test set {name}: start {index} ({x}, {y}) records {field} {found}, its world gives {want}"
    )]
    StartRecord {
        /// The set's name.
        name: String,
        /// Index of the start in the set.
        index: usize,
        /// Column of the start.
        x: i32,
        /// Row of the start.
        y: i32,
        /// `distance` or `corners`.
        field: &'static str,
        /// The value in the set.
        found: u32,
        /// The value computed from the world.
        want: u32,
    },
    /// A world file of the set could not be loaded.
    #[error("test set {name}: world {index}: {source}")]
    WorldFile {
        /// The set's name.
        name: String,
        /// Index of the world in the set.
        index: usize,
        /// Why it could not be loaded.
        source: crate::error::LoadError,
    },
    /// A world does not match the sha256 the set records.
    #[error("test set {name}: world {index} ({label}) does not match its sha256; the set was made by another generator version or the file changed")]
    ShaMismatch {
        /// The set's name.
        name: String,
        /// Index of the world in the set.
        index: usize,
        /// The world's spec label or file.
        label: String,
    },
    /// A held-out range `2^63 + first ..` of `worlds` seeds would pass 2^64 - 1
    /// and wrap onto training seeds.
    #[error("held-out seeds 2^63+{first} for {worlds} worlds pass 2^64 - 1 and would wrap onto training seeds; FIRST + WORLDS must be at most 2^63 = 9223372036854775808")]
    SeedOverflow {
        /// Offset of the first seed within the held-out range.
        first: u64,
        /// Number of worlds asked for.
        worlds: u64,
    },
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
    ///
    /// Refused: no world or no start asked for, more than [`MAX_SET_WORLDS`]
    /// worlds or [`MAX_STARTS_PER_WORLD`] starts, or a seed range that would
    /// leave the held-out range ([`heldout_seeds`]).
    pub fn generated(
        kind: Kind,
        size: GeneratedSize,
        params: &WorldParams,
    ) -> Result<TestSet, TestSetError> {
        let name = kind.name().to_string();
        for (what, n, max) in [
            ("world", size.worlds as usize, MAX_SET_WORLDS),
            ("start", size.starts as usize, MAX_STARTS_PER_WORLD),
        ] {
            if n == 0 {
                return Err(TestSetError::Empty { name, what });
            }
            if n > max {
                return Err(TestSetError::TooMany {
                    name,
                    what: format!("{what}s asked for"),
                    count: n,
                    max,
                });
            }
        }
        let seeds = heldout_seeds(size.first, size.worlds as u64)?;
        let mut worlds = Vec::with_capacity(size.worlds as usize);
        for seed in seeds {
            let spec = WorldSpec::new(kind, seed, params)?;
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
        let set = TestSet {
            name: name.into(),
            description: description.into(),
            view: VIEW,
            worlds: refs,
            starts,
        };
        set.check_shape()?;
        Ok(set)
    }

    /// Reads a test set file (`-`: standard input) of at most
    /// [`crate::fsutil::MAX_TESTSET_BYTES`] and parses it with
    /// [`TestSet::from_json`]. Its worlds are not loaded; see [`TestSet::load_worlds`].
    pub fn read(path: &Path) -> Result<TestSet, TestSetError> {
        let bytes =
            crate::fsutil::read_capped(path, crate::fsutil::MAX_TESTSET_BYTES, "a test set")?;
        TestSet::from_json(&bytes, &path.display().to_string())
    }

    /// Parses a test set from JSON bytes and checks its shape
    /// ([`TestSet::check_shape`]; every world spec by [`WorldSpec::new`]).
    /// `path` names the source in errors.
    pub fn from_json(bytes: &[u8], path: &str) -> Result<TestSet, TestSetError> {
        let raw: RawTestSet = serde_json::from_slice(bytes).map_err(|e| TestSetError::Json {
            path: path.to_string(),
            message: crate::fsutil::one_line(&e.to_string()),
        })?;
        TestSet::try_from(raw)
    }

    /// The checks that need no world: at least one world and at most
    /// [`MAX_SET_WORLDS`]; at least one start and at most
    /// [`MAX_STARTS_PER_WORLD`] per world; every start naming a world of the
    /// set, at x, y >= 0 and inside the size of a world given by spec; an odd
    /// view in 1..=[`crate::task::MAX_VIEW`]; every sha256 64 lowercase hex digits.
    pub fn check_shape(&self) -> Result<(), TestSetError> {
        let name = || self.name.clone();
        if self.name.is_empty()
            || self.name.chars().count() > MAX_NAME_CHARS
            || self.name.chars().any(char::is_control)
        {
            return Err(TestSetError::BadName {
                name: crate::fsutil::one_line(&self.name.chars().take(80).collect::<String>()),
            });
        }
        if self.worlds.is_empty() {
            return Err(TestSetError::Empty {
                name: name(),
                what: "world",
            });
        }
        if self.starts.is_empty() {
            return Err(TestSetError::Empty {
                name: name(),
                what: "start",
            });
        }
        if self.worlds.len() > MAX_SET_WORLDS {
            return Err(TestSetError::TooMany {
                name: name(),
                what: "worlds".into(),
                count: self.worlds.len(),
                max: MAX_SET_WORLDS,
            });
        }
        if self.view.is_multiple_of(2) || self.view > crate::task::MAX_VIEW {
            return Err(TestSetError::BadView {
                name: name(),
                view: self.view,
            });
        }
        for (index, w) in self.worlds.iter().enumerate() {
            let hex = |c: char| c.is_ascii_digit() || ('a'..='f').contains(&c);
            if w.sha256.len() != 64 || !w.sha256.chars().all(hex) {
                return Err(TestSetError::BadSha {
                    name: name(),
                    index,
                    sha256: crate::fsutil::one_line(&w.sha256.chars().take(80).collect::<String>()),
                });
            }
        }
        let mut per_world = vec![0usize; self.worlds.len()];
        for (index, st) in self.starts.iter().enumerate() {
            let Some(count) = per_world.get_mut(st.world) else {
                return Err(TestSetError::StartWorld {
                    name: name(),
                    index,
                    world: st.world,
                    worlds: self.worlds.len(),
                });
            };
            *count += 1;
            if *count > MAX_STARTS_PER_WORLD {
                return Err(TestSetError::TooMany {
                    name: name(),
                    what: format!("starts in world {}", st.world),
                    count: *count,
                    max: MAX_STARTS_PER_WORLD,
                });
            }
            let size = match &self.worlds[st.world].source {
                WorldSource::Spec(spec) => Some(spec.size()),
                WorldSource::File(_) => None,
            };
            let most = *crate::world::SIZE_RANGE.end();
            let (w, h) = size.unwrap_or((most, most));
            if st.x < 0 || st.y < 0 || st.x as u32 >= w || st.y as u32 >= h {
                return Err(TestSetError::StartOutside {
                    name: name(),
                    index,
                    x: st.x,
                    y: st.y,
                    w,
                    h,
                });
            }
        }
        Ok(())
    }

    /// The worlds of the set, in order: generated from their specs or read from
    /// their PNG files (a path as written, else relative to `base`, the set
    /// file's folder), each checked against its sha256; then every start is
    /// checked ([`TestSet::check_starts`]).
    pub fn load_worlds(&self, base: &Path) -> Result<Vec<World>, TestSetError> {
        let mut worlds = Vec::with_capacity(self.worlds.len());
        for (index, w) in self.worlds.iter().enumerate() {
            let (world, label) = match &w.source {
                WorldSource::Spec(spec) => (spec.generate(), spec.label()),
                WorldSource::File(f) => {
                    let p = if Path::new(f).exists() {
                        Path::new(f).to_path_buf()
                    } else {
                        base.join(f)
                    };
                    let world =
                        World::read_png(&p, None).map_err(|source| TestSetError::WorldFile {
                            name: self.name.clone(),
                            index,
                            source,
                        })?;
                    (world, crate::fsutil::one_line(f))
                }
            };
            if world.sha256() != w.sha256 {
                return Err(TestSetError::ShaMismatch {
                    name: self.name.clone(),
                    index,
                    label,
                });
            }
            worlds.push(world);
        }
        self.check_starts(&worlds)?;
        Ok(worlds)
    }

    /// Checks every start against `worlds` (the set's worlds, in order): inside
    /// its map, obeying the start rule for the set's view (not on the target,
    /// no target pixel in view, at least one path pixel in view), and carrying
    /// the shortest distance and route corner count its world gives.
    pub fn check_starts(&self, worlds: &[World]) -> Result<(), TestSetError> {
        self.check_shape()?;
        if worlds.len() != self.worlds.len() {
            return Err(TestSetError::StartWorld {
                name: self.name.clone(),
                index: 0,
                world: self.worlds.len(),
                worlds: worlds.len(),
            });
        }
        // distances and layouts, made once per world that has starts
        let mut cache: Vec<Option<(Vec<u32>, Layout)>> = vec![None; worlds.len()];
        for (index, st) in self.starts.iter().enumerate() {
            let world = &worlds[st.world];
            let p = st.point();
            let (x, y) = (st.x, st.y);
            if !world.contains(p) {
                return Err(TestSetError::StartOutside {
                    name: self.name.clone(),
                    index,
                    x,
                    y,
                    w: world.width(),
                    h: world.height(),
                });
            }
            if !is_valid_start(world, p, self.view) {
                let why = if world.get(p) == crate::Cell::Target {
                    "it is on the target"
                } else if crate::path::view_holds(world, p, self.view, crate::Cell::Target) {
                    "its view holds a target pixel"
                } else {
                    "its view shows no path pixel"
                };
                return Err(TestSetError::StartRule {
                    name: self.name.clone(),
                    index,
                    x,
                    y,
                    why,
                });
            }
            if cache[st.world].is_none() {
                let layout = Layout::from_world(world).map_err(|e| TestSetError::Layout {
                    label: format!("{} of test set {}", st.world, self.name),
                    source: e,
                })?;
                cache[st.world] = Some((distances_to_target(world), layout));
            }
            let (dist, layout) = cache[st.world].as_ref().expect("filled above");
            let want_distance = dist[world.index(p)];
            let want_corners = layout.corners_on_route(layout.nearest_index(p)) as u32;
            for (field, found, want) in [
                ("distance", st.distance, want_distance),
                ("corners", st.corners, want_corners),
            ] {
                if found != want {
                    return Err(TestSetError::StartRecord {
                        name: self.name.clone(),
                        index,
                        x,
                        y,
                        field,
                        found,
                        want,
                    });
                }
            }
        }
        Ok(())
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

/// The held-out seeds `2^63 + first ..= 2^63 + first + worlds - 1` of a
/// generated set, refused when they would pass 2^64 - 1 (and wrap onto the
/// training seeds below 2^63): `first + worlds` must be at most 2^63.
pub fn heldout_seeds(
    first: u64,
    worlds: u64,
) -> Result<std::ops::RangeInclusive<u64>, TestSetError> {
    if worlds == 0 {
        return Err(TestSetError::Empty {
            name: "held-out".into(),
            what: "world",
        });
    }
    let overflow = || TestSetError::SeedOverflow { first, worlds };
    let end = first.checked_add(worlds).ok_or_else(overflow)?;
    if end > TEST_SEED_BASE {
        return Err(overflow());
    }
    Ok(TEST_SEED_BASE + first..=TEST_SEED_BASE + (end - 1))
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
