//! [`World`]: a grid of [`Cell`]s, its validation, and its PNG, ASCII and hash forms.

use crate::cell::Cell;
use crate::error::{LoadError, WorldError};
use glam::IVec2;
use sha2::{Digest, Sha256};

/// Smallest and largest width or height a world may have, in pixels.
pub const SIZE_RANGE: std::ops::RangeInclusive<u32> = 8..=4096;

/// A `width` x `height` grid of cells, row-major, `(0, 0)` at the top left,
/// `x` growing to the right and `y` downwards (image coordinates).
///
/// A `World` obtained from a generator or from [`World::from_png`] has passed
/// [`World::validate`]; one assembled by hand with [`World::from_cells`] may not have.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct World {
    width: u32,
    height: u32,
    /// Gray level of the path pixels in 1..=254 (see [`World::path_level`]).
    path_level: u8,
    cells: Vec<Cell>,
}

impl World {
    /// An all-background world. Sizes outside [`SIZE_RANGE`] are an error.
    pub fn blank(width: u32, height: u32) -> Result<World, WorldError> {
        if !SIZE_RANGE.contains(&width) || !SIZE_RANGE.contains(&height) {
            return Err(WorldError::BadSize {
                w: width,
                h: height,
            });
        }
        Ok(World {
            width,
            height,
            path_level: Cell::PATH_LEVEL,
            cells: vec![Cell::Background; (width * height) as usize],
        })
    }

    /// The same world with its path pixels at gray level `level` (1..=254).
    pub fn with_path_level(mut self, level: u8) -> Result<World, WorldError> {
        if level == 0 || level == 255 {
            return Err(WorldError::BadPathLevel(level));
        }
        self.path_level = level;
        Ok(self)
    }

    /// Gray level of the path pixels, in 1..=254: [`Cell::PATH_LEVEL`] (150) for
    /// generated worlds, the file's own level for a world read from a PNG, so
    /// that [`World::to_png`] gives the file's pixel values back.
    pub fn path_level(&self) -> u8 {
        self.path_level
    }

    /// The 8-bit gray level of `cell` in this world: 0, [`World::path_level`] or 255.
    pub fn level_of(&self, cell: Cell) -> u8 {
        match cell {
            Cell::Path => self.path_level,
            other => other.level(),
        }
    }

    /// The 8-bit gray level at `p` (outside the map reads as background, 0).
    pub fn level(&self, p: IVec2) -> u8 {
        self.level_of(self.get(p))
    }

    /// The largest gray level of the image, the divisor of the code's
    /// observation scale: 255 when the world has a target pixel.
    pub fn max_level(&self) -> u8 {
        self.cells
            .iter()
            .map(|&c| self.level_of(c))
            .max()
            .unwrap_or(0)
    }

    /// A world from row-major cells; the length must be `width * height`.
    /// The result is not validated.
    pub fn from_cells(width: u32, height: u32, cells: Vec<Cell>) -> Result<World, WorldError> {
        let mut w = World::blank(width, height)?;
        if cells.len() != w.cells.len() {
            return Err(WorldError::BadSize {
                w: width,
                h: height,
            });
        }
        w.cells = cells;
        Ok(w)
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// All cells, row-major.
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// True if `p` lies inside the map.
    pub fn contains(&self, p: IVec2) -> bool {
        p.x >= 0 && p.y >= 0 && (p.x as u32) < self.width && (p.y as u32) < self.height
    }

    /// The cell at `p`; outside the map reads as background.
    pub fn get(&self, p: IVec2) -> Cell {
        if self.contains(p) {
            self.cells[self.index(p)]
        } else {
            Cell::Background
        }
    }

    /// Sets the cell at `p`; points outside the map are ignored.
    pub fn set(&mut self, p: IVec2, cell: Cell) {
        if self.contains(p) {
            let i = self.index(p);
            self.cells[i] = cell;
        }
    }

    /// Row-major index of an inside point.
    pub fn index(&self, p: IVec2) -> usize {
        p.y as usize * self.width as usize + p.x as usize
    }

    /// The point of a row-major index.
    pub fn point(&self, index: usize) -> IVec2 {
        IVec2::new(
            (index % self.width as usize) as i32,
            (index / self.width as usize) as i32,
        )
    }

    /// Every point of the map, row by row.
    pub fn points(&self) -> impl Iterator<Item = IVec2> + '_ {
        (0..self.cells.len()).map(|i| self.point(i))
    }

    /// The target pixels, row by row.
    pub fn targets(&self) -> Vec<IVec2> {
        self.points()
            .filter(|&p| self.get(p) == Cell::Target)
            .collect()
    }

    /// Checks what every world must satisfy: at least one path and one target pixel,
    /// and all path and target pixels forming exactly one 4-connected component
    /// (so the target lies on the path). Levels and size are checked by the PNG
    /// loader, since a `World` cannot hold other levels.
    pub fn validate(&self) -> Result<(), WorldError> {
        if !SIZE_RANGE.contains(&self.width) || !SIZE_RANGE.contains(&self.height) {
            return Err(WorldError::BadSize {
                w: self.width,
                h: self.height,
            });
        }
        if !self.cells.contains(&Cell::Target) {
            return Err(WorldError::NoTarget);
        }
        if !self.cells.contains(&Cell::Path) {
            return Err(WorldError::NoPath);
        }
        let mut label = vec![0u32; self.cells.len()];
        let mut components = 0;
        let mut second = None;
        let mut stack = Vec::new();
        for start in 0..self.cells.len() {
            if !self.cells[start].is_on_path() || label[start] != 0 {
                continue;
            }
            components += 1;
            if components == 2 {
                second = Some(self.point(start));
            }
            label[start] = components;
            stack.push(start);
            while let Some(i) = stack.pop() {
                let p = self.point(i);
                for d in crate::geom::DIRS {
                    let q = p + d;
                    if self.contains(q) {
                        let j = self.index(q);
                        if self.cells[j].is_on_path() && label[j] == 0 {
                            label[j] = components;
                            stack.push(j);
                        }
                    }
                }
            }
        }
        if let Some(p) = second {
            return Err(WorldError::Disconnected {
                components: components as usize,
                x: p.x as u32,
                y: p.y as u32,
            });
        }
        Ok(())
    }

    /// Encodes the world as an 8-bit grayscale PNG. The bytes depend only on the
    /// cells (and the pinned version of the `image` crate), never on the machine.
    pub fn to_png(&self) -> Vec<u8> {
        use image::ImageEncoder;
        let levels: Vec<u8> = self.cells.iter().map(|&c| self.level_of(c)).collect();
        let mut out = Vec::new();
        image::codecs::png::PngEncoder::new(&mut out)
            .write_image(
                &levels,
                self.width,
                self.height,
                image::ExtendedColorType::L8,
            )
            .expect("encoding a PNG into memory cannot fail");
        out
    }

    /// Decodes and validates a PNG. `expected` is the declared size; `None` accepts
    /// any size within [`SIZE_RANGE`]. Gray, gray+alpha, RGB and RGBA images are
    /// accepted as long as every pixel is an opaque gray: 0 (background), 255
    /// (target) or one path level in 1..=254, the same for every path pixel (the
    /// code loads any such image). The world keeps that level, so
    /// [`World::to_png`] gives the same pixel values back.
    pub fn from_png(bytes: &[u8], expected: Option<(u32, u32)>) -> Result<World, WorldError> {
        use image::ImageDecoder;
        let not_png = |e: image::ImageError| WorldError::NotPng(e.to_string());
        // the header first: a size out of range is refused before any pixel is
        // decoded, so a small file claiming a huge image allocates nothing
        let decoder = image::codecs::png::PngDecoder::with_limits(
            std::io::Cursor::new(bytes),
            image::Limits::default(),
        )
        .map_err(not_png)?;
        let (w, h) = decoder.dimensions();
        if let Some((want_w, want_h)) = expected {
            if (w, h) != (want_w, want_h) {
                return Err(WorldError::WrongSize {
                    found_w: w,
                    found_h: h,
                    want_w,
                    want_h,
                });
            }
        }
        if !SIZE_RANGE.contains(&w) || !SIZE_RANGE.contains(&h) {
            return Err(WorldError::BadSize { w, h });
        }
        let img = image::DynamicImage::from_decoder(decoder).map_err(not_png)?;
        let rgba = img.to_rgba8();
        let mut cells = Vec::with_capacity((w * h) as usize);
        let mut counts = [0usize; 256];
        for (x, y, px) in rgba.enumerate_pixels() {
            let [r, g, b, a] = px.0;
            if r != g || g != b || a != 255 {
                return Err(WorldError::NotGray { x, y });
            }
            counts[r as usize] += 1;
            cells.push(Cell::from_level(r));
        }
        // the path level is the most common level in 1..=254 (ties: the lower)
        let path_level = (1..=254u8)
            .filter(|&l| counts[l as usize] > 0)
            .max_by_key(|&l| (counts[l as usize], std::cmp::Reverse(l)));
        if let Some(path_level) = path_level {
            let path_pixels: usize = counts[1..=254].iter().sum();
            let stray = rgba.enumerate_pixels().find(|(_, _, px)| {
                let l = px.0[0];
                l != 0 && l != 255 && l != path_level
            });
            if let Some((x, y, px)) = stray {
                return Err(WorldError::StrayLevel {
                    x,
                    y,
                    level: px.0[0],
                    path_level,
                    count: path_pixels - counts[path_level as usize],
                });
            }
        }
        let mut world = World::from_cells(w, h, cells)?;
        if let Some(level) = path_level {
            world = world.with_path_level(level)?;
        }
        world.validate()?;
        Ok(world)
    }

    /// Reads a PNG world file (`-`: standard input) of at most
    /// [`crate::fsutil::MAX_PNG_BYTES`] and decodes it with [`World::from_png`].
    pub fn read_png(
        path: &std::path::Path,
        expected: Option<(u32, u32)>,
    ) -> Result<World, LoadError> {
        let bytes = crate::fsutil::read_capped(path, crate::fsutil::MAX_PNG_BYTES, "a PNG world")?;
        World::from_png(&bytes, expected).map_err(|source| LoadError::World {
            path: crate::fsutil::one_line(&path.display().to_string()),
            source,
        })
    }

    /// The world as text, one line per row: `.` background, `#` path, `T` target.
    pub fn to_ascii(&self) -> String {
        let mut s = String::with_capacity(((self.width + 1) * self.height) as usize);
        for row in self.cells.chunks(self.width as usize) {
            s.extend(row.iter().map(|c| c.ascii()));
            s.push('\n');
        }
        s
    }

    /// Lowercase hex sha256 of [`World::to_png`]: the name of a world in test sets.
    pub fn sha256(&self) -> String {
        sha256_hex(&self.to_png())
    }
}

/// Lowercase hex sha256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}
