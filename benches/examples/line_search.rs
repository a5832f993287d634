//! How much could a searcher without the map save by the order in which it
//! searches the two ways along the path? A bound in one dimension, on a
//! checked-in held-out set:
//! `cargo run --release -p pathsearch-benches --example line_search -- multi-corner 20000`.
//!
//! Each start is cut down to the path as a line: the start's nearest chain
//! cell, the chain's lengths on either side (`left`, `right`, in cells) and the
//! target's side and distance along the chain (to its nearest cell). A searcher
//! on the line moves one cell a step and sees [`RADIUS`] cells either way (the
//! 7 x 7 view looking along a straight path). It has seen an end of the line
//! once its view reaches the background past the end cell, and it finishes on
//! reaching the target (seen [`RADIUS`] cells ahead). The line keeps what the
//! choice of a way costs and drops what the two dimensions add (the bends a
//! view takes in early, the cells beside the path).
//!
//! Three searchers are scored on the line, with the mean steps and their
//! ratio to the oracle's (the distance along the chain):
//! * `commit`: a fair coin for the first way, on to that end, then back
//!   (what `frontier` does; its expectation over the coin);
//! * `bayes`: the best searcher without the map. It knows what the line lets
//!   any searcher know (how far each way it has seen, that it has not seen an
//!   end or the target) and the generators' prior, estimated from the starts
//!   of `N` training worlds (seeds `0..N` of the set's own generator, up to 10
//!   corner-route starts each, drawn as the held-out sets draw theirs): a
//!   dynamic programme over the stretch seen (`l` cells left, `r` right,
//!   standing at one end) chooses at each step to widen the stretch at the end
//!   it stands at or to cross to the other, minimising the expected steps
//!   (a zigzag is allowed, and is taken where the prior pays for it);
//! * `oracle`: the distance.
//!
//! On the training starts `bayes` is optimal by construction (the programme's
//! value is asserted to equal its walk's mean); on the held-out set it is the
//! same policy, so the two figures bracket what the prior can buy. Its
//! saving over `commit` is the most a searcher without the map could gain by
//! the order of its search on this line, the first guess of the way included.
mod sets;

use std::process::ExitCode;
use worldgen::testset::{StartFilter, WorldSource};
use worldgen::{Layout, TestSet, World, WorldSpec};

/// How far the view reaches along a straight path, in cells (a 7 x 7 view).
const RADIUS: u32 = 3;

/// A start as the line sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct LineStart {
    /// Chain cells to the left of the start's cell (the start's lower indices).
    left: u32,
    /// Chain cells to the right.
    right: u32,
    /// Whether the target lies to the left.
    target_left: bool,
    /// Cells along the chain from the start's cell to the target's nearest.
    distance: u32,
}

impl LineStart {
    /// How far the stretch seen must reach on a side of `len` cells before the
    /// end of that side is seen (the background past its last cell).
    fn end_seen_at(len: u32) -> u32 {
        (len + 1).saturating_sub(RADIUS)
    }
    /// The side's length and whether the target is on it.
    fn side(&self, left: bool) -> (u32, bool) {
        if left {
            (self.left, self.target_left)
        } else {
            (self.right, !self.target_left)
        }
    }
    /// The steps of a searcher that needs no choice: the target in the first
    /// view, or an end in it (it goes the other way, the target's).
    fn forced(&self) -> Option<u32> {
        let ends = Self::end_seen_at(self.left) == 0 || Self::end_seen_at(self.right) == 0;
        (self.distance <= RADIUS || ends).then_some(self.distance)
    }
}

/// A world's starts on the line. Fails on a world the line cannot model (no
/// chain, or no target on it).
fn line_starts(world: &World, points: &[glam::IVec2]) -> Result<Vec<LineStart>, String> {
    let layout = Layout::from_world(world).map_err(|e| e.to_string())?;
    let (Some(&lo), Some(&hi)) = (layout.targets.first(), layout.targets.last()) else {
        return Err("a world without a target on its path".into());
    };
    Ok(points
        .iter()
        .map(|&p| {
            let s = layout.nearest_index(p);
            let last = layout.chain.len() - 1;
            let (target_left, distance) = if hi < s {
                (true, s - hi)
            } else if lo > s {
                (false, lo - s)
            } else {
                (false, 0)
            };
            LineStart {
                left: s as u32,
                right: (last - s) as u32,
                target_left,
                distance: distance as u32,
            }
        })
        .collect())
}

/// The best searcher without the map for a prior (see the module doc): at
/// each stretch seen, `l` left and `r` right, standing at the left end
/// (`at_left`) or the right, whether to cross.
struct Bayes {
    /// Rows `0..=max_l`, columns `0..=max_r`.
    max_l: usize,
    max_r: usize,
    /// `cross[(l * (max_r + 1) + r) * 2 + at_left]`.
    cross: Vec<bool>,
    /// The programme's value: the summed steps of the prior's open starts.
    total: f64,
    /// How many open starts the prior has.
    open: usize,
}

impl Bayes {
    fn solve(prior: &[LineStart]) -> Bayes {
        let open: Vec<&LineStart> = prior.iter().filter(|s| s.forced().is_none()).collect();
        let max_l = open.iter().map(|s| s.left).max().unwrap_or(0) as usize + 1;
        let max_r = open.iter().map(|s| s.right).max().unwrap_or(0) as usize + 1;
        let cols = max_r + 1;
        let mut cross = vec![false; (max_l + 1) * cols * 2];
        // value[r][at_left] of row l + 1, then of row l
        let mut below = vec![[0.0f64; 2]; cols + 1];
        let mut row = vec![[0.0f64; 2]; cols + 1];
        for l in (0..=max_l).rev() {
            let l32 = l as u32;
            // the starts consistent with having seen l cells left (no end, no
            // target there), by the last r at which they are still open
            let (mut hist, mut found_l, mut end_l, mut end_l_d) = (
                vec![0f64; cols + 1],
                vec![0f64; cols + 1],
                vec![0f64; cols + 1],
                vec![0f64; cols + 1],
            );
            let (mut found_r, mut end_r, mut end_r_d) = (
                vec![0f64; cols + 1],
                vec![0f64; cols + 1],
                vec![0f64; cols + 1],
            );
            for s in &open {
                let end_unseen = LineStart::end_seen_at(s.left) > l32;
                let target_unseen = !s.target_left || s.distance > l32 + RADIUS;
                if !(end_unseen && target_unseen) {
                    continue;
                }
                // open while r < end_seen_at(right) and (left target or d > r + RADIUS)
                let r_end = LineStart::end_seen_at(s.right);
                let r_last = if s.target_left {
                    r_end - 1
                } else {
                    (s.distance - RADIUS - 1).min(r_end - 1)
                } as usize;
                hist[r_last] += 1.0;
                if s.target_left && s.distance == l32 + 1 + RADIUS {
                    found_l[r_last] += 1.0;
                }
                if LineStart::end_seen_at(s.left) == l32 + 1 {
                    end_l[r_last] += 1.0;
                    end_l_d[r_last] += s.distance as f64;
                }
                // widening right from r_last resolves it: found or the end
                if s.target_left {
                    end_r[r_last] += 1.0;
                    end_r_d[r_last] += s.distance as f64;
                } else {
                    found_r[r_last] += 1.0;
                }
            }
            // suffix sums over r for what widening left resolves
            let mut count = 0.0;
            let (mut fl, mut el, mut eld) = (0.0, 0.0, 0.0);
            for r in (0..=max_r).rev() {
                count += hist[r];
                fl += found_l[r];
                el += end_l[r];
                eld += end_l_d[r];
                if count == 0.0 {
                    row[r] = [0.0, 0.0];
                    continue;
                }
                let (lf, rf) = ((l + 1) as f64, (r + 1) as f64);
                // one step left: everyone pays it; the found walk RADIUS more,
                // the ends seen walk back across to the target
                let widen_l = count + RADIUS as f64 * fl + el * lf + eld + below[r][1];
                let widen_r =
                    count + RADIUS as f64 * found_r[r] + end_r[r] * rf + end_r_d[r] + row[r + 1][0];
                let across = count * (l + r) as f64;
                let at = |left: usize| (l * cols + r) * 2 + left;
                // standing left: widen left, or cross and widen right
                let (stay, go) = (widen_l, across + widen_r);
                cross[at(1)] = go < stay;
                row[r][1] = stay.min(go);
                let (stay, go) = (widen_r, across + widen_l);
                cross[at(0)] = go < stay;
                row[r][0] = stay.min(go);
            }
            std::mem::swap(&mut below, &mut row);
        }
        Bayes {
            max_l,
            max_r,
            cross,
            // at the start both ends are the same cell: standing left or right
            total: below[0][1],
            open: open.len(),
        }
    }

    fn crosses(&self, l: u32, r: u32, at_left: bool) -> bool {
        let (l, r) = (l as usize, r as usize);
        if l > self.max_l || r > self.max_r {
            return false;
        }
        self.cross[(l * (self.max_r + 1) + r) * 2 + at_left as usize]
    }
}

/// The steps of a walk on the line that widens the stretch at the end it
/// stands at unless `cross(l, r, at_left)` says to cross, from the left end.
fn walk(s: &LineStart, cross: impl Fn(u32, u32, bool) -> bool) -> u32 {
    if let Some(d) = s.forced() {
        return d;
    }
    let (mut l, mut r, mut at_left, mut steps) = (0u32, 0u32, true, 0u32);
    loop {
        if cross(l, r, at_left) {
            steps += l + r;
            at_left = !at_left;
        }
        let ext = if at_left { &mut l } else { &mut r };
        *ext += 1;
        steps += 1;
        let (len, target_here) = s.side(at_left);
        if target_here && s.distance <= *ext + RADIUS {
            return steps + (s.distance - *ext);
        }
        if LineStart::end_seen_at(len) <= *ext {
            // the target is the other way, beyond what was seen there
            return steps + *ext + s.distance;
        }
    }
}

/// `commit`'s expected steps: the mean over the coin's two first ways.
fn commit(s: &LineStart) -> f64 {
    let first = walk(s, |_, _, _| false) as f64;
    let other = walk(s, |l, r, at_left| at_left && l == 0 && r == 0) as f64;
    (first + other) / 2.0
}

/// Summed steps of `commit`, `bayes` and the oracle over some starts (a
/// world's, or a whole set's), walked once.
#[derive(Clone, Copy, Debug, Default)]
struct Tally {
    starts: usize,
    /// Starts with neither the target nor an end in the first view.
    open: usize,
    commit: f64,
    bayes: f64,
    /// `bayes`'s steps on the open starts alone (the programme's value).
    bayes_open: f64,
    oracle: f64,
}

impl Tally {
    fn of(starts: &[LineStart], bayes: &Bayes) -> Tally {
        let mut t = Tally::default();
        for s in starts {
            let b = walk(s, |l, r, a| bayes.crosses(l, r, a)) as f64;
            t.starts += 1;
            t.commit += commit(s);
            t.bayes += b;
            t.oracle += s.distance as f64;
            if s.forced().is_none() {
                t.open += 1;
                t.bayes_open += b;
            }
        }
        t
    }

    fn sum(tallies: &[Tally]) -> Tally {
        tallies.iter().fold(Tally::default(), |a, t| Tally {
            starts: a.starts + t.starts,
            open: a.open + t.open,
            commit: a.commit + t.commit,
            bayes: a.bayes + t.bayes,
            bayes_open: a.bayes_open + t.bayes_open,
            oracle: a.oracle + t.oracle,
        })
    }

    /// The line's figures: starts, open ones, mean steps and their ratios to
    /// the oracle's, and `bayes`'s saving over `commit`.
    fn describe(&self) -> String {
        let n = self.starts as f64;
        let (c, b, o) = (self.commit / n, self.bayes / n, self.oracle / n);
        format!(
            "{} starts, {} open; steps commit {c:.2} ({:.3}x oracle), bayes {b:.2} ({:.3}x), oracle {o:.2}; bayes saves {:.2}%",
            self.starts,
            self.open,
            c / o,
            b / o,
            100.0 * (1.0 - b / c)
        )
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("line_search: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), String> {
    let name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "multi-corner".into());
    let n_train: u64 = match std::env::args().nth(2) {
        None => 20_000,
        Some(a) => a
            .parse()
            .map_err(|_| format!("training worlds {a:?}: give a whole number, such as 20000"))?,
    };
    let (set, worlds) = sets::read_set(&name)?;
    let WorldSource::Spec(spec) = &set.worlds[0].source else {
        return Err(format!(
            "set {name} is not generated: the prior needs its generator"
        ));
    };
    let train: Vec<LineStart> = training_starts(spec, 0..n_train)?.concat();
    let bayes = Bayes::solve(&train);
    let t = Tally::of(&train, &bayes);
    // the walk of the programme's policy costs what the programme says
    assert!(
        (t.bayes_open - bayes.total).abs() <= 1e-6 * bayes.total.max(1.0),
        "the programme's value {} against its walk's {}",
        bayes.total,
        t.bayes_open
    );
    assert_eq!(t.open, bayes.open);
    println!(
        "training (the prior, in-sample): {n_train} worlds, {}",
        t.describe()
    );
    // the same policy on as many fresh worlds of the generator: what it buys
    // out of sample, with a 95% interval over worlds
    let fresh: Vec<Tally> = training_starts(spec, n_train..2 * n_train)?
        .iter()
        .map(|w| Tally::of(w, &bayes))
        .collect();
    let (lo, hi) = saving_interval(&fresh);
    println!(
        "fresh worlds (seeds {n_train}..{}, out of sample): {} [{lo:.2}, {hi:.2}]",
        2 * n_train,
        Tally::sum(&fresh).describe()
    );
    let mut held = Vec::new();
    for (wi, world) in worlds.iter().enumerate() {
        let points: Vec<glam::IVec2> = set
            .starts
            .iter()
            .filter(|s| s.world == wi)
            .map(|s| s.point())
            .collect();
        let starts =
            line_starts(world, &points).map_err(|e| format!("set {name}, world {wi}: {e}"))?;
        held.push(Tally::of(&starts, &bayes));
    }
    let (lo, hi) = saving_interval(&held);
    println!(
        "held-out set {name}: {} [{lo:.2}, {hi:.2}]",
        Tally::sum(&held).describe()
    );
    Ok(())
}

/// A 95% interval of `bayes`'s saving over `commit`, in percent, over the
/// worlds of `by_world` (each world's tally): a normal approximation over
/// the worlds (the ratio's delta method).
fn saving_interval(by_world: &[Tally]) -> (f64, f64) {
    let groups: Vec<(f64, f64)> = by_world.iter().map(|t| (t.commit, t.bayes)).collect();
    let n = groups.len() as f64;
    let mc = groups.iter().map(|g| g.0).sum::<f64>() / n;
    let mb = groups.iter().map(|g| g.1).sum::<f64>() / n;
    let ratio = mb / mc;
    // residuals of the ratio estimator
    let var = groups
        .iter()
        .map(|&(c, b)| (b - ratio * c).powi(2))
        .sum::<f64>()
        / (n - 1.0)
        / (n * mc * mc);
    let half = 1.96 * var.sqrt();
    (100.0 * (1.0 - ratio - half), 100.0 * (1.0 - ratio + half))
}

/// The line starts of seeds `seeds` of the set's generator (below the
/// held-out range), up to 10 corner-route starts each, drawn as the held-out
/// sets are; one list a world.
fn training_starts(
    spec: &WorldSpec,
    seeds: std::ops::Range<u64>,
) -> Result<Vec<Vec<LineStart>>, String> {
    let params = spec.params();
    let mut out = Vec::new();
    for seed in seeds {
        let s = WorldSpec::new(spec.kind(), seed, &params).map_err(|e| e.to_string())?;
        let w = s.generate();
        let one = TestSet::from_worlds(
            "train",
            "",
            vec![(WorldSource::Spec(s), w.clone())],
            StartFilter::Corner,
            Some(10),
        )
        .map_err(|e| e.to_string())?;
        let points: Vec<glam::IVec2> = one.starts.iter().map(|s| s.point()).collect();
        out.push(line_starts(&w, &points).map_err(|e| format!("training seed {seed}: {e}"))?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn start(left: u32, right: u32, target_left: bool, distance: u32) -> LineStart {
        LineStart {
            left,
            right,
            target_left,
            distance,
        }
    }

    fn check_walk(s: LineStart, first_left: bool, expected: u32) {
        let got = walk(&s, |l, r, a| !first_left && a && l == 0 && r == 0);
        assert_eq!(got, expected, "{s:?}, first way left: {first_left}");
    }

    #[test]
    fn a_committed_walk_goes_on_until_it_sees_the_end_then_back() {
        // the target 10 cells right: found at once going right
        check_walk(start(20, 30, false, 10), false, 10);
        // going left first: the left end (20 cells) is seen at 18 cells
        // walked (the background past it 3 further), then 18 back and 10 on
        check_walk(start(20, 30, false, 10), true, 18 + 18 + 10);
        // an end in the first view: no choice, straight to the target
        check_walk(start(1, 30, false, 10), true, 10);
        // the target in the first view
        check_walk(start(20, 30, true, 3), false, 3);
    }

    #[test]
    fn a_prior_with_every_target_one_way_goes_that_way_at_once() {
        let prior: Vec<LineStart> = (10..40).map(|d| start(50, 60, true, d)).collect();
        let bayes = Bayes::solve(&prior);
        for s in &prior {
            assert_eq!(
                walk(s, |l, r, a| bayes.crosses(l, r, a)),
                s.distance,
                "{s:?}"
            );
        }
        assert_eq!(
            bayes.total,
            prior.iter().map(|s| s.distance as f64).sum::<f64>()
        );
    }

    #[test]
    fn the_programme_is_at_least_as_good_as_committing_and_its_value_is_its_walk() {
        // a prior where the near cells hold most targets on both sides: it
        // pays to look a little each way before committing
        let mut prior = Vec::new();
        for d in 4..12 {
            for (l, r) in [(40, 80), (80, 40), (60, 60)] {
                prior.push(start(l, r, true, d));
                prior.push(start(l, r, false, d));
            }
        }
        prior.push(start(40, 80, false, 70));
        let bayes = Bayes::solve(&prior);
        let walked: f64 = prior
            .iter()
            .map(|s| walk(s, |l, r, a| bayes.crosses(l, r, a)) as f64)
            .sum();
        assert_eq!(walked, bayes.total);
        let committed: f64 = prior.iter().map(commit).sum();
        assert!(walked < committed, "{walked} against {committed}");
    }
}
