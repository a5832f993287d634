//! Is there a cue in the first view for which way along the path the target
//! lies? An upper bound for any policy that makes its first choice from the
//! first 7 x 7 view, measured on a checked-in held-out set:
//! `cargo run --release -p pathsearch-benches --example direction_cue -- multi-corner 10000 [WINDOW]`.
//!
//! A start is *open* when its first view shows no target and the path leaves
//! the view through at least two border cells (*exits*); the *right* exit is
//! the one nearest the target along the path. On training worlds (seeds
//! `0..N` of the set's own generator, below the held-out range; up to 10
//! corner-route starts each, drawn as the held-out sets draw theirs) it counts,
//! for every first view (all 49 cells), which exit was the right one, and
//! for every set of exits alone (their places on the border: the absolute
//! directions the path takes). On the held-out set's open starts it then
//! scores three guesses: a fair coin among the exits (the expected share),
//! the exit set's majority (a prior on absolute directions) and the first
//! view's majority (falling back to the exit set's where the view was seen
//! fewer than 5 times in training). The view's majority is the best a
//! first-view policy can do on this world distribution, up to the estimate's
//! noise; a share near the coin's says the first view holds no cue.
use agent::scripted::path_distances_to_target;
use glam::IVec2;
use std::collections::BTreeMap;
use std::path::Path;
use worldgen::testset::{StartFilter, WorldSource};
use worldgen::{Cell, TestSet, World, WorldSpec};

/// A border cell of the window, relative to the start.
type Exit = (i32, i32);
/// How often each exit was the right one.
type Votes = BTreeMap<Exit, u32>;

/// Views seen fewer times than this in training fall back to the exit prior.
const MIN_COUNT: u32 = 5;

/// The first view of a start (49 cells, row by row: 0 background, 1 path,
/// 2 target) and, if it is open, its exits and the index of the right one.
struct Decision {
    view: Vec<u8>,
    exits: Vec<Exit>,
    right: usize,
}

fn decision(world: &World, dist: &[u32], p: IVec2, view: i32) -> Option<Decision> {
    let r = view / 2;
    let mut cells = Vec::with_capacity((view * view) as usize);
    let mut exits = Vec::new();
    for dy in -r..=r {
        for dx in -r..=r {
            let q = p + IVec2::new(dx, dy);
            let c = world.get(q);
            cells.push(match c {
                Cell::Background => 0,
                Cell::Path => 1,
                Cell::Target => 2,
            });
            if c == Cell::Target {
                return None;
            }
            let border = dx.abs() == r || dy.abs() == r;
            if border && c == Cell::Path && world.contains(q) {
                // a border cell the path continues from, out of the view
                let out = worldgen::geom::DIRS.iter().any(|&d| {
                    let o = q + d;
                    let inside = (o - p).abs().max_element() <= r;
                    !inside && world.get(o) != Cell::Background
                });
                if out && dist[world.index(q)] != u32::MAX {
                    exits.push((dx, dy));
                }
            }
        }
    }
    if exits.len() < 2 {
        return None;
    }
    let d = |&(dx, dy): &Exit| dist[world.index(p + IVec2::new(dx, dy))];
    let right = (0..exits.len()).min_by_key(|&i| (d(&exits[i]), i))?;
    Some(Decision {
        view: cells,
        exits,
        right,
    })
}

fn main() {
    let name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "multi-corner".into());
    let n_train: u64 = std::env::args()
        .nth(2)
        .and_then(|a| a.parse().ok())
        .unwrap_or(10_000);
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../datasets/sets");
    let set = TestSet::read(&dir.join(format!("{name}.json"))).expect("a checked-in set");
    let worlds = set.load_worlds(&dir).expect("its worlds");
    // the window the guess may use: the first view (the set's, 7) or, as a
    // bound for a policy that has looked around first, a wider one
    let view: i32 = std::env::args()
        .nth(3)
        .and_then(|a| a.parse().ok())
        .unwrap_or(set.view as i32);
    let WorldSource::Spec(spec) = &set.worlds[0].source else {
        panic!("a generated set");
    };
    let params = spec.params();
    // training: worlds of the same generator, seeds below the held-out range
    let train_worlds: Vec<(WorldSource, World)> = (0..n_train)
        .map(|seed| {
            let s = WorldSpec::new(spec.kind(), seed, &params).expect("a spec");
            let w = s.generate();
            (WorldSource::Spec(s), w)
        })
        .collect();
    let train_copy: Vec<World> = train_worlds.iter().map(|(_, w)| w.clone()).collect();
    let train = TestSet::from_worlds("train", "", train_worlds, StartFilter::Corner, Some(10))
        .expect("training starts");
    let mut by_view: BTreeMap<Vec<u8>, Votes> = BTreeMap::new();
    let mut by_exits: BTreeMap<Vec<Exit>, Votes> = BTreeMap::new();
    let dists: Vec<Vec<u32>> = train_copy.iter().map(path_distances_to_target).collect();
    let mut open_train = 0;
    for st in &train.starts {
        let w = &train_copy[st.world];
        if let Some(d) = decision(w, &dists[st.world], st.point(), view) {
            open_train += 1;
            let e = d.exits[d.right];
            *by_view.entry(d.view).or_default().entry(e).or_default() += 1;
            *by_exits.entry(d.exits).or_default().entry(e).or_default() += 1;
        }
    }
    let pick = |counts: Option<&Votes>, exits: &[Exit], min: u32| {
        let c = counts?;
        if c.values().sum::<u32>() < min {
            return None;
        }
        // the most often right exit among this start's, the first on ties
        exits
            .iter()
            .enumerate()
            .max_by_key(|&(i, e)| (c.get(e).copied().unwrap_or(0), std::cmp::Reverse(i)))
            .map(|(i, _)| i)
    };
    // the same guesses scored on the training starts themselves (in-sample: an
    // optimistic figure where views are rare)
    let mut in_sample = 0;
    for st in &train.starts {
        let w = &train_copy[st.world];
        if let Some(d) = decision(w, &dists[st.world], st.point(), view) {
            let v = pick(by_view.get(&d.view), &d.exits, 1).unwrap_or(0);
            in_sample += (v == d.right) as u32;
        }
    }
    let test_dists: Vec<Vec<u32>> = worlds.iter().map(path_distances_to_target).collect();
    let (mut open, mut coin, mut prior, mut first_view, mut seen) = (0, 0.0, 0, 0, 0);
    for st in &set.starts {
        let w = &worlds[st.world];
        let Some(d) = decision(w, &test_dists[st.world], st.point(), view) else {
            continue;
        };
        open += 1;
        coin += 1.0 / d.exits.len() as f64;
        let p = pick(by_exits.get(&d.exits), &d.exits, 1).unwrap_or(0);
        prior += (p == d.right) as u32;
        let v = match pick(by_view.get(&d.view), &d.exits, MIN_COUNT) {
            Some(v) => {
                seen += 1;
                v
            }
            None => p,
        };
        first_view += (v == d.right) as u32;
    }
    let share = |k: u32| k as f64 / open as f64;
    println!(
        "window {view} x {view}; training: {n_train} worlds, {} starts, {open_train} open, {} distinct open views; the view's majority on them (in-sample) {:.3}",
        train.starts.len(),
        by_view.len(),
        in_sample as f64 / open_train as f64
    );
    println!(
        "held-out set {name}: {} starts, {open} open",
        set.starts.len()
    );
    // a normal-approximation 95% interval over the open starts (treated as
    // independent; they come 10 to a world, so it is if anything too narrow)
    let ci = |k: u32| 1.96 * (share(k) * (1.0 - share(k)) / open as f64).sqrt();
    println!(
        "right first choice on the open starts: coin {:.3}, exit-set prior {:.3} (+- {:.3}), first-view majority {:.3} (+- {:.3}; {seen} of {open} views seen at least {MIN_COUNT} times in training)",
        coin / open as f64,
        share(prior),
        ci(prior),
        share(first_view),
        ci(first_view)
    );
}
