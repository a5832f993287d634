//! The three kinds of pixel a world is made of.

use serde::{Deserialize, Serialize};

/// One pixel of a world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Cell {
    /// Black (level 0): off the path.
    Background,
    /// Gray (level [`Cell::PATH_LEVEL`]): the path the agent should follow.
    Path,
    /// White (level 255): a target pixel; it always lies on the path.
    Target,
}

impl Cell {
    /// The 8-bit gray level of a path pixel.
    pub const PATH_LEVEL: u8 = 128;

    /// The 8-bit gray level this cell is stored as in a PNG.
    pub const fn level(self) -> u8 {
        match self {
            Cell::Background => 0,
            Cell::Path => Cell::PATH_LEVEL,
            Cell::Target => 255,
        }
    }

    /// The cell stored as `level`, or `None` for any other gray level.
    pub const fn from_level(level: u8) -> Option<Cell> {
        match level {
            0 => Some(Cell::Background),
            Cell::PATH_LEVEL => Some(Cell::Path),
            255 => Some(Cell::Target),
            _ => None,
        }
    }

    /// The value the agent observes: 0 for background, 0.5 for path, 1 for target
    /// (the gray level divided by 255, rounded to the three values).
    pub const fn intensity(self) -> f32 {
        match self {
            Cell::Background => 0.0,
            Cell::Path => 0.5,
            Cell::Target => 1.0,
        }
    }

    /// The character used in ASCII renderings: `.` background, `#` path, `T` target.
    pub const fn ascii(self) -> char {
        match self {
            Cell::Background => '.',
            Cell::Path => '#',
            Cell::Target => 'T',
        }
    }

    /// True for path and target cells, the cells of the path component.
    pub const fn is_on_path(self) -> bool {
        !matches!(self, Cell::Background)
    }
}
