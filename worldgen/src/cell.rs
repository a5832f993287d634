//! The three kinds of pixel a world is made of.

use serde::{Deserialize, Serialize};

/// One pixel of a world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Cell {
    /// Black (level 0): off the path.
    Background,
    /// Gray (one level in 1..=254 per world, [`Cell::PATH_LEVEL`] = 150 for
    /// generated worlds; see [`crate::World::path_level`]): the path the agent
    /// should follow.
    Path,
    /// White (level 255): a target pixel; it always lies on the path.
    Target,
}

impl Cell {
    /// The 8-bit gray level of a path pixel in generated worlds: 150, the level of
    /// Fig. 1 and of the code's generator (`PathWorldGenerator.PATH_COLOR`). A world
    /// read from a PNG keeps its own level ([`crate::World::path_level`]).
    pub const PATH_LEVEL: u8 = 150;

    /// The 8-bit gray level this cell has in a generated world (path at
    /// [`Cell::PATH_LEVEL`]); [`crate::World::level`] gives a world's own level.
    pub const fn level(self) -> u8 {
        match self {
            Cell::Background => 0,
            Cell::Path => Cell::PATH_LEVEL,
            Cell::Target => 255,
        }
    }

    /// The cell a PNG level stands for: 0 background, 255 target, every level in
    /// between a path level (a world holds only one of them; the PNG loader checks).
    pub const fn from_level(level: u8) -> Cell {
        match level {
            0 => Cell::Background,
            255 => Cell::Target,
            _ => Cell::Path,
        }
    }

    /// The value the agent observes under today's scale
    /// ([`crate::task::ObservationScale::Halves`]): 0 for background, 0.5 for
    /// path, 1 for target, whatever the path's gray level.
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
