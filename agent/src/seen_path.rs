//! [`SeenPath`]: the path an agent has seen in an episode and its frontier,
//! by dead reckoning from its own moves. The scripted searcher `frontier`
//! ([`crate::scripted::FrontierPolicy`]) walks by it, and the frontier-aim
//! memory of [`crate::Config::frontier_aim`] gives a network the same
//! bookkeeping as an input.

use glam::IVec2;
use std::collections::{BTreeSet, HashMap};
use worldgen::geom::{manhattan, DIRS};

/// An observation value above this is path (or target); the path's gray level
/// reads as 0.5 and the target as 1.
pub(crate) const PATH_ABOVE: f32 = 0.25;

/// The cells seen in an episode, at positions relative to the start, and the
/// *frontier*: the seen path cells with a neighbour not yet seen.
///
/// The map of seen cells is only looked up, never iterated, so its order
/// cannot reach any output; the frontier is kept in row order.
#[derive(Clone, Debug, Default)]
pub(crate) struct SeenPath {
    /// Cells seen so far: true for path (or target).
    seen: HashMap<IVec2, bool>,
    /// Seen path cells with a neighbour not yet seen, as `(y, x)`: row order.
    frontier: BTreeSet<(i32, i32)>,
}

impl SeenPath {
    /// Forgets the episode.
    pub(crate) fn clear(&mut self) {
        self.seen.clear();
        self.frontier.clear();
    }

    /// Records the `view` x `view` observation `obs` taken at `pos` (row by
    /// row, `y` down).
    pub(crate) fn look(&mut self, obs: &[f32], view: usize, pos: IVec2) {
        let r = (view / 2) as i32;
        let mut fresh = Vec::new();
        for (i, &v) in obs.iter().enumerate() {
            let (row, col) = ((i / view) as i32, (i % view) as i32);
            let cell = pos + IVec2::new(col - r, row - r);
            if self.seen.insert(cell, v > PATH_ABOVE).is_none() {
                fresh.push(cell);
            }
        }
        // only the new cells and their neighbours can change frontier status
        for c in fresh {
            for q in std::iter::once(c).chain(DIRS.iter().map(|&d| c + d)) {
                let open = self.is_path(q) && DIRS.iter().any(|&d| !self.is_seen(q + d));
                if open {
                    self.frontier.insert((q.y, q.x));
                } else {
                    self.frontier.remove(&(q.y, q.x));
                }
            }
        }
    }

    /// Whether `c` has been seen and is path (or target).
    pub(crate) fn is_path(&self, c: IVec2) -> bool {
        self.seen.get(&c).copied().unwrap_or(false)
    }

    /// Whether `c` has been seen.
    pub(crate) fn is_seen(&self, c: IVec2) -> bool {
        self.seen.contains_key(&c)
    }

    /// The frontier cells as `(y, x)`, in row order.
    pub(crate) fn frontier(&self) -> &BTreeSet<(i32, i32)> {
        &self.frontier
    }

    /// Whether `c` is a frontier cell.
    pub(crate) fn is_frontier(&self, c: IVec2) -> bool {
        self.frontier.contains(&(c.y, c.x))
    }

    /// The frontier cell nearest `pos` (Manhattan distance), the first in row
    /// order on ties; `None` without a frontier.
    pub(crate) fn nearest(&self, pos: IVec2) -> Option<IVec2> {
        self.frontier
            .iter()
            .map(|&(y, x)| IVec2::new(x, y))
            .min_by_key(|&c| manhattan(c, pos))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3 x 3 view with path (0.5) where `rows` has `#`.
    fn obs(rows: [&str; 3]) -> Vec<f32> {
        rows.iter()
            .flat_map(|r| r.chars().map(|c| if c == '#' { 0.5 } else { 0.0 }))
            .collect()
    }

    #[test]
    fn the_frontier_is_the_seen_path_cells_next_to_unseen_ones() {
        let mut s = SeenPath::default();
        // a horizontal path through the middle row
        s.look(&obs(["...", "###", "..."]), 3, IVec2::ZERO);
        let f: Vec<_> = s.frontier().iter().copied().collect();
        // the middle one has all four neighbours seen
        assert_eq!(f, vec![(0, -1), (0, 1)]);
        assert!(s.is_path(IVec2::new(1, 0)) && !s.is_path(IVec2::new(0, 1)));
        assert!(!s.is_seen(IVec2::new(2, 0)));
        // a step right: (1, 0) gets its right neighbour seen
        s.look(&obs(["...", "###", "..."]), 3, IVec2::new(1, 0));
        let f: Vec<_> = s.frontier().iter().copied().collect();
        assert_eq!(f, vec![(0, -1), (0, 2)]);
        assert!(s.is_frontier(IVec2::new(2, 0)));
        s.clear();
        assert!(s.frontier().is_empty() && !s.is_seen(IVec2::ZERO));
    }

    #[test]
    fn the_nearest_frontier_cell_breaks_ties_by_row_order() {
        let mut s = SeenPath::default();
        s.look(&obs(["...", "###", "..."]), 3, IVec2::ZERO);
        // both ends are one away from the middle: the first in row order, the
        // left one (same row, smaller x)
        assert_eq!(s.nearest(IVec2::ZERO), Some(IVec2::new(-1, 0)));
        assert_eq!(s.nearest(IVec2::new(5, 0)), Some(IVec2::new(1, 0)));
        assert_eq!(SeenPath::default().nearest(IVec2::ZERO), None);
    }
}
