//! Typed errors of the world side.

use thiserror::Error;

/// Why a world (generated, drawn by a user, or read from a PNG) is not a valid world.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum WorldError {
    /// The bytes are not a PNG image, or the PNG is cut short or corrupt.
    #[error("not a readable PNG image ({0}); give an 8-bit grayscale PNG")]
    NotPng(String),
    /// The image size differs from the size asked for.
    #[error("wrong size: the image is {found_w}x{found_h}, expected {want_w}x{want_h} (pass --size {found_w}x{found_h} to accept it)")]
    WrongSize {
        /// Width found, in pixels.
        found_w: u32,
        /// Height found, in pixels.
        found_h: u32,
        /// Width expected, in pixels.
        want_w: u32,
        /// Height expected, in pixels.
        want_h: u32,
    },
    /// Pixels have a gray level in 1..=254 other than the path's: a world has
    /// one path level (the most common level in 1..=254), besides 0 (background) and 255
    /// (target).
    #[error("stray gray level {level} at pixel ({x}, {y}) ({count} such pixels): the path is already level {path_level}; use one gray level (1..=254) for the path, 0 for the background and 255 for the target")]
    StrayLevel {
        /// Column of the first such pixel.
        x: u32,
        /// Row of the first such pixel.
        y: u32,
        /// Its gray level.
        level: u8,
        /// The path level: the most common level in 1..=254.
        path_level: u8,
        /// How many pixels have a level in 1..=254 other than `path_level`.
        count: usize,
    },
    /// A path level outside 1..=254 was asked for.
    #[error("path level {0} is out of range; the path must be a gray level in 1..=254 (0 is the background, 255 the target)")]
    BadPathLevel(u8),
    /// The image has colour channels that differ, or an alpha channel that is not opaque.
    #[error("pixel ({x}, {y}) is not gray (channels differ or it is transparent); save the image as 8-bit grayscale")]
    NotGray {
        /// Column of the first such pixel.
        x: u32,
        /// Row of the first such pixel.
        y: u32,
    },
    /// No pixel is white.
    #[error("no target: no pixel has level 255; draw the target in white on the path")]
    NoTarget,
    /// No pixel is gray.
    #[error("no path: no pixel has a gray level in 1..=254; draw the path in one gray level, for example 150")]
    NoPath,
    /// Path and target pixels form more than one 4-connected component.
    #[error("the path is in {components} pieces (4-connected), the piece holding ({x}, {y}) is apart from the first; join them into one path")]
    Disconnected {
        /// How many 4-connected components path and target pixels form.
        components: usize,
        /// Column of a pixel of the second component.
        x: u32,
        /// Row of a pixel of the second component.
        y: u32,
    },
    /// Width or height is zero or larger than the supported maximum.
    #[error("size {w}x{h} is out of range; width and height must be 8..=4096")]
    BadSize {
        /// Width, in pixels.
        w: u32,
        /// Height, in pixels.
        h: u32,
    },
}

/// Why a set of generation parameters was refused. Checked once by
/// [`crate::WorldSpec::new`]; generation from a checked spec cannot fail.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum SpecError {
    /// The kind name is not one of the known kinds.
    #[error("unknown kind '{0}'; use one of: static, one-corner, rotated, multi-corner")]
    UnknownKind(String),
    /// The size is too small or too large for the kind.
    #[error("size {w}x{h} is out of range for {kind}: {why}")]
    BadSize {
        /// The kind asked for.
        kind: &'static str,
        /// Width, in pixels.
        w: u32,
        /// Height, in pixels.
        h: u32,
        /// What the kind needs.
        why: String,
    },
    /// The corner range is empty, reversed, or more than the size allows.
    #[error("corners {min}..{max} cannot be met: {why}")]
    BadCorners {
        /// Fewest corners asked for.
        min: u32,
        /// Most corners asked for.
        max: u32,
        /// What is wrong and what is possible.
        why: String,
    },
    /// An option was given to a kind that does not take it.
    #[error("option {option} does not apply to kind {kind}")]
    NotApplicable {
        /// The option, as written on the command line.
        option: &'static str,
        /// The kind asked for.
        kind: &'static str,
    },
    /// A text could not be parsed (size, corner range).
    #[error("cannot read {what} '{text}': expected {expected}")]
    Parse {
        /// What was being parsed.
        what: &'static str,
        /// The text given.
        text: String,
        /// The expected form.
        expected: &'static str,
    },
}

/// Why a world file could not be loaded.
#[derive(Debug, Error)]
pub enum LoadError {
    /// The file could not be read, or is larger than the cap.
    #[error(transparent)]
    Read(#[from] crate::fsutil::ReadError),
    /// The file was read but is not a valid world.
    #[error("{path}: {source}")]
    World {
        /// The path as given (`-` for standard input).
        path: String,
        /// What is wrong with the world.
        source: WorldError,
    },
}
