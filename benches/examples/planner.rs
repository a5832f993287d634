//! What knowing the map is worth: a planner that knows every pixel of the
//! world but the target's, and where the generator may have put the target,
//! scored on a checked-in held-out set:
//! `cargo run --release -p pathsearch-benches --example planner -- multi-corner [OUT.csv]`.
//!
//! The planner knows the path (its chain of cells, [`Layout`]) and the rules
//! that placed the target: the generator draws the target's first chain index
//! uniformly from the indices whose three cells keep at least one cell away
//! from every corner (`pick_target` in `worldgen::gen`), the view's radius is
//! 3, and the first view shows no target. Two posteriors over the target's
//! place are scored:
//!
//! * *observation*: the generator's prior, less the places the first view
//!   rules out. An agent trained on fresh worlds could at best know this much
//!   (it never sees the held-out sets' start rule).
//! * *set*: also conditioned on how the held-out sets pick their starts (up
//!   to `m` per world, uniformly from the starts whose route to the target
//!   passes a corner): a target place `t` gets weight `min(1, m / |pool(t)|)`
//!   if the start is in `pool(t)`, else 0. This one uses the set's own rule,
//!   which no trained agent has seen; it is the most a map reader can know.
//!
//! Given a posterior it plans, by dynamic programming over the stretch of the
//! chain walked so far (`a..=b`, standing at one end), the walk that minimises
//! the expected number of steps to the target: it first walks from the start
//! to the start's nearest chain cell, then extends the stretch by one cell at
//! either end (moving to the other end costs the Manhattan distance between
//! the two cells), and when the target comes into its 7 x 7 view it walks
//! straight to it (Manhattan distance to the nearest target pixel). That
//! restricts it to walks along the path, and it ignores what it would see
//! while crossing from one end to the other, so its expected steps are an
//! upper bound on the best such a map-reading searcher can do; it is not a
//! lower bound for every policy (one could look around off the path).
//!
//! It prints the mean steps of the planned walk on each start's actual target
//! (every episode succeeds), its ratio to the oracle's mean steps, the mean of
//! the posterior expectations, and the mean over the cheapest 90% of the
//! episodes (what a policy allowed to fail on 10% of the starts could gain by
//! choosing the failures after the fact: optimistic). With `OUT.csv` it writes
//! one line per start.
use glam::IVec2;
use std::fmt::Write as _;
use std::path::Path;
use worldgen::geom::{chebyshev, manhattan, DIRS};
use worldgen::testset::WorldSource;
use worldgen::{Layout, TargetShape, TestSet, World};

/// Cells of a target: the generator's plus (centre and its 4 neighbours) or
/// line (the 3 chain cells).
const MAX_PIXELS: usize = 5;

/// A world as the planner knows it: the chain, the corners and every place the
/// generator could have put the target.
struct Map {
    chain: Vec<IVec2>,
    corners: Vec<usize>,
    /// The target's first chain index of each candidate place, ascending.
    places: Vec<usize>,
    /// The pixels of each candidate place.
    pixels: Vec<Vec<IVec2>>,
    /// For each chain cell, the candidate places its view shows, with the
    /// Manhattan distance from the cell to the place's nearest pixel.
    seen_from: Vec<Vec<(usize, u32)>>,
    /// The view's radius, in pixels (3 for a 7 x 7 view).
    radius: i32,
    size: (i32, i32),
}

/// The target's pixels when its three chain cells start at `t`.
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

/// Chain indices `t` whose cells `t..t+3` keep at least one cell away from
/// every corner: `pick_target`'s rule, on the chain.
fn allowed_places(len: usize, corners: &[usize]) -> Vec<usize> {
    (0..=len - 3)
        .filter(|&t| corners.iter().all(|&c| c + 1 < t || c > t + 3))
        .collect()
}

impl Map {
    fn new(
        chain: Vec<IVec2>,
        corners: Vec<usize>,
        shape: TargetShape,
        radius: i32,
        size: (i32, i32),
    ) -> Map {
        let places = allowed_places(chain.len(), &corners);
        let pixels: Vec<Vec<IVec2>> = places
            .iter()
            .map(|&t| target_pixels(&chain, t, shape))
            .collect();
        debug_assert!(pixels.iter().all(|p| p.len() <= MAX_PIXELS));
        let seen_from = chain
            .iter()
            .map(|&x| {
                pixels
                    .iter()
                    .enumerate()
                    .filter(|(_, px)| px.iter().any(|&p| chebyshev(x, p) as i32 <= radius))
                    .map(|(k, px)| (k, px.iter().map(|&p| manhattan(x, p)).min().unwrap_or(0)))
                    .collect()
            })
            .collect();
        Map {
            chain,
            corners,
            places,
            pixels,
            seen_from,
            radius,
            size,
        }
    }

    fn from_world(world: &World, shape: TargetShape, view: u32) -> Map {
        let layout = Layout::from_world(world).expect("a checked-in world is a chain");
        Map::new(
            layout.chain,
            layout.corners,
            shape,
            (view / 2) as i32,
            (world.width() as i32, world.height() as i32),
        )
    }

    /// Does the view at `p` show candidate `k`?
    fn shows(&self, p: IVec2, k: usize) -> bool {
        self.pixels[k]
            .iter()
            .any(|&q| chebyshev(p, q) as i32 <= self.radius)
    }

    /// The chain index nearest `p` (Manhattan, the first on ties), as
    /// [`Layout::nearest_index`].
    fn nearest(&self, p: IVec2) -> usize {
        let mut best = (u32::MAX, 0);
        for (i, &c) in self.chain.iter().enumerate() {
            let d = manhattan(p, c);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// Corners strictly between chain index `from` and the nearest of the
    /// target's chain cells `t..t+3` (the lower on ties), as
    /// [`Layout::corners_on_route`].
    fn corners_on_route(&self, from: usize, t: usize) -> usize {
        let nearest = (t..t + 3).min_by_key(|&c| c.abs_diff(from)).unwrap_or(t);
        let (lo, hi) = if from < nearest {
            (from, nearest)
        } else {
            (nearest, from)
        };
        self.corners.iter().filter(|&&c| c > lo && c < hi).count()
    }

    /// Cells whose view shows path: within the radius of a chain cell (a
    /// chain cell under the target is not path, but a view that shows it
    /// shows the target and is no start anyway).
    fn near_path(&self) -> Vec<IVec2> {
        let (w, h) = self.size;
        let mut out = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let p = IVec2::new(x, y);
                if self
                    .chain
                    .iter()
                    .any(|&c| chebyshev(p, c) as i32 <= self.radius)
                {
                    out.push(p);
                }
            }
        }
        out
    }

    /// The held-out sets' start pool of the world with the target at candidate
    /// `k`: valid starts (path in view, no target pixel) whose route passes a
    /// corner. `near` is [`Map::near_path`], `nearest` its nearest chain indices.
    fn pool(&self, k: usize, near: &[IVec2], nearest: &[usize]) -> Vec<IVec2> {
        near.iter()
            .zip(nearest)
            .filter(|&(&p, &e)| !self.shows(p, k) && self.corners_on_route(e, self.places[k]) >= 1)
            .map(|(&p, _)| p)
            .collect()
    }
}

/// Posterior weights over a map's candidate places, summing to 1.
fn normalised(mut w: Vec<f64>) -> Vec<f64> {
    let s: f64 = w.iter().sum();
    assert!(s > 0.0, "some place must be possible");
    w.iter_mut().for_each(|x| *x /= s);
    w
}

/// The planned walk from a start: its expected steps under `post` and, for
/// every candidate place, the steps the walk takes when the target is there.
struct Plan {
    expected: f64,
    steps: Vec<u32>,
}

/// Plans the walk from `p0` that minimises the expected steps under `post`.
fn plan(map: &Map, p0: IVec2, post: &[f64]) -> Plan {
    let n = map.chain.len();
    let kk = map.places.len();
    let e = map.nearest(p0);
    let words = kk.div_ceil(64);
    // intervals a..=b with a <= e <= b, stored at (a, b - e)
    let cols = n - e;
    let idx = |a: usize, b: usize| a * cols + (b - e);
    let cells = (e + 1) * cols;
    // seen[a, b]: the places seen after walking a..=b (and the first view's,
    // which `post` already gives weight 0); unseen[a, b]: their unseen mass
    let mut seen = vec![0u64; cells * words];
    let mut unseen = vec![0.0f64; cells];
    let mut left = vec![0usize; cells]; // unseen places with weight > 0, counted
    let support = post.iter().filter(|&&w| w > 0.0).count();
    let mark = |set: &mut [u64], k: usize| -> bool {
        let (w, b) = (k / 64, 1u64 << (k % 64));
        let new = set[w] & b == 0;
        set[w] |= b;
        new
    };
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
                let (src, dst) = (j * words, i * words);
                seen.copy_within(src..src + words, dst);
                mass = unseen[j];
                count = left[j];
            }
            for &(k, _) in &map.seen_from[add] {
                if mark(&mut seen[i * words..(i + 1) * words], k) && post[k] > 0.0 {
                    mass -= post[k];
                    count -= 1;
                }
            }
            unseen[i] = mass.max(0.0);
            left[i] = count;
        }
    }
    let is_seen = |i: usize, k: usize| seen[i * words + k / 64] & (1u64 << (k % 64)) != 0;
    // the finishing cost of the places first seen on arriving at chain cell x
    // from stretch i
    let gain = |i: usize, x: usize| -> f64 {
        map.seen_from[x]
            .iter()
            .filter(|&&(k, _)| !is_seen(i, k))
            .map(|&(k, d)| post[k] * d as f64)
            .sum()
    };
    // value[(i, side)]: least expected further steps (each unseen place pays a
    // step per step), side 0 at a, 1 at b; choice: 0 extend left, 1 right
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
    let first = idx(e, e);
    let expected = walk_in as f64
        + map.seen_from[e]
            .iter()
            .map(|&(k, d)| post[k] * d as f64)
            .sum::<f64>()
        + value[first * 2];
    // the walk itself, for every place: when it is first seen and from where
    let mut steps = vec![u32::MAX; kk];
    for &(k, d) in &map.seen_from[e] {
        steps[k] = walk_in + d;
    }
    let (mut a, mut b, mut side, mut t) = (e, e, 0usize, walk_in);
    while !(a == 0 && b == n - 1) {
        let i = idx(a, b);
        // once every possible place is seen the plan stops; walk on leftward
        // then rightward so that places of weight 0 get a figure too
        let c = if left[i] == 0 {
            if a > 0 {
                0
            } else {
                1
            }
        } else {
            choice[i * 2 + side]
        };
        let at = map.chain[if side == 0 { a } else { b }];
        let x = if c == 0 { a - 1 } else { b + 1 };
        t += manhattan(at, map.chain[x]);
        for &(k, d) in &map.seen_from[x] {
            if steps[k] == u32::MAX {
                steps[k] = t + d;
            }
        }
        if c == 0 {
            a -= 1;
            side = 0;
        } else {
            b += 1;
            side = 1;
        }
    }
    Plan { expected, steps }
}

/// The two posteriors of a start `p0` (see the module doc): `(observation, set)`.
fn posteriors(
    map: &Map,
    p0: IVec2,
    pools: &[Vec<IVec2>],
    per_world: usize,
) -> (Vec<f64>, Vec<f64>) {
    let obs: Vec<f64> = (0..map.places.len())
        .map(|k| if map.shows(p0, k) { 0.0 } else { 1.0 })
        .collect();
    let set: Vec<f64> = pools
        .iter()
        .map(|pool| {
            if pool.contains(&p0) {
                (per_world as f64 / pool.len() as f64).min(1.0)
            } else {
                0.0
            }
        })
        .collect();
    (normalised(obs), normalised(set))
}

fn main() {
    let name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "multi-corner".into());
    let out = std::env::args().nth(2);
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../datasets/sets");
    let set = TestSet::read(&dir.join(format!("{name}.json"))).expect("a checked-in set");
    let worlds = set.load_worlds(&dir).expect("its worlds");
    let WorldSource::Spec(spec) = &set.worlds[0].source else {
        panic!("a generated set");
    };
    let shape = spec.target();
    let per_world = (0..worlds.len())
        .map(|w| set.starts.iter().filter(|s| s.world == w).count())
        .max()
        .unwrap_or(1);
    let mut csv =
        String::from("world,x,y,oracle,observation,observation_expected,set,set_expected\n");
    let (mut oracle, mut obs_steps, mut set_steps) = (Vec::new(), Vec::new(), Vec::new());
    let (mut obs_exp, mut set_exp) = (0.0, 0.0);
    for (wi, world) in worlds.iter().enumerate() {
        let map = Map::from_world(world, shape, set.view);
        let layout = Layout::from_world(world).expect("a chain");
        let actual = map
            .places
            .iter()
            .position(|&t| t == layout.targets[0])
            .expect("the actual target is at an allowed place");
        let near = map.near_path();
        let nearest: Vec<usize> = near.iter().map(|&p| map.nearest(p)).collect();
        let pools: Vec<Vec<IVec2>> = (0..map.places.len())
            .map(|k| map.pool(k, &near, &nearest))
            .collect();
        for st in set.starts.iter().filter(|s| s.world == wi) {
            let p0 = st.point();
            assert!(
                pools[actual].contains(&p0),
                "the model's pool holds every start of the set"
            );
            let (po, ps) = posteriors(&map, p0, &pools, per_world);
            let a = plan(&map, p0, &po);
            let b = plan(&map, p0, &ps);
            oracle.push(st.distance);
            obs_steps.push(a.steps[actual]);
            set_steps.push(b.steps[actual]);
            obs_exp += a.expected;
            set_exp += b.expected;
            let _ = writeln!(
                csv,
                "{wi},{},{},{},{},{:.3},{},{:.3}",
                p0.x, p0.y, st.distance, a.steps[actual], a.expected, b.steps[actual], b.expected
            );
        }
    }
    let n = oracle.len() as f64;
    let mean = |v: &[u32]| v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64;
    let trimmed = |v: &[u32]| {
        let mut s = v.to_vec();
        s.sort_unstable();
        let keep = (s.len() as f64 * 0.9).ceil() as usize;
        mean(&s[..keep])
    };
    let o = mean(&oracle);
    println!(
        "held-out set {name}: {} starts, oracle {:.1} steps",
        oracle.len(),
        o
    );
    for (label, steps, exp) in [
        ("observation", &obs_steps, obs_exp),
        ("set", &set_steps, set_exp),
    ] {
        println!(
            "planner, {label} posterior: {:.1} steps = {:.2}x the oracle's (expected {:.1} = {:.2}x); cheapest 90% of episodes {:.1} = {:.2}x",
            mean(steps),
            mean(steps) / o,
            exp / n,
            exp / n / o,
            trimmed(steps),
            trimmed(steps) / o
        );
    }
    if let Some(path) = out {
        let tmp = format!("{path}.tmp");
        std::fs::write(&tmp, csv).expect("write the csv");
        std::fs::rename(&tmp, &path).expect("rename the csv");
        println!("wrote {path}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use worldgen::testset::StartFilter;
    use worldgen::{Kind, WorldParams, WorldSpec};

    /// A straight horizontal chain of `len` cells at row 10, from x = 5.
    fn line(len: usize) -> Map {
        let chain = (0..len as i32).map(|i| IVec2::new(5 + i, 10)).collect();
        Map::new(chain, vec![], TargetShape::Plus, 3, (70, 70))
    }

    fn only(map: &Map, t: usize) -> Vec<f64> {
        let mut w = vec![0.0; map.places.len()];
        w[map.places.iter().position(|&p| p == t).unwrap()] = 1.0;
        w
    }

    #[test]
    fn a_known_place_costs_the_oracles_steps() {
        let map = line(40);
        let p0 = IVec2::new(25, 10);
        for t in [0, 3, 12, 25, 37] {
            let plan = plan(&map, p0, &only(&map, t));
            let oracle = map.pixels[map.places.iter().position(|&p| p == t).unwrap()]
                .iter()
                .map(|&q| manhattan(p0, q))
                .min()
                .unwrap();
            assert_eq!(plan.expected, oracle as f64, "place {t}");
        }
    }

    #[test]
    fn two_equally_likely_places_cost_one_way_then_back() {
        // start in the middle of a straight chain; the target is 10 cells to
        // either side (its centre at x = 25 - 10 or 25 + 10), even odds
        let map = line(41);
        let p0 = IVec2::new(25, 10);
        let (l, r) = (20 - 10 - 1, 20 + 10 - 1); // first chain index: centre - 1
        let mut w = vec![0.0; map.places.len()];
        for t in [l, r] {
            w[map.places.iter().position(|&p| p == t).unwrap()] = 0.5;
        }
        let plan = plan(&map, p0, &w);
        // the near arm of the right one (x = 34) comes into view 6 cells to
        // the right (x = 31) and is 3 further: 9 steps; the left one's near
        // arm (x = 16) is then seen from x = 19, 12 cells back, and is 3
        // further: 6 + 12 + 3 (by symmetry, going left first costs the same)
        let near = 9.0;
        let far = 6.0 + 12.0 + 3.0;
        assert_eq!(plan.expected, 0.5 * near + 0.5 * far);
        let at = |t: usize| plan.steps[map.places.iter().position(|&p| p == t).unwrap()];
        assert_eq!(at(l) + at(r), (near + far) as u32);
        assert_eq!(at(l).min(at(r)), near as u32);
    }

    #[test]
    fn the_model_of_the_start_pool_is_the_sets_own() {
        // the held-out sets' pool, by worldgen's own filter, against the
        // planner's model of it with the target where the generator put it
        for seed in [3, 11, 42] {
            for kind in [Kind::MultiCorner, Kind::OneCorner] {
                let spec = WorldSpec::new(kind, seed, &WorldParams::default()).unwrap();
                let world = spec.generate();
                let set = TestSet::from_worlds(
                    "t",
                    "",
                    vec![(WorldSource::Spec(spec.clone()), world.clone())],
                    StartFilter::Corner,
                    None,
                )
                .unwrap();
                let mut theirs: Vec<IVec2> = set.starts.iter().map(|s| s.point()).collect();
                let map = Map::from_world(&world, spec.target(), set.view);
                let layout = Layout::from_world(&world).unwrap();
                let k = map
                    .places
                    .iter()
                    .position(|&t| t == layout.targets[0])
                    .unwrap();
                let near = map.near_path();
                let nearest: Vec<usize> = near.iter().map(|&p| map.nearest(p)).collect();
                let mut ours = map.pool(k, &near, &nearest);
                theirs.sort_by_key(|p| (p.y, p.x));
                ours.sort_by_key(|p| (p.y, p.x));
                assert_eq!(ours, theirs, "{kind:?} seed {seed}");
            }
        }
    }

    #[test]
    fn knowing_more_never_costs_in_expectation() {
        // on a real world the set posterior's own plan is at least as good,
        // under that posterior, as the observation posterior's plan
        let spec = WorldSpec::new(Kind::MultiCorner, 5, &WorldParams::default()).unwrap();
        let world = spec.generate();
        let map = Map::from_world(&world, spec.target(), 7);
        let near = map.near_path();
        let nearest: Vec<usize> = near.iter().map(|&p| map.nearest(p)).collect();
        let pools: Vec<Vec<IVec2>> = (0..map.places.len())
            .map(|k| map.pool(k, &near, &nearest))
            .collect();
        let layout = Layout::from_world(&world).unwrap();
        let k = map
            .places
            .iter()
            .position(|&t| t == layout.targets[0])
            .unwrap();
        for &p0 in pools[k].iter().step_by(7) {
            let (po, ps) = posteriors(&map, p0, &pools, 10);
            let a = plan(&map, p0, &po);
            let b = plan(&map, p0, &ps);
            let under_set =
                |steps: &[u32]| -> f64 { ps.iter().zip(steps).map(|(&w, &s)| w * s as f64).sum() };
            // each plan's figure for every place agrees with its expectation
            let own: f64 = po.iter().zip(&a.steps).map(|(&w, &s)| w * s as f64).sum();
            assert!(
                (own - a.expected).abs() < 1e-9 * own.max(1.0),
                "{own} {}",
                a.expected
            );
            assert!(under_set(&b.steps) <= under_set(&a.steps) + 1e-9);
        }
    }
}
