//! Reading the structure of a world: the path as an ordered chain with its corners,
//! routes along it, shortest distances, and the start rule.

use crate::cell::Cell;
use crate::geom::{chebyshev, DIRS};
use crate::world::World;
use glam::IVec2;
use thiserror::Error;

/// Half-width, in cells, of the window used to find corners (see [`Layout`]).
pub const CORNER_WINDOW: usize = 4;

/// Why a world's path cannot be read as one simple line.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum LayoutError {
    /// A path cell has three or more path neighbours.
    #[error(
        "the path branches at ({x}, {y}); corner and route test sets need a path without branches"
    )]
    Branch {
        /// Column of the branching cell.
        x: i32,
        /// Row of the branching cell.
        y: i32,
    },
    /// The path closes on itself, so it has no ends.
    #[error(
        "the path is a loop with no ends; corner and route test sets need a path with two ends"
    )]
    Loop,
}

/// The path of a valid world read as a chain of cells from one end to the other.
///
/// A *target blob* (a 4-connected group of target pixels, such as the code's
/// 5-pixel plus or a 3 x 3 square) counts as one node of the path: the path may
/// run into it from one side (the blob ends the path) or from two (the path goes
/// on beyond it, as in Fig. 1), and pixels of the blob beside the path are not a
/// branch. In `chain` the blob is crossed by a shortest 4-connected route through
/// it between the path pixels on its two sides (or, when the blob ends the path,
/// from the pixel next to the path to one of the blob's farthest pixels): of a
/// few such routes, the one that gives the chain the fewest corners, then the
/// fewest changes of direction. Its other pixels are left out.
///
/// *Corners* are where the path turns: chain index `i` turns when the directions
/// `chain[i] - chain[i-k]` and `chain[i+k] - chain[i]` (`k` = [`CORNER_WINDOW`])
/// differ by more than 50 degrees; turning indices less than `k` + 1 apart form one
/// corner, placed at its sharpest index. On axis-aligned paths this finds exactly the right-angle
/// turns; on the staircases of a rasterised slanted line it finds none (the
/// direction over 4 cells of a digital line varies by at most 37 degrees).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Path cells (and the target cells the path crosses) in order from one end
    /// to the other; the end with the smaller row-major index comes first.
    pub chain: Vec<IVec2>,
    /// Indices into `chain` of the corners, ascending.
    pub corners: Vec<usize>,
    /// Indices into `chain` of the target cells, ascending.
    pub targets: Vec<usize>,
}

/// A node of the path graph: a path pixel, or a whole target blob.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Node {
    /// A path pixel, by row-major index.
    Pixel(usize),
    /// A target blob, by its smallest row-major index.
    Blob(usize),
}

impl Layout {
    /// Reads the chain of a valid world. Fails on branching or looping paths.
    pub fn from_world(world: &World) -> Result<Layout, LayoutError> {
        let n = world.cells().len();
        // blob[i]: smallest row-major index of the target blob holding cell i
        let mut blob = vec![usize::MAX; n];
        let mut stack = Vec::new();
        for i in 0..n {
            if world.cells()[i] != Cell::Target || blob[i] != usize::MAX {
                continue;
            }
            blob[i] = i;
            stack.push(i);
            while let Some(j) = stack.pop() {
                let p = world.point(j);
                for d in DIRS {
                    let q = p + d;
                    if world.get(q) == Cell::Target && blob[world.index(q)] == usize::MAX {
                        blob[world.index(q)] = i;
                        stack.push(world.index(q));
                    }
                }
            }
        }
        let node_of = |p: IVec2| -> Option<Node> {
            match world.get(p) {
                Cell::Background => None,
                Cell::Path => Some(Node::Pixel(world.index(p))),
                Cell::Target => Some(Node::Blob(blob[world.index(p)])),
            }
        };
        // the blob cells of every blob, row-major
        let mut blob_cells: std::collections::BTreeMap<usize, Vec<IVec2>> = Default::default();
        for (i, &b) in blob.iter().enumerate() {
            if b != usize::MAX {
                blob_cells.entry(b).or_default().push(world.point(i));
            }
        }
        // neighbours of a node, sorted and without repeats
        let neighbours = |node: Node| -> Vec<Node> {
            let cells: Vec<IVec2> = match node {
                Node::Pixel(i) => vec![world.point(i)],
                Node::Blob(b) => blob_cells[&b].clone(),
            };
            let mut out: Vec<Node> = cells
                .iter()
                .flat_map(|&p| DIRS.iter().map(move |&d| p + d))
                .filter_map(node_of)
                .filter(|&m| m != node)
                .collect();
            out.sort();
            out.dedup();
            out
        };
        let mut ends = Vec::new();
        let mut count = 0;
        for (i, (&cell, &b)) in world.cells().iter().zip(&blob).enumerate() {
            let node = match cell {
                Cell::Background => continue,
                Cell::Path => Node::Pixel(i),
                Cell::Target if b == i => Node::Blob(i),
                Cell::Target => continue,
            };
            count += 1;
            let k = neighbours(node).len();
            if k >= 3 {
                let p = world.point(i);
                return Err(LayoutError::Branch { x: p.x, y: p.y });
            }
            if k <= 1 {
                ends.push(node);
            }
        }
        let Some(&first) = ends.first() else {
            return Err(LayoutError::Loop);
        };
        // walk the node chain
        let mut nodes = Vec::with_capacity(count);
        let mut prev: Option<Node> = None;
        let mut cur = first;
        loop {
            nodes.push(cur);
            let next = neighbours(cur).into_iter().find(|&m| Some(m) != prev);
            match next {
                Some(m) if nodes.len() <= count => {
                    prev = Some(cur);
                    cur = m;
                }
                _ => break,
            }
        }
        // expand nodes to cells: a blob is crossed by one of a few shortest
        // routes (from each pixel next to the path before it, trying moves in
        // two orders); each blob takes the route that gives the chain the fewest
        // corners (first on ties), so a plus on a slanted line does not read as
        // a turn
        let touches = |c: IVec2, other: Option<&Node>| match other {
            Some(&Node::Pixel(i)) => crate::geom::manhattan(c, world.point(i)) == 1,
            _ => false,
        };
        let mut pieces: Vec<Vec<Vec<IVec2>>> = Vec::with_capacity(nodes.len());
        for (k, &node) in nodes.iter().enumerate() {
            match node {
                Node::Pixel(i) => pieces.push(vec![vec![world.point(i)]]),
                Node::Blob(b) => {
                    let cells = &blob_cells[&b];
                    let before = k.checked_sub(1).and_then(|j| nodes.get(j));
                    let after = nodes.get(k + 1);
                    let mut entries: Vec<IVec2> = cells
                        .iter()
                        .copied()
                        .filter(|&c| touches(c, before))
                        .collect();
                    if entries.is_empty() {
                        entries = cells
                            .iter()
                            .copied()
                            .filter(|&c| touches(c, after))
                            .collect();
                    }
                    if entries.is_empty() {
                        entries.push(cells[0]);
                    }
                    let mut reversed = DIRS;
                    reversed.reverse();
                    let mut routes: Vec<Vec<IVec2>> = Vec::new();
                    let through = before.is_some() && after.is_some();
                    for &from in &entries {
                        if through {
                            for order in [DIRS, reversed] {
                                routes.push(blob_route(world, from, order, |c| touches(c, after)));
                            }
                        } else {
                            // the blob ends the path: run on to its farthest pixels
                            let far = blob_route(world, from, DIRS, |_| false).len();
                            for &goal in cells {
                                for order in [DIRS, reversed] {
                                    let mut r = blob_route(world, from, order, |c| c == goal);
                                    if r.len() == far {
                                        if before.is_none() {
                                            r.reverse();
                                        }
                                        routes.push(r);
                                    }
                                }
                            }
                        }
                    }
                    if through {
                        let shortest = routes.iter().map(Vec::len).min().unwrap_or(1);
                        routes.retain(|r| r.len() == shortest);
                    }
                    if routes.is_empty() {
                        routes.push(vec![entries[0]]);
                    }
                    let mut unique: Vec<Vec<IVec2>> = Vec::new();
                    for r in routes {
                        if !unique.contains(&r) {
                            unique.push(r);
                        }
                    }
                    let routes = unique;
                    pieces.push(routes);
                }
            }
        }
        let mut choice = vec![0usize; pieces.len()];
        let flatten = |choice: &[usize]| -> Vec<IVec2> {
            pieces
                .iter()
                .zip(choice)
                .flat_map(|(p, &c)| p[c].iter().copied())
                .collect()
        };
        for k in 0..pieces.len() {
            if pieces[k].len() < 2 {
                continue;
            }
            let mut best = ((usize::MAX, usize::MAX), 0);
            for c in 0..pieces[k].len() {
                choice[k] = c;
                let chain = flatten(&choice);
                let key = (find_corners(&chain).len(), direction_changes(&chain));
                if key < best.0 {
                    best = (key, c);
                }
            }
            choice[k] = best.1;
        }
        let chain = flatten(&choice);
        let corners = find_corners(&chain);
        let targets = (0..chain.len())
            .filter(|&i| world.get(chain[i]) == Cell::Target)
            .collect();
        Ok(Layout {
            chain,
            corners,
            targets,
        })
    }

    /// The chain index nearest to `p` (Manhattan distance; ties go to the lower index).
    pub fn nearest_index(&self, p: IVec2) -> usize {
        let mut best = (u32::MAX, 0);
        for (i, &c) in self.chain.iter().enumerate() {
            let d = crate::geom::manhattan(p, c);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// How many corners the route along the path passes from chain index `from` to
    /// the nearest target cell: the corners strictly between the two indices.
    pub fn corners_on_route(&self, from: usize) -> usize {
        let Some(t) = self
            .targets
            .iter()
            .copied()
            .min_by_key(|&t| t.abs_diff(from))
        else {
            return 0;
        };
        let (lo, hi) = if from < t { (from, t) } else { (t, from) };
        self.corners.iter().filter(|&&c| c > lo && c < hi).count()
    }
}

/// How often consecutive moves along `chain` differ.
fn direction_changes(chain: &[IVec2]) -> usize {
    chain
        .windows(3)
        .filter(|w| w[1] - w[0] != w[2] - w[1])
        .count()
}

/// A shortest 4-connected route over target cells from `from` to the first
/// target cell (in breadth-first order, moves tried in `order`) that satisfies
/// `goal`, both ends included; when none does, the route to the last cell the
/// search reached (one of the farthest from `from`).
fn blob_route(
    world: &World,
    from: IVec2,
    order: [IVec2; 4],
    goal: impl Fn(IVec2) -> bool,
) -> Vec<IVec2> {
    let mut came: std::collections::BTreeMap<(i32, i32), IVec2> = Default::default();
    let mut queue = std::collections::VecDeque::from([from]);
    came.insert((from.x, from.y), from);
    let mut last = from;
    while let Some(p) = queue.pop_front() {
        last = p;
        if goal(p) {
            let mut route = vec![p];
            let mut c = p;
            while c != from {
                c = came[&(c.x, c.y)];
                route.push(c);
            }
            route.reverse();
            return route;
        }
        for d in order {
            let q = p + d;
            if world.get(q) == Cell::Target && !came.contains_key(&(q.x, q.y)) {
                came.insert((q.x, q.y), p);
                queue.push_back(q);
            }
        }
    }
    // no target cell satisfies `goal`: the route to the last cell reached, one
    // of the farthest from `from`
    let mut route = vec![last];
    let mut c = last;
    while c != from {
        c = came[&(c.x, c.y)];
        route.push(c);
    }
    route.reverse();
    route
}

fn find_corners(chain: &[IVec2]) -> Vec<usize> {
    let k = CORNER_WINDOW;
    if chain.len() < 2 * k + 1 {
        return Vec::new();
    }
    // turning score: 1000 * (1 - cos^2) for obtuse-enough turns, 0 otherwise
    let mut score = vec![0i64; chain.len()];
    for i in k..chain.len() - k {
        let d1 = chain[i] - chain[i - k];
        let d2 = chain[i + k] - chain[i];
        let dot = (d1.x * d2.x + d1.y * d2.y) as i64;
        let n = (d1.length_squared() as i64) * (d2.length_squared() as i64);
        // angle > 50 degrees  <=>  dot <= 0  or  dot^2 < cos^2(50) * n  (cos^2(50) ~= 0.4132)
        if dot <= 0 || dot * dot * 10_000 < 4_132 * n {
            score[i] = 1 + (n * 10_000 - dot * dot.abs() * 10_000) / n.max(1);
        }
    }
    // group turning indices that lie within `k` of each other into one corner
    let mut corners = Vec::new();
    let mut group: Option<(usize, usize)> = None; // (sharpest index, last index)
    for i in 0..score.len() {
        if score[i] == 0 {
            continue;
        }
        group = match group {
            Some((best, last)) if i - last <= k => {
                Some((if score[i] > score[best] { i } else { best }, i))
            }
            Some((best, _)) => {
                corners.push(best);
                Some((i, i))
            }
            None => Some((i, i)),
        };
    }
    corners.extend(group.map(|(best, _)| best));
    corners
}

/// Shortest number of moves from every cell to the nearest target cell, by
/// breadth-first search over the agent's moves: one pixel up, down, left or right,
/// onto any cell of the map (background included; leaving the map is not a move
/// but the end of an episode). Row-major, one entry per cell.
pub fn distances_to_target(world: &World) -> Vec<u32> {
    let mut dist = vec![u32::MAX; world.cells().len()];
    let mut queue = std::collections::VecDeque::new();
    for t in world.targets() {
        let i = world.index(t);
        dist[i] = 0;
        queue.push_back(t);
    }
    while let Some(p) = queue.pop_front() {
        let dp = dist[world.index(p)];
        for d in DIRS {
            let q = p + d;
            if world.contains(q) {
                let j = world.index(q);
                if dist[j] == u32::MAX {
                    dist[j] = dp + 1;
                    queue.push_back(q);
                }
            }
        }
    }
    dist
}

/// The start rule (III-B): a cell is a valid start when the `view` x `view` window
/// centred on it (outside the map read as background) holds at least one path
/// pixel and no target pixel. `view` is odd.
pub fn is_valid_start(world: &World, p: IVec2, view: u32) -> bool {
    if !world.contains(p) {
        return false;
    }
    let r = (view / 2) as i32;
    let mut path = false;
    for dy in -r..=r {
        for dx in -r..=r {
            match world.get(p + IVec2::new(dx, dy)) {
                Cell::Target => return false,
                Cell::Path => path = true,
                Cell::Background => {}
            }
        }
    }
    path
}

/// True if the `view` x `view` window centred on `p` (outside the map read as
/// background) holds a `cell`.
pub fn view_holds(world: &World, p: IVec2, view: u32, cell: Cell) -> bool {
    let r = (view / 2) as i32;
    (-r..=r).any(|dy| (-r..=r).any(|dx| world.get(p + IVec2::new(dx, dy)) == cell))
}

/// Every valid start of `world`, row by row.
pub fn valid_starts(world: &World, view: u32) -> Vec<IVec2> {
    world
        .points()
        .filter(|&p| is_valid_start(world, p, view))
        .collect()
}

/// True if a `view` window at `p` shows only one straight vertical run of path
/// filling its whole height (the aliased view of Fig. 6: nothing in it says which
/// way the target is).
pub fn shows_vertical_line_only(world: &World, p: IVec2, view: u32) -> bool {
    let r = (view / 2) as i32;
    let mut column = None;
    for dy in -r..=r {
        for dx in -r..=r {
            let q = p + IVec2::new(dx, dy);
            if world.get(q) != Cell::Background {
                if world.get(q) != Cell::Path {
                    return false;
                }
                match column {
                    None => column = Some(q.x),
                    Some(x) if x != q.x => return false,
                    _ => {}
                }
            }
        }
    }
    let Some(x) = column else { return false };
    (-r..=r).all(|dy| world.get(IVec2::new(x, p.y + dy)) == Cell::Path)
}

/// True if `a` and `b` can both be seen in one `view` x `view` window.
pub fn in_one_view(a: IVec2, b: IVec2, view: u32) -> bool {
    chebyshev(a, b) < view
}
