//! The generators' geometry limits that a spec is checked against: the margin
//! to the border, the gap between segments, the shortest legs, the smallest
//! maps of each generator and the most corners that fit a map. `spec.rs` checks
//! against them, `gen.rs` draws within them (and re-exports them as
//! `worldgen::gen::*`).

/// Pixels kept free between the path and the border.
pub const MARGIN: i32 = 3;
/// Smallest Chebyshev distance between two segments of a multi-corner path that are
/// not neighbours along it. It equals the view size, so one 7 x 7 view never shows
/// two such segments. It also makes every inner segment at least this long.
pub const GAP: i32 = 7;
/// Shortest leg of a one-corner path, in moves.
pub const LEG_MIN: i32 = 10;
/// Smallest width or height for `one-corner`.
pub const ONE_CORNER_MIN_SIZE: u32 = (2 * MARGIN + LEG_MIN + 1) as u32;
/// Smallest width or height for `multi-corner`.
pub const MULTI_CORNER_MIN_SIZE: u32 = (2 * MARGIN + 2 * GAP + 1) as u32;
/// Border of the code's path box, in pixels: `get_path_bbox` puts path nodes
/// `int(2 * view + 1)` = 15 pixels from the top and left edge (7-pixel view).
/// Start nodes are drawn in `[15, size - 16]`, later nodes reach `[15, size - 15]`:
/// [15, 55] on 70 x 70.
pub const CODE_BORDER: i32 = 15;
/// Smallest width or height for the code's generator: a box of 10 pixels.
pub const CODE_MIN_SIZE: u32 = (2 * CODE_BORDER + 10) as u32;

/// The largest number of corners a `multi-corner` spec may ask for on a `w` x `h`
/// map: the corners of the serpentine fallback, which always fits.
pub fn max_corners(w: u32, h: u32) -> u32 {
    let long = w.max(h) as i32;
    let columns = (long - 1 - 2 * MARGIN) / GAP + 1;
    (2 * (columns - 1)).max(0) as u32
}
