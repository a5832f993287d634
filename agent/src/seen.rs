//! [`SeenMap`]: the running state of the seen-map memory of
//! [`crate::Config::seen_map`] (see [`SeenMapConfig`]): every cell the agent
//! has had in view in the episode, the value it saw there, and the cells it
//! has stood on, at positions by dead reckoning from its own moves.

use crate::config::SeenMapConfig;
use worldgen::task::Action;

/// Side of the grid a new map starts with, in cells; it grows (doubling a side
/// at a time) when the window around the agent would leave it.
const START_SIDE: usize = 64;

/// One cell of the per-episode grid.
#[derive(Clone, Copy, Debug, Default)]
struct MapCell {
    /// Stamp of the last episode that had the cell in view (0: never).
    seen: u32,
    /// Stamp of the last episode that stood on the cell (0: never).
    visited: u32,
    /// The value seen there, valid when `seen` is the current stamp.
    value: f32,
}

/// A channel's value of a cell, given the current episode's stamp.
type ChannelValue = fn(&MapCell, u32) -> f32;

/// The seen map of one agent, reset per episode.
///
/// The grid holds every cell seen in the episode, not only the window: it
/// covers a rectangle of positions relative to the start and grows to keep the
/// window inside it, so a cell that left the window comes back unchanged when
/// the agent returns, on a world of any size. A new episode bumps the stamp
/// instead of clearing the grid (and keeps its extent, so an agent stops
/// allocating once its grid covers its episodes).
#[derive(Clone, Debug)]
pub(crate) struct SeenMap {
    config: SeenMapConfig,
    /// Half the view's side, in cells.
    view_radius: i32,
    /// Half the window's side, in cells.
    radius: i32,
    /// Position relative to the start (x right, y down), in cells.
    pos: (i32, i32),
    /// Position of the grid's first cell, relative to the start.
    origin: (i32, i32),
    /// Grid width and height, in cells.
    width: usize,
    height: usize,
    /// `height` rows of `width` cells.
    cells: Vec<MapCell>,
    /// Stamp of the current episode (never 0).
    stamp: u32,
}

impl SeenMap {
    /// An empty map for views of `view` cells per side. Call
    /// [`SeenMap::reset`] before the first episode.
    pub(crate) fn new(config: &SeenMapConfig, view: u32) -> SeenMap {
        let radius = (config.size / 2) as i32;
        let side = START_SIDE.max(config.size as usize);
        let half = (side / 2) as i32;
        SeenMap {
            config: config.clone(),
            view_radius: (view / 2) as i32,
            radius,
            pos: (0, 0),
            origin: (-half, -half),
            width: side,
            height: side,
            cells: vec![MapCell::default(); side * side],
            stamp: 0,
        }
    }

    /// Number of values [`SeenMap::write`] writes.
    pub(crate) fn len(&self) -> usize {
        self.config.len()
    }

    /// Forgets the episode: back at (0, 0), nothing seen, the start visited.
    pub(crate) fn reset(&mut self) {
        if self.stamp == u32::MAX {
            self.cells.fill(MapCell::default());
            self.stamp = 0;
        }
        self.stamp += 1;
        self.pos = (0, 0);
        self.visit();
    }

    /// The agent took `action`: it moved one cell and stands on the new one.
    pub(crate) fn step(&mut self, action: Action) {
        let d = action.delta();
        self.pos = (self.pos.0 + d.x, self.pos.1 + d.y);
        self.visit();
    }

    /// Records the view `obs` (`view * view` values, row-major, `y` down)
    /// around the current position.
    pub(crate) fn see(&mut self, obs: &[f32]) {
        let r = self.view_radius;
        let side = (2 * r + 1) as usize;
        assert_eq!(obs.len(), side * side, "a view of the config's size");
        for (row, values) in obs.chunks_exact(side).enumerate() {
            let y = self.pos.1 - r + row as i32;
            let start = self.index(self.pos.0 - r, y);
            for (cell, &v) in self.cells[start..start + side].iter_mut().zip(values) {
                cell.seen = self.stamp;
                cell.value = v;
            }
        }
    }

    /// Writes the window around the current position into `out`
    /// ([`SeenMap::len`] values): each channel that is on, `size x size`
    /// cells row-major with `y` down, in the order pixels, seen, visits.
    pub(crate) fn write(&self, out: &mut [f32]) {
        let n = (self.config.size as usize).pow(2);
        assert_eq!(out.len(), self.len());
        let mut k = 0;
        let stamp = self.stamp;
        let channels: [(bool, ChannelValue); 3] = [
            (
                self.config.pixels,
                |c, s| {
                    if c.seen == s {
                        c.value
                    } else {
                        0.0
                    }
                },
            ),
            (self.config.seen, |c, s| (c.seen == s) as u8 as f32),
            (self.config.visits, |c, s| (c.visited == s) as u8 as f32),
        ];
        let side = self.config.size as usize;
        for (on, value) in channels {
            if !on {
                continue;
            }
            let out = &mut out[k..k + n];
            for (row, o) in out.chunks_exact_mut(side).enumerate() {
                let y = self.pos.1 - self.radius + row as i32;
                let start = self.index(self.pos.0 - self.radius, y);
                for (o, c) in o.iter_mut().zip(&self.cells[start..start + side]) {
                    *o = value(c, stamp);
                }
            }
            k += n;
        }
    }

    fn visit(&mut self) {
        self.cover();
        let i = self.index(self.pos.0, self.pos.1);
        self.cells[i].visited = self.stamp;
    }

    /// Index of the cell at `(x, y)`, which must lie in the grid.
    fn index(&self, x: i32, y: i32) -> usize {
        let (cx, cy) = (x - self.origin.0, y - self.origin.1);
        assert!(cx >= 0 && (cx as usize) < self.width);
        assert!(cy >= 0 && (cy as usize) < self.height);
        cy as usize * self.width + cx as usize
    }

    /// Grows the grid until the window around the current position (which
    /// holds the view) lies inside it, doubling a side at a time towards the
    /// agent; the cells keep their positions.
    fn cover(&mut self) {
        let r = self.radius;
        let (lo_x, lo_y) = (self.pos.0 - r, self.pos.1 - r);
        let (hi_x, hi_y) = (self.pos.0 + r, self.pos.1 + r);
        loop {
            let (ox, oy) = self.origin;
            let (w, h) = (self.width as i32, self.height as i32);
            let (mut nox, mut noy, mut nw, mut nh) = (ox, oy, w, h);
            if lo_x < ox {
                nox -= w;
                nw += w;
            } else if hi_x >= ox + w {
                nw += w;
            }
            if lo_y < oy {
                noy -= h;
                nh += h;
            } else if hi_y >= oy + h {
                nh += h;
            }
            if (nox, noy, nw, nh) == (ox, oy, w, h) {
                return;
            }
            let mut cells = vec![MapCell::default(); (nw * nh) as usize];
            for row in 0..h {
                let to = ((row + oy - noy) * nw + (ox - nox)) as usize;
                let from = (row * w) as usize;
                cells[to..to + w as usize].copy_from_slice(&self.cells[from..from + w as usize]);
            }
            self.cells = cells;
            self.origin = (nox, noy);
            self.width = nw as usize;
            self.height = nh as usize;
        }
    }
}
