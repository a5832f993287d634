//! The map reader ([`crate::scripted::Scripted::Planner`]): a reference policy
//! that knows every pixel of the world but the target's, and the generators'
//! rule for placing the target, and plans the walk along the path that
//! minimises the expected steps to it.
//!
//! [`PathMap`] is what it knows of a world: the path's chain of cells
//! ([`worldgen::Layout`]), its corners, and every *place* the target could
//! be: a first chain index `t` whose cells `t..t+3` keep at least one cell
//! away from every corner (the one-corner and multi-corner generators' rule),
//! each with the target's pixels there. A posterior over the places
//! ([`observation_posterior`]: uniform over them, less those the first view
//! rules out) goes into [`plan`], a dynamic programme over the stretch of the
//! chain walked so far (`a..=b`, standing at one end): from the start it walks
//! to its nearest chain cell, then extends the stretch by one cell at either
//! end (crossing to the other end costs the Manhattan distance between the two
//! cells), and every place still unseen pays one for each step; a place pays
//! the Manhattan distance from where it comes into the 7 x 7 view to its
//! nearest pixel. The [`Plan`] gives the expected steps, the steps for every
//! place, and the walk. [`PlannerPolicy`] walks it and goes straight to the
//! target once it sees it (also while crossing, which the plan does not count,
//! so its steps are at most the plan's). [`PlannerPolicy::sweeping`] walks
//! the same plan only as far as its view needs, so that it cuts the path's
//! bends (its steps can be fewer than the plan counts).
//!
//! Restricted to walks along the path, the plan's expected steps are an upper
//! bound on what a searcher with the map needs, not a lower bound for every
//! policy. No agent with a 7 x 7 view knows the map at the start: like
//! `oracle` and `guided`, this is a yardstick, not a competitor.

use crate::policy::Policy;
use crate::Error;
use glam::IVec2;
use worldgen::geom::{chebyshev, manhattan, DIRS};
use worldgen::task::Action;
use worldgen::{Cell, Layout, TargetShape, World};

/// What the map reader knows of a world (see the module doc).
#[derive(Clone, Debug)]
pub struct PathMap {
    chain: Vec<IVec2>,
    corners: Vec<usize>,
    /// The first chain index of each place, ascending.
    places: Vec<usize>,
    /// The target's pixels at each place.
    pixels: Vec<Vec<IVec2>>,
    /// For each chain cell, the places its view shows, with the Manhattan
    /// distance from the cell to the place's nearest pixel.
    seen_from: Vec<Vec<(usize, u32)>>,
    /// The view's radius, in pixels (3 for a 7 x 7 view).
    radius: i32,
    /// The world's width and height, in pixels, when known (a map read from
    /// a world): the sweeping walk keeps inside them.
    size: Option<IVec2>,
}

/// Does the view of `radius` at `p` show any of the pixels `px`?
fn in_view(px: &[IVec2], p: IVec2, radius: i32) -> bool {
    px.iter().any(|&q| chebyshev(p, q) as i32 <= radius)
}

/// The target's pixels when its three chain cells start at `t`: the plus
/// (centre `t + 1` and its 4 neighbours) or the line of the 3 chain cells.
fn target_pixels(chain: &[IVec2], t: usize, shape: TargetShape) -> Vec<IVec2> {
    match shape {
        TargetShape::Line => chain[t..t + 3].to_vec(),
        TargetShape::Plus => {
            let c = chain[t + 1];
            std::iter::once(c)
                .chain(DIRS.iter().map(|&d| c + d))
                .collect()
        }
    }
}

impl PathMap {
    /// The map of a chain with its corners (chain indices), for targets drawn
    /// as `shape` and a `view` x `view` observation. A chain shorter than the
    /// target's 3 cells has no place.
    pub fn new(chain: Vec<IVec2>, corners: Vec<usize>, shape: TargetShape, view: u32) -> PathMap {
        let radius = (view / 2) as i32;
        let places: Vec<usize> = (0..(chain.len() + 1).saturating_sub(3))
            .filter(|&t| corners.iter().all(|&c| c + 1 < t || c > t + 3))
            .collect();
        let pixels: Vec<Vec<IVec2>> = places
            .iter()
            .map(|&t| target_pixels(&chain, t, shape))
            .collect();
        let seen_from = chain
            .iter()
            .map(|&x| {
                pixels
                    .iter()
                    .enumerate()
                    .filter(|(_, px)| in_view(px, x, radius))
                    .map(|(k, px)| (k, px.iter().map(|&p| manhattan(x, p)).min().unwrap_or(0)))
                    .collect()
            })
            .collect();
        PathMap {
            chain,
            corners,
            places,
            pixels,
            seen_from,
            radius,
            size: None,
        }
    }

    /// The map of `world` (its chain and corners; the target's shape from its
    /// number of target pixels, 5 for the plus), or `None` when its path is
    /// not one chain ([`Layout::from_world`]) or leaves no place. Where the
    /// target is, it does not read.
    pub fn from_world(world: &World, view: u32) -> Option<PathMap> {
        let layout = Layout::from_world(world).ok()?;
        let targets = world.cells().iter().filter(|&&c| c == Cell::Target).count();
        let shape = if targets == 5 {
            TargetShape::Plus
        } else {
            TargetShape::Line
        };
        let mut map = PathMap::new(layout.chain, layout.corners, shape, view);
        map.size = Some(IVec2::new(world.width() as i32, world.height() as i32));
        (!map.places.is_empty()).then_some(map)
    }

    /// The chain of cells, from one end of the path to the other.
    pub fn chain(&self) -> &[IVec2] {
        &self.chain
    }

    /// The first chain index of each place the target could be at.
    pub fn places(&self) -> &[usize] {
        &self.places
    }

    /// The place whose first chain index is `t`, if `t` is one.
    pub fn place_at(&self, t: usize) -> Option<usize> {
        self.places.binary_search(&t).ok()
    }

    /// Does the view at `p` show any pixel of place `k`?
    pub fn shows(&self, p: IVec2, k: usize) -> bool {
        in_view(&self.pixels[k], p, self.radius)
    }

    /// The chain index nearest `p` (Manhattan, the first on ties), as
    /// [`Layout::nearest_index`].
    pub fn nearest(&self, p: IVec2) -> usize {
        let mut best = (u32::MAX, 0);
        for (i, &c) in self.chain.iter().enumerate() {
            let d = manhattan(p, c);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// Corners strictly between chain index `from` and the nearest of place
    /// `k`'s chain cells (the lower on ties), as [`Layout::corners_on_route`].
    pub fn corners_on_route(&self, from: usize, k: usize) -> usize {
        let t = self.places[k];
        let near = (t..t + 3).min_by_key(|&c| c.abs_diff(from)).unwrap_or(t);
        let (lo, hi) = if from < near {
            (from, near)
        } else {
            (near, from)
        };
        self.corners.iter().filter(|&&c| c > lo && c < hi).count()
    }
}

/// Weights summing to 1, or `None` when they are all 0.
pub fn normalised(mut w: Vec<f64>) -> Option<Vec<f64>> {
    let s: f64 = w.iter().sum();
    if s <= 0.0 {
        return None;
    }
    w.iter_mut().for_each(|x| *x /= s);
    Some(w)
}

/// The posterior over the places of an agent that starts at `p0` and knows
/// the map: uniform over the places its first view does not show (`None` if
/// it shows them all).
pub fn observation_posterior(map: &PathMap, p0: IVec2) -> Option<Vec<f64>> {
    normalised(
        (0..map.places.len())
            .map(|k| if map.shows(p0, k) { 0.0 } else { 1.0 })
            .collect(),
    )
}

/// A planned walk (see [`plan`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Expected steps to the target under the posterior planned for.
    pub expected: f64,
    /// For every place, the steps the walk takes when the target is there
    /// (every place, those of weight 0 included: past the plan the walk goes
    /// on to the chain's first end, then its last).
    pub steps: Vec<u32>,
    /// The chain indices the walk goes to, in order, from the start's nearest
    /// chain cell until the whole chain is walked.
    pub walk: Vec<usize>,
}

/// Plans the walk from `p0` that minimises the expected steps under `post`
/// (weights over `map`'s places; see the module doc).
///
/// # Panics
/// If `post` does not have one weight per place.
pub fn plan(map: &PathMap, p0: IVec2, post: &[f64]) -> Plan {
    assert_eq!(post.len(), map.places.len(), "one weight per place");
    let n = map.chain.len();
    let e = map.nearest(p0);
    let words = map.places.len().div_ceil(64);
    // stretches a..=b with a <= e <= b, stored at (a, b - e)
    let cols = n - e;
    let idx = |a: usize, b: usize| a * cols + (b - e);
    let cells = (e + 1) * cols;
    // seen[i]: the places seen on walking stretch i; unseen[i]: their
    // complement's weight; left[i]: how many places of weight > 0 are unseen
    let mut seen = vec![0u64; cells * words];
    let mut unseen = vec![0.0f64; cells];
    let mut left = vec![0usize; cells];
    let support = post.iter().filter(|&&w| w > 0.0).count();
    for a in (0..=e).rev() {
        for b in e..n {
            let i = idx(a, b);
            let (base, add) = if a == e && b == e {
                (None, e)
            } else if a == e {
                (Some(idx(a, b - 1)), b)
            } else {
                (Some(idx(a + 1, b)), a)
            };
            let (mut mass, mut count) = (1.0, support);
            if let Some(j) = base {
                seen.copy_within(j * words..(j + 1) * words, i * words);
                mass = unseen[j];
                count = left[j];
            }
            for &(k, _) in &map.seen_from[add] {
                let (w, bit) = (i * words + k / 64, 1u64 << (k % 64));
                if seen[w] & bit == 0 {
                    seen[w] |= bit;
                    if post[k] > 0.0 {
                        mass -= post[k];
                        count -= 1;
                    }
                }
            }
            unseen[i] = mass.max(0.0);
            left[i] = count;
        }
    }
    let is_seen = |i: usize, k: usize| seen[i * words + k / 64] & (1u64 << (k % 64)) != 0;
    // what the places first seen on arriving at chain cell x from stretch i
    // still cost
    let gain = |i: usize, x: usize| -> f64 {
        map.seen_from[x]
            .iter()
            .filter(|&&(k, _)| !is_seen(i, k))
            .map(|&(k, d)| post[k] * d as f64)
            .sum()
    };
    // value[2i + side]: the least expected further steps, standing at a (side
    // 0) or b (side 1); choice: 0 extends left, 1 right
    let mut value = vec![0.0f64; cells * 2];
    let mut choice = vec![0u8; cells * 2];
    for a in 0..=e {
        for b in (e..n).rev() {
            let i = idx(a, b);
            if left[i] == 0 {
                continue;
            }
            for side in 0..2 {
                let at = map.chain[if side == 0 { a } else { b }];
                let mut best = (f64::INFINITY, 0u8);
                if a > 0 {
                    let steps = manhattan(at, map.chain[a - 1]) as f64;
                    let v = unseen[i] * steps + gain(i, a - 1) + value[idx(a - 1, b) * 2];
                    best = (v, 0);
                }
                if b + 1 < n {
                    let steps = manhattan(at, map.chain[b + 1]) as f64;
                    let v = unseen[i] * steps + gain(i, b + 1) + value[idx(a, b + 1) * 2 + 1];
                    if v < best.0 {
                        best = (v, 1);
                    }
                }
                value[i * 2 + side] = best.0;
                choice[i * 2 + side] = best.1;
            }
        }
    }
    let walk_in = manhattan(p0, map.chain[e]);
    let expected = walk_in as f64
        + map.seen_from[e]
            .iter()
            .map(|&(k, d)| post[k] * d as f64)
            .sum::<f64>()
        + value[idx(e, e) * 2];
    let mut steps = vec![u32::MAX; map.places.len()];
    for &(k, d) in &map.seen_from[e] {
        steps[k] = walk_in + d;
    }
    let mut walk = vec![e];
    let (mut a, mut b, mut side, mut t) = (e, e, 0usize, walk_in);
    while a > 0 || b + 1 < n {
        let i = idx(a, b);
        let c = if left[i] > 0 {
            choice[i * 2 + side]
        } else {
            u8::from(a == 0)
        };
        let at = map.chain[if side == 0 { a } else { b }];
        let x = if c == 0 { a - 1 } else { b + 1 };
        t += manhattan(at, map.chain[x]);
        for &(k, d) in &map.seen_from[x] {
            if steps[k] == u32::MAX {
                steps[k] = t + d;
            }
        }
        walk.push(x);
        if c == 0 {
            a -= 1;
            side = 0;
        } else {
            b += 1;
            side = 1;
        }
    }
    Plan {
        expected,
        steps,
        walk,
    }
}

/// Walks a [`Plan`] on the map, and straight to the target once it is in
/// view (the nearest target pixel seen, by Manhattan distance; the first in
/// row order on ties).
///
/// It walks in one of two ways:
/// * [`PlannerPolicy::new`] (`planner`) walks to every chain cell of the
///   plan in turn, on the path;
/// * [`PlannerPolicy::sweeping`] (`planner-sweep`) walks the same plan, but
///   for each chain cell only as far as it must for its view to take in the
///   places that cell's view would show and it has not yet seen (the nearest
///   such position, inside the world), skipping cells that show nothing new.
///   So it cuts the corners of the path, as a searcher that reads its view
///   rather than the path can; the plan's order is still the one planned for
///   walks on the path.
#[derive(Clone, Debug)]
pub struct PlannerPolicy {
    view: usize,
    pos: IVec2,
    /// The cells to walk to, in order.
    waypoints: Vec<IVec2>,
    next: usize,
    /// What the sweeping walk needs, for [`PlannerPolicy::sweeping`].
    sweep: Option<Sweep>,
}

/// The sweeping walk's knowledge: for each waypoint the places its view
/// shows, each place's pixels, and which places it has seen.
#[derive(Clone, Debug)]
struct Sweep {
    /// For each waypoint, the places the view from it shows.
    shows: Vec<Vec<usize>>,
    pixels: Vec<Vec<IVec2>>,
    seen: Vec<bool>,
    radius: i32,
    size: Option<IVec2>,
}

impl Sweep {
    /// Marks the places the view at `p` shows as seen.
    fn look(&mut self, p: IVec2) {
        for (k, px) in self.pixels.iter().enumerate() {
            if !self.seen[k] && in_view(px, p, self.radius) {
                self.seen[k] = true;
            }
        }
    }

    /// The nearest position to `from` (Manhattan; then the nearest to `cell`,
    /// then the first in row order) inside the world whose view shows every
    /// place of `need`; `cell` itself does, so there is always one.
    fn nearest_showing(&self, from: IVec2, cell: IVec2, need: &[usize]) -> IVec2 {
        let r = 2 * self.radius;
        let mut best = (manhattan(from, cell), 0u32, cell);
        for dy in -r..=r {
            for dx in -r..=r {
                let p = cell + IVec2::new(dx, dy);
                let inside = self
                    .size
                    .is_none_or(|s| p.x >= 0 && p.y >= 0 && p.x < s.x && p.y < s.y);
                let key = (manhattan(from, p), manhattan(cell, p), p);
                if !inside || (key.0, key.1) >= (best.0, best.1) {
                    continue;
                }
                let shows_all = need
                    .iter()
                    .all(|&k| in_view(&self.pixels[k], p, self.radius));
                if shows_all {
                    best = key;
                }
            }
        }
        best.2
    }
}

impl PlannerPolicy {
    /// The map reader of `map` starting at `start`, for a `view` x `view`
    /// observation: it plans under [`observation_posterior`] (when the first
    /// view shows every place it has nothing to plan and walks the chain from
    /// its nearest cell, first towards the chain's first end).
    pub fn new(map: &PathMap, start: IVec2, view: u32) -> PlannerPolicy {
        Self::walking(map, start, view, &Self::walk(map, start))
    }

    /// The map reader of `map` from `start` walking the chain indices `walk`.
    fn walking(map: &PathMap, start: IVec2, view: u32, walk: &[usize]) -> PlannerPolicy {
        PlannerPolicy {
            view: view as usize,
            pos: start,
            waypoints: walk.iter().map(|&i| map.chain[i]).collect(),
            next: 0,
            sweep: None,
        }
    }

    /// The map reader of [`PlannerPolicy::new`], walking its plan by the view
    /// (see the type's doc): it cuts the path's corners.
    pub fn sweeping(map: &PathMap, start: IVec2, view: u32) -> PlannerPolicy {
        let walk = Self::walk(map, start);
        let mut sweep = Sweep {
            shows: walk
                .iter()
                .map(|&i| map.seen_from[i].iter().map(|&(k, _)| k).collect())
                .collect(),
            pixels: map.pixels.clone(),
            seen: vec![false; map.places.len()],
            radius: map.radius,
            size: map.size,
        };
        sweep.look(start);
        PlannerPolicy {
            sweep: Some(sweep),
            ..Self::walking(map, start, view, &walk)
        }
    }

    /// The plan's walk of chain indices from `start`.
    fn walk(map: &PathMap, start: IVec2) -> Vec<usize> {
        let post = observation_posterior(map, start).unwrap_or_else(|| {
            // every place in view: no weight to plan for
            vec![0.0; map.places.len()]
        });
        plan(map, start, &post).walk
    }

    /// Tells it that `taken` was executed instead of the `chosen` action it
    /// returned last, so that its own position stays true (it then walks to
    /// the waypoint it was heading for).
    pub fn took(&mut self, chosen: Action, taken: Action) {
        self.pos += taken.delta() - chosen.delta();
        if let Some(s) = &mut self.sweep {
            s.look(self.pos);
        }
    }

    /// The next place to walk to when no target is in view.
    fn waypoint(&mut self) -> Option<IVec2> {
        let Some(s) = &self.sweep else {
            while self.next < self.waypoints.len() && self.waypoints[self.next] == self.pos {
                self.next += 1;
            }
            return self.waypoints.get(self.next).copied();
        };
        while self.next < self.waypoints.len() {
            let need: Vec<usize> = s.shows[self.next]
                .iter()
                .copied()
                .filter(|&k| !s.seen[k])
                .collect();
            if !need.is_empty() {
                let cell = self.waypoints[self.next];
                return Some(s.nearest_showing(self.pos, cell, &need));
            }
            self.next += 1;
        }
        None
    }

    fn choose(&mut self, obs: &[f32]) -> Action {
        let goal = match nearest_target(obs, self.view, self.pos) {
            Some(t) => Some(t),
            None => self.waypoint(),
        };
        // past the whole chain with no target seen (a world whose target is
        // off its path): keep moving up, which ends the episode at the border
        let a = goal.map_or(Action::Up, |g| toward(self.pos, g));
        self.pos += a.delta();
        if let Some(s) = &mut self.sweep {
            s.look(self.pos);
        }
        a
    }
}

/// The cells of a `view` x `view` observation `obs` taken at `pos`, row by
/// row, with their values.
pub(crate) fn view_cells(
    obs: &[f32],
    view: usize,
    pos: IVec2,
) -> impl Iterator<Item = (IVec2, f32)> + '_ {
    let r = (view / 2) as i32;
    (0..view * view).map(move |i| {
        let (row, col) = ((i / view) as i32, (i % view) as i32);
        (pos + IVec2::new(col - r, row - r), obs[i])
    })
}

/// The target pixel of `obs` (taken at `pos`) nearest `pos` by Manhattan
/// distance, the first in row order on ties.
pub(crate) fn nearest_target(obs: &[f32], view: usize, pos: IVec2) -> Option<IVec2> {
    let mut best: Option<IVec2> = None;
    for (cell, v) in view_cells(obs, view, pos) {
        if v > 0.75 && best.is_none_or(|b| manhattan(cell, pos) < manhattan(b, pos)) {
            best = Some(cell);
        }
    }
    best
}

/// First move of a shortest walk from `from` to `to` (no obstacles): along y
/// while it is at least as far as x.
pub(crate) fn toward(from: IVec2, to: IVec2) -> Action {
    let d = to - from;
    if d.y.abs() >= d.x.abs() && d.y != 0 {
        if d.y < 0 {
            Action::Up
        } else {
            Action::Down
        }
    } else if d.x < 0 {
        Action::Left
    } else {
        Action::Right
    }
}

impl Policy for PlannerPolicy {
    fn begin_episode(&mut self, obs: &[f32]) -> Result<Action, Error> {
        Ok(self.choose(obs))
    }
    fn step(&mut self, _reward: f32, obs: &[f32]) -> Result<Action, Error> {
        Ok(self.choose(obs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight horizontal chain of `len` cells at row 10, from x = 5.
    fn line(len: usize) -> PathMap {
        let chain = (0..len as i32).map(|i| IVec2::new(5 + i, 10)).collect();
        PathMap::new(chain, vec![], TargetShape::Plus, 7)
    }

    fn only(map: &PathMap, ts: &[(usize, f64)]) -> Vec<f64> {
        let mut w = vec![0.0; map.places().len()];
        for &(t, p) in ts {
            w[map.place_at(t).unwrap()] = p;
        }
        w
    }

    #[test]
    fn a_known_place_costs_the_oracles_steps() {
        let map = line(40);
        let p0 = IVec2::new(25, 10);
        for t in [0, 3, 12, 25, 37] {
            let plan = plan(&map, p0, &only(&map, &[(t, 1.0)]));
            let oracle = map.pixels[map.place_at(t).unwrap()]
                .iter()
                .map(|&q| manhattan(p0, q))
                .min()
                .unwrap();
            assert_eq!(plan.expected, oracle as f64, "place {t}");
        }
    }

    #[test]
    fn two_equally_likely_places_cost_one_way_then_back() {
        // start at x = 25 (chain index 20) of a straight chain; the target's
        // centre 10 cells to either side (x = 15 or 35), even odds
        let map = line(41);
        let p0 = IVec2::new(25, 10);
        let (l, r) = (9, 29); // first chain index = centre index - 1
        let plan = plan(&map, p0, &only(&map, &[(l, 0.5), (r, 0.5)]));
        // the right one's near arm (x = 34) comes into view 6 cells on (x =
        // 31) and is 3 further: 9 steps; the left one's near arm (x = 16) is
        // then seen from x = 19, 12 cells back, and is 3 further: 6 + 12 + 3
        // (going left first costs the same, by symmetry)
        let (near, far) = (9, 6 + 12 + 3);
        assert_eq!(plan.expected, 0.5 * near as f64 + 0.5 * far as f64);
        let at = |t: usize| plan.steps[map.place_at(t).unwrap()];
        assert_eq!((at(l).min(at(r)), at(l).max(at(r))), (near, far));
    }

    #[test]
    fn a_place_near_a_corner_is_no_place() {
        // an L: 10 cells right, then down; corner at chain index 9
        let mut chain: Vec<IVec2> = (0..10).map(|x| IVec2::new(5 + x, 10)).collect();
        chain.extend((1..10).map(|y| IVec2::new(14, 10 + y)));
        let map = PathMap::new(chain, vec![9], TargetShape::Plus, 7);
        // cells t..t+3 keep a cell away from index 9: t + 2 <= 7 or t >= 11
        let want: Vec<usize> = (0..=5).chain(11..=16).collect();
        assert_eq!(map.places(), want.as_slice());
    }

    #[test]
    fn the_walk_covers_the_chain_and_its_steps_agree_with_the_expectation() {
        let map = line(60);
        let p0 = IVec2::new(20, 12); // two below the chain, nearest index 15
        let post = observation_posterior(&map, p0).unwrap();
        let plan = plan(&map, p0, &post);
        assert_eq!(plan.walk[0], 15);
        let mut walked = plan.walk.clone();
        walked.sort_unstable();
        assert_eq!(walked, (0..60).collect::<Vec<_>>());
        let own: f64 = post
            .iter()
            .zip(&plan.steps)
            .map(|(&w, &s)| w * s as f64)
            .sum();
        assert!(
            (own - plan.expected).abs() < 1e-9 * own,
            "{own} {}",
            plan.expected
        );
    }
}
