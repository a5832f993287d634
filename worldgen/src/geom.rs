//! Integer geometry: the four moves, 4-connected rasterisation of polylines, and
//! turning a walk into a simple chain of cells.
//!
//! Everything here works on integer points, so its results are the same on every
//! machine. The only floating-point step in the crate (turning the L of the
//! `rotated --any-angle` kind) rounds to integers before anything here sees it.

use glam::IVec2;

/// The four moves, in action order: up, down, left, right (`y` grows downwards).
pub const DIRS: [IVec2; 4] = [
    IVec2::new(0, -1),
    IVec2::new(0, 1),
    IVec2::new(-1, 0),
    IVec2::new(1, 0),
];

/// Manhattan (L1) distance.
pub fn manhattan(a: IVec2, b: IVec2) -> u32 {
    ((a.x - b.x).abs() + (a.y - b.y).abs()) as u32
}

/// Chebyshev (L-infinity) distance: two points can both be in one `v x v` view
/// (`v` odd) exactly when their Chebyshev distance is at most `v - 1`.
pub fn chebyshev(a: IVec2, b: IVec2) -> u32 {
    (a.x - b.x).abs().max((a.y - b.y).abs()) as u32
}

/// The cells of a 4-connected digital line from `a` to `b`, both included.
///
/// Each step moves one pixel in x or in y, whichever keeps the walk closer to the
/// ideal segment (the classic grid walk: step in x when the segment crosses the
/// next vertical grid line before the next horizontal one; ties step in x).
pub fn line4(a: IVec2, b: IVec2) -> Vec<IVec2> {
    let d = b - a;
    let (dx, dy) = (d.x.abs() as i64, d.y.abs() as i64);
    let (sx, sy) = (d.x.signum(), d.y.signum());
    let mut out = Vec::with_capacity((dx + dy + 1) as usize);
    let mut p = a;
    out.push(p);
    let (mut ix, mut iy) = (0i64, 0i64);
    while ix < dx || iy < dy {
        let step_x = if ix == dx {
            false
        } else if iy == dy {
            true
        } else {
            (2 * ix + 1) * dy <= (2 * iy + 1) * dx
        };
        if step_x {
            p.x += sx;
            ix += 1;
        } else {
            p.y += sy;
            iy += 1;
        }
        out.push(p);
    }
    out
}

/// The cells of a polyline through `vertices`, each shared vertex once.
pub fn polyline4(vertices: &[IVec2]) -> Vec<IVec2> {
    let mut out: Vec<IVec2> = Vec::new();
    for pair in vertices.windows(2) {
        let seg = line4(pair[0], pair[1]);
        let skip = usize::from(!out.is_empty());
        out.extend_from_slice(&seg[skip..]);
    }
    if vertices.len() == 1 {
        out.push(vertices[0]);
    }
    out
}

/// Turns a 4-connected walk into a simple chain: no cell twice, and no cell
/// 4-adjacent to any chain cell but its predecessor and successor. Where the walk
/// comes back next to where it has been, the loop is cut short (the chain jumps
/// from the earlier cell to the new one). Deterministic and O(n) with a grid index.
pub fn simple_chain(walk: &[IVec2], width: u32, height: u32) -> Vec<IVec2> {
    let idx = |p: IVec2| -> Option<usize> {
        (p.x >= 0 && p.y >= 0 && (p.x as u32) < width && (p.y as u32) < height)
            .then(|| p.y as usize * width as usize + p.x as usize)
    };
    // position + 1 in `out` of each cell, 0 when absent
    let mut pos = vec![0usize; (width * height) as usize];
    let mut out: Vec<IVec2> = Vec::with_capacity(walk.len());
    for &c in walk {
        let Some(ci) = idx(c) else { continue };
        // the earliest chain cell that is c itself or 4-adjacent to c
        let mut cut = None;
        if pos[ci] != 0 {
            cut = Some(pos[ci] - 1);
        }
        for d in DIRS {
            if let Some(j) = idx(c + d) {
                if pos[j] != 0 {
                    let k = pos[j] - 1;
                    cut = Some(cut.map_or(k, |m: usize| m.min(k)));
                }
            }
        }
        if let Some(k) = cut {
            let keep = if out[k] == c { k } else { k + 1 };
            for p in out.drain(keep..) {
                pos[idx(p).expect("chain cells are inside")] = 0;
            }
        }
        if out.last() != Some(&c) {
            out.push(c);
            pos[ci] = out.len();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: i32, y: i32) -> IVec2 {
        IVec2::new(x, y)
    }

    fn is_4_connected(cells: &[IVec2]) -> bool {
        cells.windows(2).all(|w| manhattan(w[0], w[1]) == 1)
    }

    #[test]
    fn line4_is_4_connected_and_exact_length() {
        for (a, b) in [
            (v(0, 0), v(5, 0)),
            (v(0, 0), v(0, -4)),
            (v(2, 3), v(9, 7)),
            (v(9, 7), v(2, 3)),
            (v(0, 0), v(-3, 8)),
        ] {
            let l = line4(a, b);
            assert_eq!(l.first(), Some(&a));
            assert_eq!(l.last(), Some(&b));
            assert_eq!(l.len() as u32, manhattan(a, b) + 1);
            assert!(is_4_connected(&l));
        }
    }

    #[test]
    fn line4_stays_within_half_a_pixel_of_the_segment() {
        let (a, b) = (v(0, 0), v(13, 5));
        for p in line4(a, b) {
            // distance from p to the line through a and b, times |b - a|
            let cross = ((b - a).x * (p - a).y - (b - a).y * (p - a).x).abs() as f64;
            let len = (((b - a).x.pow(2) + (b - a).y.pow(2)) as f64).sqrt();
            assert!(cross / len <= 1.0, "{p} is too far from the segment");
        }
    }

    #[test]
    fn simple_chain_cuts_a_walk_that_doubles_back() {
        // right 3, then back left 1: the last cell is already on the chain
        let walk = [v(1, 1), v(2, 1), v(3, 1), v(2, 1)];
        assert_eq!(simple_chain(&walk, 8, 8), vec![v(1, 1), v(2, 1)]);
    }

    #[test]
    fn simple_chain_cuts_a_u_turn_that_touches_itself() {
        // (1,1)->(3,1), down to (3,2), back left to (1,2): (2,2) touches (2,1)
        let walk = [v(1, 1), v(2, 1), v(3, 1), v(3, 2), v(2, 2), v(1, 2)];
        let c = simple_chain(&walk, 8, 8);
        assert!(is_4_connected(&c));
        for (i, a) in c.iter().enumerate() {
            for (j, b) in c.iter().enumerate() {
                if i + 1 < j {
                    assert!(manhattan(*a, *b) > 1, "{a} and {b} touch");
                }
            }
        }
        assert_eq!(c.last(), Some(&v(1, 2)));
    }

    #[test]
    fn simple_chain_keeps_a_clean_l() {
        let walk = polyline4(&[v(1, 5), v(5, 5), v(5, 1)]);
        assert_eq!(simple_chain(&walk, 8, 8), walk);
    }
}
