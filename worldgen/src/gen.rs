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
use crate::spec::{Kind, TargetShape, WorldSpec, STATIC_SIZE};
use crate::world::World;
use glam::{DVec2, IVec2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Pixels kept free between the path and the border.
pub const MARGIN: i32 = 3;
/// Number of consecutive path pixels the target covers, for both shapes: the
/// line is these 3 pixels, the plus is centred on the middle one.
pub const TARGET_SPAN: usize = 3;
/// Smallest Chebyshev distance between two segments of a multi-corner path that are
/// not neighbours along it. It equals the view size, so one 7 x 7 view never shows
/// two such segments. It also makes every inner segment at least this long.
pub const GAP: i32 = 7;
/// Shortest first and last segment of a multi-corner path, in moves.
pub const END_MIN: i32 = 5;
/// Shortest leg of a one-corner path, in moves.
pub const LEG_MIN: i32 = 10;
/// Smallest width or height for `one-corner`.
pub const ONE_CORNER_MIN_SIZE: u32 = (2 * MARGIN + LEG_MIN + 1) as u32;
/// Smallest width or height for `multi-corner`.
pub const MULTI_CORNER_MIN_SIZE: u32 = (2 * MARGIN + 2 * GAP + 1) as u32;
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

fn rng_for(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// The largest number of corners a `multi-corner` spec may ask for on a `w` x `h`
/// map: the corners of the serpentine fallback, which always fits.
pub fn max_corners(w: u32, h: u32) -> u32 {
    let long = w.max(h) as i32;
    let columns = (long - 1 - 2 * MARGIN) / GAP + 1;
    (2 * (columns - 1)).max(0) as u32
}

pub(crate) fn generate(spec: &WorldSpec) -> World {
    let (w, h) = spec.size();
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
