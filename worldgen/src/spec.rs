//! [`WorldSpec`]: a checked description of one world. Checking happens once, in
//! [`WorldSpec::new`]; [`WorldSpec::generate`] then cannot fail.

use crate::error::SpecError;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The kinds of world.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    /// The canonical L-shaped world of Fig. 1, the same for every seed.
    Static,
    /// A seeded random L: corner position, leg lengths, orientation, target position.
    OneCorner,
    /// The static world turned by a seeded quarter turn, optionally mirrored
    /// (8 distinct worlds), or by any angle with `any_angle`.
    Rotated,
    /// One non-self-intersecting path of axis-aligned segments with a seeded
    /// number of corners.
    MultiCorner,
}

impl Kind {
    /// Every kind, in documentation order.
    pub const ALL: [Kind; 4] = [
        Kind::Static,
        Kind::OneCorner,
        Kind::Rotated,
        Kind::MultiCorner,
    ];

    /// The name used on the command line and in JSON.
    pub const fn name(self) -> &'static str {
        match self {
            Kind::Static => "static",
            Kind::OneCorner => "one-corner",
            Kind::Rotated => "rotated",
            Kind::MultiCorner => "multi-corner",
        }
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Kind {
    type Err = SpecError;
    fn from_str(s: &str) -> Result<Kind, SpecError> {
        Kind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| SpecError::UnknownKind(s.to_string()))
    }
}

/// An inclusive range of corner counts, written `MIN..MAX` (both included) or `N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CornerRange {
    /// Fewest corners.
    pub min: u32,
    /// Most corners (included).
    pub max: u32,
}

impl Default for CornerRange {
    fn default() -> Self {
        CornerRange { min: 2, max: 6 }
    }
}

impl fmt::Display for CornerRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}..{}", self.min, self.max)
    }
}

impl FromStr for CornerRange {
    type Err = SpecError;
    fn from_str(s: &str) -> Result<CornerRange, SpecError> {
        let bad = || SpecError::Parse {
            what: "corner range",
            text: s.to_string(),
            expected: "MIN..MAX or N, for example 2..6",
        };
        let (a, b) = match s.split_once("..") {
            Some((a, b)) => (a, b.strip_prefix('=').unwrap_or(b)),
            None => (s, s),
        };
        let min = a.trim().parse().map_err(|_| bad())?;
        let max = b.trim().parse().map_err(|_| bad())?;
        Ok(CornerRange { min, max })
    }
}

/// Parses a size written `WxH` or `N` (square).
pub fn parse_size(s: &str) -> Result<(u32, u32), SpecError> {
    let bad = || SpecError::Parse {
        what: "size",
        text: s.to_string(),
        expected: "WxH or N, for example 70x70",
    };
    let (a, b) = s.split_once(['x', 'X']).unwrap_or((s, s));
    Ok((
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    ))
}

/// The shape of a world's target.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum TargetShape {
    /// The code's target (`PathWorldGenerator.render_target`: a filled circle of
    /// radius 1): a plus of 5 pixels centred on a path pixel, 2 of its arms on
    /// the path and 2 beside it. The default; Fig. 1's target.
    #[default]
    Plus,
    /// 3 consecutive path pixels (a reading of the text's "target pixels").
    Line,
}

impl TargetShape {
    /// Every shape, in documentation order.
    pub const ALL: [TargetShape; 2] = [TargetShape::Plus, TargetShape::Line];

    /// The name used on the command line and in JSON.
    pub const fn name(self) -> &'static str {
        match self {
            TargetShape::Plus => "plus",
            TargetShape::Line => "line",
        }
    }

    /// Number of target pixels (5 or 3).
    pub const fn pixels(self) -> usize {
        match self {
            TargetShape::Plus => 5,
            TargetShape::Line => 3,
        }
    }

    fn is_default(&self) -> bool {
        *self == TargetShape::Plus
    }
}

impl fmt::Display for TargetShape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for TargetShape {
    type Err = SpecError;
    fn from_str(s: &str) -> Result<TargetShape, SpecError> {
        TargetShape::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| SpecError::Parse {
                what: "target shape",
                text: s.to_string(),
                expected: "plus or line",
            })
    }
}

/// Which generator draws a `multi-corner` path.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum Generator {
    /// This project's walk: a seeded number of corners (`corners`), segments
    /// that are not neighbours at least 7 pixels apart. The default.
    #[default]
    Ours,
    /// The authors' generator (`sft/sim/PathGenerator.py` and
    /// `PathWorldGenerator.py`, commit 50135a6), for the report's IV-D: 3..5
    /// segments, path nodes inside [15, 55]^2 on 70 x 70, the target a plus on
    /// a node (see [`crate::gen`] for the draws and the one deviation).
    Code,
}

impl Generator {
    /// Every generator, in documentation order.
    pub const ALL: [Generator; 2] = [Generator::Ours, Generator::Code];

    /// The name used on the command line and in JSON.
    pub const fn name(self) -> &'static str {
        match self {
            Generator::Ours => "ours",
            Generator::Code => "code",
        }
    }

    fn is_default(&self) -> bool {
        *self == Generator::Ours
    }
}

impl fmt::Display for Generator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Generator {
    type Err = SpecError;
    fn from_str(s: &str) -> Result<Generator, SpecError> {
        Generator::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| SpecError::Parse {
                what: "generator",
                text: s.to_string(),
                expected: "ours or code",
            })
    }
}

/// Most corners a `multi-corner` spec may name as `corners.max` (1168, the
/// serpentine's corners on the largest map, 4096 x 4096). `corners.min` must
/// also fit the map ([`crate::gen::max_corners`]); a `corners.max` above what
/// fits the map is clamped to it when generating.
pub const MAX_CORNERS: u32 = 1168;

/// Size of the static world and its rotations, in pixels.
pub const STATIC_SIZE: u32 = 70;

/// The parameters of a world before checking. Every field has a default.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WorldParams {
    /// Width and height in pixels (default 70 x 70).
    pub size: (u32, u32),
    /// Corner counts for `multi-corner` (default 2..6); `None` keeps the default.
    pub corners: Option<CornerRange>,
    /// For `rotated`: turn by a seeded angle in [0, 360) degrees instead of a quarter turn.
    pub any_angle: bool,
    /// Shape of the target, every kind (default [`TargetShape::Plus`], the code's).
    pub target: TargetShape,
    /// For `multi-corner`: which generator draws the path (default
    /// [`Generator::Ours`]; [`Generator::Code`] takes no `corners`).
    pub generator: Generator,
}

impl Default for WorldParams {
    fn default() -> Self {
        WorldParams {
            size: (STATIC_SIZE, STATIC_SIZE),
            corners: None,
            any_angle: false,
            target: TargetShape::Plus,
            generator: Generator::Ours,
        }
    }
}

/// A checked description of one world: generation from it cannot fail, and is a
/// pure function of its fields. Read from JSON, it is checked by
/// [`WorldSpec::new`] like any other (a spec that could not be made is refused
/// with the same error).
///
/// Limits: width and height in [`crate::SIZE_RANGE`] (8..=4096 pixels; at
/// least [`crate::gen::ONE_CORNER_MIN_SIZE`] for `one-corner`,
/// [`crate::gen::MULTI_CORNER_MIN_SIZE`] for `multi-corner`,
/// [`crate::gen::CODE_MIN_SIZE`] for the code's generator, exactly
/// [`STATIC_SIZE`] for `static` and `rotated`); `corners.max` at most
/// [`MAX_CORNERS`], `corners.min` in 1..=[`crate::gen::max_corners`] of the size.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(try_from = "RawSpec")]
pub struct WorldSpec {
    kind: Kind,
    seed: u64,
    width: u32,
    height: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    corners: Option<CornerRange>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    any_angle: bool,
    #[serde(default, skip_serializing_if = "TargetShape::is_default")]
    target: TargetShape,
    #[serde(default, skip_serializing_if = "Generator::is_default")]
    generator: Generator,
}

/// The fields of a [`WorldSpec`] as read, before [`WorldSpec::new`] checks them.
#[derive(Deserialize, schemars::JsonSchema)]
#[schemars(rename = "WorldSpec")]
struct RawSpec {
    /// Kind of world.
    kind: Kind,
    /// Seed of the world's ChaCha8 stream (ignored by `static`).
    seed: u64,
    /// Width in pixels (8..=4096; exactly 70 for `static` and `rotated`).
    width: u32,
    /// Height in pixels (8..=4096; exactly 70 for `static` and `rotated`).
    height: u32,
    /// Corner counts of a `multi-corner` world, `{"min": MIN, "max": MAX}` (default 2..6).
    #[serde(default)]
    corners: Option<CornerRange>,
    /// `rotated` by any angle instead of quarter turns and mirrors (default false).
    #[serde(default)]
    any_angle: bool,
    /// Shape of the target (default `plus`).
    #[serde(default)]
    target: TargetShape,
    /// Generator of a `multi-corner` path (default `ours`).
    #[serde(default)]
    generator: Generator,
}

impl TryFrom<RawSpec> for WorldSpec {
    type Error = SpecError;
    fn try_from(r: RawSpec) -> Result<WorldSpec, SpecError> {
        let params = WorldParams {
            size: (r.width, r.height),
            corners: r.corners,
            any_angle: r.any_angle,
            target: r.target,
            generator: r.generator,
        };
        WorldSpec::new(r.kind, r.seed, &params)
    }
}

impl WorldSpec {
    /// Checks `params` for `kind` and returns the spec, or says what cannot be met.
    pub fn new(kind: Kind, seed: u64, params: &WorldParams) -> Result<WorldSpec, SpecError> {
        let (w, h) = params.size;
        let bad_size = |why: String| SpecError::BadSize {
            kind: kind.name(),
            w,
            h,
            why,
        };
        if params.corners.is_some() && kind != Kind::MultiCorner {
            return Err(SpecError::NotApplicable {
                option: "--corners",
                kind: kind.name(),
            });
        }
        if params.generator != Generator::Ours && kind != Kind::MultiCorner {
            return Err(SpecError::NotApplicable {
                option: "--generator",
                kind: kind.name(),
            });
        }
        if params.generator == Generator::Code && params.corners.is_some() {
            return Err(SpecError::NotApplicable {
                option: "--corners",
                kind: "multi-corner --generator code (it draws 3..5 segments as the code does)",
            });
        }
        if params.any_angle && kind != Kind::Rotated {
            return Err(SpecError::NotApplicable {
                option: "--any-angle",
                kind: kind.name(),
            });
        }
        match kind {
            Kind::Static | Kind::Rotated => {
                if (w, h) != (STATIC_SIZE, STATIC_SIZE) {
                    return Err(bad_size(format!(
                        "the static world of Fig. 1 and its rotations are {STATIC_SIZE}x{STATIC_SIZE}; leave out --size"
                    )));
                }
            }
            Kind::OneCorner => {
                let min = crate::limits::ONE_CORNER_MIN_SIZE;
                if w < min || h < min || w > 4096 || h > 4096 {
                    return Err(bad_size(format!("width and height must be {min}..=4096")));
                }
            }
            Kind::MultiCorner if params.generator == Generator::Code => {
                let min = crate::limits::CODE_MIN_SIZE;
                if w < min || h < min || w > 4096 || h > 4096 {
                    return Err(bad_size(format!(
                        "width and height must be {min}..=4096 for the code's generator (nodes {} pixels from the border)",
                        crate::limits::CODE_BORDER
                    )));
                }
            }
            Kind::MultiCorner => {
                let min = crate::limits::MULTI_CORNER_MIN_SIZE;
                if w < min || h < min || w > 4096 || h > 4096 {
                    return Err(bad_size(format!("width and height must be {min}..=4096")));
                }
                let c = params.corners.unwrap_or_default();
                let most = crate::limits::max_corners(w, h);
                if c.min > c.max {
                    return Err(SpecError::BadCorners {
                        min: c.min,
                        max: c.max,
                        why: "MIN is larger than MAX".into(),
                    });
                }
                if c.min < 1 {
                    return Err(SpecError::BadCorners {
                        min: c.min,
                        max: c.max,
                        why: "a multi-corner path needs at least 1 corner".into(),
                    });
                }
                if c.max > MAX_CORNERS {
                    return Err(SpecError::BadCorners {
                        min: c.min,
                        max: c.max,
                        why: format!("MAX must be at most {MAX_CORNERS}, the most corners that fit on the largest map (4096x4096)"),
                    });
                }
                if c.min > most {
                    return Err(SpecError::BadCorners {
                        min: c.min,
                        max: c.max,
                        why: format!(
                            "at most {most} corners fit in {w}x{h} with the {}-pixel gap between non-adjacent segments",
                            crate::limits::GAP
                        ),
                    });
                }
            }
        }
        Ok(WorldSpec {
            kind,
            seed,
            width: w,
            height: h,
            corners: (kind == Kind::MultiCorner && params.generator == Generator::Ours)
                .then(|| params.corners.unwrap_or_default()),
            any_angle: params.any_angle,
            target: params.target,
            generator: params.generator,
        })
    }

    /// The spec of the static world (Fig. 1).
    pub fn static_world() -> WorldSpec {
        WorldSpec::static_with(TargetShape::Plus)
    }

    /// Fig. 1's world with its target drawn as `target` (`Plus` is Fig. 1
    /// itself, [`WorldSpec::static_world`]).
    pub fn static_with(target: TargetShape) -> WorldSpec {
        let params = WorldParams {
            target,
            ..WorldParams::default()
        };
        WorldSpec::new(Kind::Static, 0, &params).expect("the static world takes either target")
    }

    /// The kind.
    pub fn kind(&self) -> Kind {
        self.kind
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Width and height in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The corner range of a `multi-corner` spec. Values above what fits are
    /// clamped when generating.
    pub fn corners(&self) -> Option<CornerRange> {
        self.corners
    }

    /// True for `rotated` by any angle.
    pub fn any_angle(&self) -> bool {
        self.any_angle
    }

    /// The shape of the target.
    pub fn target(&self) -> TargetShape {
        self.target
    }

    /// The generator of a `multi-corner` path.
    pub fn generator(&self) -> Generator {
        self.generator
    }

    /// The parameters it was checked from: with
    /// [`WorldSpec::new`] they make another seed of the same world family.
    pub fn params(&self) -> WorldParams {
        WorldParams {
            size: self.size(),
            corners: self.corners,
            any_angle: self.any_angle,
            target: self.target,
            generator: self.generator,
        }
    }

    /// A short human name, for example `multi-corner/seed=7/70x70/corners=2..6`.
    pub fn label(&self) -> String {
        let mut s = format!(
            "{}/seed={}/{}x{}",
            self.kind, self.seed, self.width, self.height
        );
        if let Some(c) = self.corners {
            s += &format!("/corners={c}");
        }
        if self.any_angle {
            s += "/any-angle";
        }
        if self.generator != Generator::Ours {
            s += &format!("/generator={}", self.generator);
        }
        if self.target != TargetShape::Plus {
            s += &format!("/target={}", self.target);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(kind: Kind, params: WorldParams) {
        let spec = WorldSpec::new(kind, 7, &params).unwrap();
        assert_eq!(spec.params(), params, "{kind:?}");
        let other = WorldSpec::new(kind, 8, &spec.params()).unwrap();
        assert_eq!(other.label().replace("seed=8", "seed=7"), spec.label());
    }

    #[test]
    fn a_spec_gives_back_the_params_it_was_checked_from() {
        check(Kind::Static, WorldParams::default());
        check(
            Kind::Rotated,
            WorldParams {
                any_angle: true,
                target: TargetShape::Line,
                ..WorldParams::default()
            },
        );
        check(
            Kind::OneCorner,
            WorldParams {
                size: (40, 50),
                ..WorldParams::default()
            },
        );
        check(
            Kind::MultiCorner,
            WorldParams {
                size: (60, 64),
                corners: Some(CornerRange { min: 3, max: 4 }),
                target: TargetShape::Line,
                ..WorldParams::default()
            },
        );
        check(
            Kind::MultiCorner,
            WorldParams {
                generator: Generator::Code,
                ..WorldParams::default()
            },
        );
    }
}
