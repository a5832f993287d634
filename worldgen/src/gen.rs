//! The generators of the four kinds. Each is a pure function of its [`WorldSpec`]:
//! every random draw comes from a ChaCha8 stream seeded with the spec's seed, on a
//! stream number of its own per kind, so kinds never share draws.
//!
//! Geometry common to all kinds: the path is one pixel wide, lies at least
//! [`MARGIN`] pixels from the border (so the view around any path pixel is inside
//! the map), and the target covers [`TARGET_SPAN`] consecutive path pixels: as a
//! plus of 5 pixels centred on the middle one (the code's filled circle of radius
//! 1, [`TargetShape::Plus`], the default) or as those 3 pixels alone
//! ([`TargetShape::Line`]).

use crate::cell::Cell;
use crate::geom::{polyline4, simple_chain};
pub use crate::limits::{
    max_corners, CODE_BORDER, CODE_MIN_SIZE, GAP, LEG_MIN, MARGIN, MULTI_CORNER_MIN_SIZE,
    ONE_CORNER_MIN_SIZE,
};
use crate::spec::{Generator, Kind, TargetShape, WorldSpec, STATIC_SIZE};
use crate::world::World;
use glam::{DVec2, IVec2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Number of consecutive path pixels the target covers, for both shapes: the
/// line is these 3 pixels, the plus is centred on the middle one.
pub const TARGET_SPAN: usize = 3;
/// Shortest first and last segment of a multi-corner path, in moves.
pub const END_MIN: i32 = 5;
/// Random restarts of the multi-corner walk before the serpentine fallback.
pub const MULTI_CORNER_RESTARTS: u32 = 64;
/// Tries per segment of the multi-corner walk before a restart.
pub const SEGMENT_TRIES: u32 = 24;

/// Vertices of the static world's path (Fig. 1), from the right end of the
/// horizontal leg (39, 18), through the corner (15, 18) at the top left of the L,
/// to the bottom end of the vertical leg (15, 53).
pub const STATIC_VERTICES: [IVec2; 3] =
    [IVec2::new(39, 18), IVec2::new(15, 18), IVec2::new(15, 53)];
/// Index along the static path (from the end of the horizontal leg) of the first
/// of the [`TARGET_SPAN`] path pixels under the target: (15, 36), (15, 37),
/// (15, 38); the plus is centred on (15, 37) with arms (14, 37) and (16, 37).
pub const STATIC_TARGET_INDEX: usize = 42;

/// Stream numbers: one ChaCha stream per kind.
const STREAM_ONE_CORNER: u64 = 1;
const STREAM_ROTATED: u64 = 2;
const STREAM_MULTI_CORNER: u64 = 3;
const STREAM_CODE: u64 = 4;

fn rng_for(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

impl WorldSpec {
    /// Generates the world. Cannot fail; the result always passes
    /// [`crate::World::validate`] and reads as a simple chain with
    /// [`crate::Layout::from_world`].
    pub fn generate(&self) -> World {
        generate(self)
    }
}

fn generate(spec: &WorldSpec) -> World {
    let (w, h) = spec.size();
    if spec.kind() == Kind::MultiCorner && spec.generator() == Generator::Code {
        return code_world(spec.seed(), w, h, spec.target());
    }
    let (walk, target) = match spec.kind() {
        Kind::Static => (polyline4(&STATIC_VERTICES), STATIC_TARGET_INDEX),
        Kind::OneCorner => one_corner(spec.seed(), w, h),
        Kind::Rotated if spec.any_angle() => rotated_any_angle(spec.seed()),
        Kind::Rotated => rotated_quarter(spec.seed()),
        Kind::MultiCorner => {
            let c = spec.corners().unwrap_or_default();
            multi_corner(spec.seed(), w, h, c.min, c.max.min(max_corners(w, h)))
        }
    };
    build(w, h, &walk, target, spec.target())
}

/// Lays the walk (made a simple chain) and the target on a blank map: the path
/// pixels `target..target + TARGET_SPAN` of the chain, as a line, or as a plus
/// centred on the middle one.
fn build(w: u32, h: u32, walk: &[IVec2], target: usize, shape: TargetShape) -> World {
    let chain = simple_chain(walk, w, h);
    let mut world = World::blank(w, h).expect("spec checked the size");
    for &p in &chain {
        world.set(p, Cell::Path);
    }
    let t = target.min(chain.len().saturating_sub(TARGET_SPAN));
    match shape {
        TargetShape::Line => {
            for &p in chain.iter().skip(t).take(TARGET_SPAN) {
                world.set(p, Cell::Target);
            }
        }
        TargetShape::Plus => {
            let centre = chain[(t + 1).min(chain.len() - 1)];
            world.set(centre, Cell::Target);
            for d in crate::geom::DIRS {
                world.set(centre + d, Cell::Target);
            }
        }
    }
    world
}

fn one_corner(seed: u64, w: u32, h: u32) -> (Vec<IVec2>, usize) {
    let mut rng = rng_for(seed, STREAM_ONE_CORNER);
    let (w, h) = (w as i32, h as i32);
    let hx: i32 = if rng.random_bool(0.5) { 1 } else { -1 };
    let vy: i32 = if rng.random_bool(0.5) { 1 } else { -1 };
    // corner coordinate along one axis, leaving room for a leg of LEG_MIN in `dir`
    let corner_coord = |size: i32, dir: i32, rng: &mut ChaCha8Rng| {
        let (lo, hi) = (MARGIN, size - 1 - MARGIN);
        if dir > 0 {
            rng.random_range(lo..=hi - LEG_MIN)
        } else {
            rng.random_range(lo + LEG_MIN..=hi)
        }
    };
    let cx = corner_coord(w, hx, &mut rng);
    let cy = corner_coord(h, vy, &mut rng);
    let room_x = if hx > 0 {
        w - 1 - MARGIN - cx
    } else {
        cx - MARGIN
    };
    let room_y = if vy > 0 {
        h - 1 - MARGIN - cy
    } else {
        cy - MARGIN
    };
    let lh = rng.random_range(LEG_MIN..=room_x);
    let lv = rng.random_range(LEG_MIN..=room_y);
    let corner = IVec2::new(cx, cy);
    let vertices = [
        corner + IVec2::new(hx * lh, 0),
        corner,
        corner + IVec2::new(0, vy * lv),
    ];
    let walk = polyline4(&vertices);
    let target = pick_target(&mut rng, walk.len(), &[lh as usize]);
    (walk, target)
}

/// A target start index whose cells keep at least one cell away from every corner.
fn pick_target(rng: &mut ChaCha8Rng, len: usize, corners: &[usize]) -> usize {
    let last = len - TARGET_SPAN;
    let ok = |t: usize| corners.iter().all(|&c| c + 1 < t || c > t + TARGET_SPAN);
    let allowed: Vec<usize> = (0..=last).filter(|&t| ok(t)).collect();
    if allowed.is_empty() {
        rng.random_range(0..=last)
    } else {
        allowed[rng.random_range(0..allowed.len())]
    }
}

/// The 8 symmetries of the square map: `turns` quarter turns clockwise, then an
/// optional left-right mirror.
pub fn dihedral(p: IVec2, turns: u32, mirror: bool, size: i32) -> IVec2 {
    let mut q = p;
    for _ in 0..turns % 4 {
        q = IVec2::new(size - 1 - q.y, q.x);
    }
    if mirror {
        q.x = size - 1 - q.x;
    }
    q
}

fn rotated_quarter(seed: u64) -> (Vec<IVec2>, usize) {
    let mut rng = rng_for(seed, STREAM_ROTATED);
    let turns = rng.random_range(0..4u32);
    let mirror = rng.random_bool(0.5);
    let v: Vec<IVec2> = STATIC_VERTICES
        .iter()
        .map(|&p| dihedral(p, turns, mirror, STATIC_SIZE as i32))
        .collect();
    (polyline4(&v), STATIC_TARGET_INDEX)
}

/// The static L turned by a seeded angle. The only floating-point step in the
/// crate: vertices are turned with glam in f64, using `libm`'s portable sine and
/// cosine (the same bits on every platform, unlike the platform math library),
/// then rounded to integers; all that follows is integer geometry.
fn rotated_any_angle(seed: u64) -> (Vec<IVec2>, usize) {
    let mut rng = rng_for(seed, STREAM_ROTATED);
    let degrees: f64 = rng.random::<f64>() * 360.0;
    let rad = degrees.to_radians();
    let (s, c) = (libm::sin(rad), libm::cos(rad));
    let pts: Vec<DVec2> = STATIC_VERTICES.iter().map(|p| p.as_dvec2()).collect();
    let (lo, hi) = bbox(&pts);
    let centre = (lo + hi) * 0.5;
    let rot = glam::DMat2::from_cols(DVec2::new(c, s), DVec2::new(-s, c));
    let turned: Vec<DVec2> = pts.iter().map(|&p| rot * (p - centre)).collect();
    let (lo, hi) = bbox(&turned);
    let avail = (STATIC_SIZE as i32 - 1 - 2 * MARGIN) as f64;
    let extent = (hi - lo).max_element();
    let scale = if extent > avail { avail / extent } else { 1.0 };
    let mid = (lo + hi) * 0.5;
    let map_centre = DVec2::splat((STATIC_SIZE as f64 - 1.0) * 0.5);
    let v: Vec<IVec2> = turned
        .iter()
        .map(|&p| {
            let q = (p - mid) * scale + map_centre;
            IVec2::new(q.x.round() as i32, q.y.round() as i32)
        })
        .collect();
    let walk = polyline4(&v);
    let static_len = polyline4(&STATIC_VERTICES).len();
    let target = STATIC_TARGET_INDEX * walk.len() / static_len;
    (walk, target)
}

fn bbox(pts: &[DVec2]) -> (DVec2, DVec2) {
    pts.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

/// Cells within Chebyshev distance `GAP - 1` of the older segments.
struct Blocked {
    w: i32,
    h: i32,
    cells: Vec<bool>,
}

impl Blocked {
    fn new(w: i32, h: i32) -> Blocked {
        Blocked {
            w,
            h,
            cells: vec![false; (w * h) as usize],
        }
    }

    fn paint(&mut self, a: IVec2, b: IVec2) {
        let r = GAP - 1;
        let lo = (a.min(b) - IVec2::splat(r)).max(IVec2::ZERO);
        let hi = (a.max(b) + IVec2::splat(r)).min(IVec2::new(self.w - 1, self.h - 1));
        for y in lo.y..=hi.y {
            let row = (y * self.w) as usize;
            self.cells[row + lo.x as usize..=row + hi.x as usize].fill(true);
        }
    }

    fn hit(&self, p: IVec2) -> bool {
        self.cells[(p.y * self.w + p.x) as usize]
    }
}

fn multi_corner(seed: u64, w: u32, h: u32, min: u32, max: u32) -> (Vec<IVec2>, usize) {
    let mut rng = rng_for(seed, STREAM_MULTI_CORNER);
    let corners = rng.random_range(min..=max.max(min));
    let (w, h) = (w as i32, h as i32);
    let inside = |p: IVec2| p.x >= MARGIN && p.y >= MARGIN && p.x < w - MARGIN && p.y < h - MARGIN;
    'restart: for _ in 0..MULTI_CORNER_RESTARTS {
        let mut blocked = Blocked::new(w, h);
        let start = IVec2::new(
            rng.random_range(MARGIN..w - MARGIN),
            rng.random_range(MARGIN..h - MARGIN),
        );
        let mut vertices = vec![start];
        let mut dir = crate::geom::DIRS[rng.random_range(0..4)];
        for s in 0..=corners {
            if s >= 1 {
                // turn left or right
                dir = if rng.random_bool(0.5) {
                    IVec2::new(-dir.y, dir.x)
                } else {
                    IVec2::new(dir.y, -dir.x)
                };
            }
            if s >= 2 {
                let n = vertices.len();
                blocked.paint(vertices[n - 3], vertices[n - 2]);
            }
            let from = *vertices.last().expect("has a start");
            let min_len = if s == 0 || s == corners { END_MIN } else { GAP };
            let mut placed = false;
            for _ in 0..SEGMENT_TRIES {
                let d = if s >= 1 && rng.random_bool(0.5) {
                    -dir
                } else {
                    dir
                };
                // room to the margin in direction d
                let room = match (d.x, d.y) {
                    (1, _) => w - 1 - MARGIN - from.x,
                    (-1, _) => from.x - MARGIN,
                    (_, 1) => h - 1 - MARGIN - from.y,
                    _ => from.y - MARGIN,
                };
                if room < min_len {
                    continue;
                }
                let max_len = room.min(min_len + (w.max(h) / 2));
                let len = rng.random_range(min_len..=max_len);
                let end = from + d * len;
                let ok = inside(end) && (1..=len).all(|i| !blocked.hit(from + d * i));
                if ok {
                    dir = d;
                    vertices.push(end);
                    placed = true;
                    break;
                }
            }
            if !placed {
                continue 'restart;
            }
        }
        return finish_multi(&mut rng, &vertices);
    }
    let vertices = serpentine(&mut rng, w, h, corners);
    finish_multi(&mut rng, &vertices)
}

fn finish_multi(rng: &mut ChaCha8Rng, vertices: &[IVec2]) -> (Vec<IVec2>, usize) {
    let walk = polyline4(vertices);
    let mut corner_idx = Vec::new();
    let mut at = 0usize;
    for pair in vertices.windows(2).take(vertices.len().saturating_sub(2)) {
        at += crate::geom::manhattan(pair[0], pair[1]) as usize;
        corner_idx.push(at);
    }
    let target = pick_target(rng, walk.len(), &corner_idx);
    (walk, target)
}

/// The fallback path: columns `GAP` apart joined alternately at the bottom and the
/// top, cut after `corners` corners, then seeded transposition and mirroring.
fn serpentine(rng: &mut ChaCha8Rng, w: i32, h: i32, corners: u32) -> Vec<IVec2> {
    // lay it out with columns along the longer side
    let transpose = h > w || (h == w && rng.random_bool(0.5));
    let (cw, ch) = if transpose { (h, w) } else { (w, h) };
    let (top, bottom) = (MARGIN, ch - 1 - MARGIN);
    let mut v = vec![IVec2::new(MARGIN, top)];
    let mut x = MARGIN;
    let mut down = true;
    for s in 0..=corners {
        let last = *v.last().expect("has a start");
        let next = if s % 2 == 0 {
            let y = if down { bottom } else { top };
            down = !down;
            IVec2::new(x, y)
        } else {
            x += GAP;
            IVec2::new(x, last.y)
        };
        v.push(next);
    }
    let _ = cw;
    let (flip_x, flip_y) = (rng.random_bool(0.5), rng.random_bool(0.5));
    v.into_iter()
        .map(|p| {
            let mut q = if transpose { IVec2::new(p.y, p.x) } else { p };
            if flip_x {
                q.x = w - 1 - q.x;
            }
            if flip_y {
                q.y = h - 1 - q.y;
            }
            q
        })
        .collect()
}

/// Redraws of a code path whose picture is not a simple line, before the
/// straight fallback path (reached by no seed we have tried).
pub const CODE_REDRAWS: u32 = 1000;
/// The code's shortest step, `max(min(view) / 2, 2)` = 3.5 pixels, so steps are
/// at least 4 pixels long.
const CODE_STEP_MIN: f64 = 3.5;
/// The code's tries to draw a possible step before it gives the path up.
const CODE_STEP_TRIES: u32 = 50;

/// A standard normal draw (Box-Muller with `libm`'s portable functions, so the
/// bits are the same on every machine).
fn std_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = 1.0 - rng.random::<f64>(); // in (0, 1]
    let u2 = rng.random::<f64>();
    libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * std::f64::consts::PI * u2)
}

/// The code's `sample_int_normal_bounded(low, high)`: mean the middle of the
/// range, std half its width, `int()` of a normal draw (towards zero), redrawn
/// until it lies in `[low, high]`.
fn int_normal_bounded(rng: &mut ChaCha8Rng, low: f64, high: f64) -> i32 {
    let mean = low + (high - low) / 2.0;
    let std = mean - low;
    if std <= 0.0 {
        return mean as i32;
    }
    loop {
        let r = (mean + std * std_normal(rng)).trunc();
        if low <= r && r <= high {
            return r as i32;
        }
    }
}

/// One path of the code's `PathGenerator.generate_path`: a start node uniform in
/// the box, then `length` steps, each in a uniform direction other than back
/// (redrawn), of `int_normal_bounded(3.5, room to the box's edge)` pixels; a
/// direction with room of 4 pixels or less is a failed try, and 50 failed tries
/// give the path up and start it again. (The code also refuses edges that
/// intersect the graph's edges, but for its single path that graph is still
/// empty, so nothing is refused; we do the same.)
fn code_path(rng: &mut ChaCha8Rng, w: i32, h: i32, length: usize) -> Option<Vec<IVec2>> {
    let b = CODE_BORDER;
    for _ in 0..CODE_REDRAWS {
        let start = IVec2::new(rng.random_range(b..w - b), rng.random_range(b..h - b));
        let mut nodes = vec![start];
        let mut prev: Option<usize> = None;
        'grow: for _ in 0..length {
            let from = *nodes.last().expect("has a start");
            for _ in 0..CODE_STEP_TRIES {
                let dir = loop {
                    let d = rng.random_range(0..4usize);
                    // Actions: up 0, down 1, left 2, right 3; the opposite is d ^ 1
                    if prev != Some(d ^ 1) {
                        break d;
                    }
                };
                let room = match dir {
                    0 => from.y - b,
                    1 => h - b - from.y,
                    2 => from.x - b,
                    _ => w - b - from.x,
                };
                if room as f64 - CODE_STEP_MIN <= 1.0 {
                    continue;
                }
                let len = int_normal_bounded(rng, CODE_STEP_MIN, room as f64);
                nodes.push(from + crate::geom::DIRS[dir] * len);
                prev = Some(dir);
                continue 'grow;
            }
            break;
        }
        if nodes.len() == length + 1 {
            return Some(nodes);
        }
    }
    None
}

/// A world of the code's generator (`PathWorldGenerator.init_world`): a path of
/// `int_normal_bounded(3, 5)` steps drawn by [`code_path`], one pixel wide at
/// level 150, and the target on a node drawn uniformly from the path's nodes (a
/// plus, the code's filled circle of radius 1, or with [`TargetShape::Line`] the
/// node and the path pixels on either side of it).
///
/// One deviation: the code keeps paths that cross or touch themselves (nothing
/// checks), but a crossing is a branch, which routes and corner test sets cannot
/// read, so such a picture (or one whose target touches another part of the path)
/// is redrawn from the same stream, keeping the number of steps.
fn code_world(seed: u64, w: u32, h: u32, shape: TargetShape) -> World {
    let mut rng = rng_for(seed, STREAM_CODE);
    let length = int_normal_bounded(&mut rng, 3.0, 5.0) as usize;
    for _ in 0..CODE_REDRAWS {
        let Some(nodes) = code_path(&mut rng, w as i32, h as i32, length) else {
            break;
        };
        let target = rng.random_range(0..nodes.len());
        if let Some(world) = render_code(w, h, &nodes, target, shape) {
            return world;
        }
    }
    // fallback, never reached in practice: a straight line through the box
    let y = h as i32 / 2;
    let v = [
        IVec2::new(CODE_BORDER, y),
        IVec2::new(w as i32 - CODE_BORDER, y),
    ];
    let walk = polyline4(&v);
    build(w, h, &walk, walk.len() / 2 - 1, shape)
}

/// The picture of a code path, or `None` when it is not a simple line (a pixel
/// drawn twice, a branch, a loop) or has no valid start.
fn render_code(
    w: u32,
    h: u32,
    nodes: &[IVec2],
    target: usize,
    shape: TargetShape,
) -> Option<World> {
    let walk = polyline4(nodes);
    let mut world = World::blank(w, h).expect("spec checked the size");
    for &p in &walk {
        if world.get(p) == Cell::Path {
            return None;
        }
        world.set(p, Cell::Path);
    }
    let centre = nodes[target];
    match shape {
        TargetShape::Plus => {
            world.set(centre, Cell::Target);
            for d in crate::geom::DIRS {
                world.set(centre + d, Cell::Target);
            }
        }
        TargetShape::Line => {
            let i = walk
                .iter()
                .position(|&p| p == centre)
                .expect("a node is on the walk");
            let t = i.saturating_sub(1).min(walk.len() - TARGET_SPAN);
            for &p in &walk[t..t + TARGET_SPAN] {
                world.set(p, Cell::Target);
            }
        }
    }
    let ok = world.validate().is_ok()
        && crate::path::Layout::from_world(&world).is_ok()
        && !crate::path::valid_starts(&world, 7).is_empty();
    ok.then_some(world)
}

#[cfg(test)]
mod tests {

    #[test]
    fn max_corners_is_the_spec_cap_on_the_largest_map() {
        assert_eq!(max_corners(4096, 4096), crate::MAX_CORNERS);
    }
    use super::*;

    #[test]
    fn int_normal_bounded_draws_the_code_path_lengths() {
        // int(N(4, 1)) kept in [3, 5]: P(3) = P(4) = 0.415, P(5) = 0.165
        let mut rng = rng_for(9, STREAM_CODE);
        let mut counts = [0usize; 6];
        for _ in 0..20_000 {
            counts[int_normal_bounded(&mut rng, 3.0, 5.0) as usize] += 1;
        }
        let f = |k: usize| counts[k] as f64 / 20_000.0;
        assert_eq!(counts[0] + counts[1] + counts[2], 0, "{counts:?}");
        assert!((f(3) - 0.415).abs() < 0.015, "{counts:?}");
        assert!((f(4) - 0.415).abs() < 0.015, "{counts:?}");
        assert!((f(5) - 0.165).abs() < 0.015, "{counts:?}");
        // steps of the code: at least 4 (3.5 rounded up by the bound), at most the room
        for _ in 0..1000 {
            let s = int_normal_bounded(&mut rng, CODE_STEP_MIN, 10.0);
            assert!((4..=10).contains(&s), "{s}");
        }
    }

    #[test]
    fn code_paths_keep_nodes_in_15_to_55_with_steps_of_4_or_more() {
        let mut rng = rng_for(1, STREAM_CODE);
        for length in [3usize, 4, 5] {
            for _ in 0..300 {
                let nodes = code_path(&mut rng, 70, 70, length).unwrap();
                assert_eq!(nodes.len(), length + 1);
                assert!((15..=54).contains(&nodes[0].x) && (15..=54).contains(&nodes[0].y));
                let mut prev: Option<IVec2> = None;
                for pair in nodes.windows(2) {
                    let d = pair[1] - pair[0];
                    assert!(d.x == 0 || d.y == 0, "{nodes:?}");
                    assert!(d.abs().max_element() >= 4, "{nodes:?}");
                    let unit = d.signum();
                    assert_ne!(prev, Some(-unit), "never straight back: {nodes:?}");
                    prev = Some(unit);
                    let p = pair[1];
                    assert!(
                        (15..=55).contains(&p.x) && (15..=55).contains(&p.y),
                        "{nodes:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn code_worlds_are_simple_lines_with_a_plus_on_a_node() {
        let mut lengths = std::collections::BTreeSet::new();
        for seed in 0..200u64 {
            let spec = WorldSpec::new(
                Kind::MultiCorner,
                seed,
                &crate::WorldParams {
                    generator: Generator::Code,
                    ..crate::WorldParams::default()
                },
            )
            .unwrap();
            let w = spec.generate();
            assert_eq!(w, spec.generate(), "pure function of the spec");
            w.validate().unwrap();
            let l = crate::Layout::from_world(&w).unwrap();
            lengths.insert(l.chain.len());
            let t = w.targets();
            assert_eq!(t.len(), 5);
            for p in w.points().filter(|&p| w.get(p).is_on_path()) {
                assert!(
                    (14..=56).contains(&p.x) && (14..=56).contains(&p.y),
                    "{seed}: {p}"
                );
            }
            assert_eq!(w.path_level(), 150);
        }
        assert!(lengths.len() > 30, "varied paths: {lengths:?}");
    }
}
