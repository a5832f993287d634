//! How much of the scripted follower's distance from the oracle is its guess of
//! which way along the path the target lies, on a checked-in held-out set:
//! `cargo run --release -p pathsearch-benches --example direction -- multi-corner 20`
//! (or a set file, `-- path/to/set.json 20`).
//!
//! For every start it runs `oracle`, `guided` (the follower told the direction)
//! and `follow` (which guesses, seeds `0..N`), and splits the follower's
//! episodes into those that went the right way and those that walked away from
//! the target along the path first (some position's nearest path cell is
//! farther from the target, along the path, than the start's, by more than
//! [`SLACK`] moves). A start is *forced* when the follower went the right way
//! on every seed (its view leaves one way open: it stands at a path end, say).
//! From the means it prints the share of right guesses a follower would need on
//! the other starts for its mean steps to reach 2x the oracle's, and splits
//! the episodes of `frontier` (the same view and own track, cheaper turning
//! back), `frontier-sweep`, `planner` and `planner-sweep` (the map readers)
//! the same way on those starts. For each of them, and for the checkpoints
//! below, one more line splits the wrong-way-first episodes into legs: the
//! walk away (to the farthest place along the path it reached), the walk back
//! to the start's place on the path, and the rest, with how far short of the
//! path's end on that side it turned; for `frontier` and the checkpoints,
//! another gives the share of each leg's moves that `frontier` would make,
//! told the same views and moves (the imitation's teacher). It also scores `frontier`,
//! `frontier-sweep`, `planner` (the map reader) and `planner-sweep` under the
//! protocol's exploration: a uniformly random move instead of their own with
//! probability 0.1, of which they are told, so that their tracks stay true;
//! and `oracle` the same way, what the exploration alone costs. Each line
//! says how the failed episodes ended (off the map, or at the step limit).
//!
//! With a folder of checkpoints (`bench-suite run --checkpoints`) and an
//! exploration probability as third and fourth arguments, it also scores each
//! seed's last checkpoint on the set (evaluation seed = the run seed, as `run`
//! scores) and splits its successful episodes the same way, on the open starts.
use agent::planner::{PathMap, PlannerPolicy};
use agent::scripted::{
    path_distances_to_target, ExploringFrontier, ExploringOracle, ExploringPlanner, FrontierPolicy,
    OraclePolicy, Scripted,
};
use agent::{Checkpoint, Config, EvalEpisode, Evaluation, Evaluator, PolicyStart};
use pathsearch_stats::{SetScore, SetSummary};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::ExitCode;
use worldgen::{TestSet, World};

/// How far a wrong-way walk must go (moves along the path, past the start's
/// own place on it) before it counts as one: corners make the nearest path cell
/// of a cell beside the path ambiguous by a move or two.
const SLACK: u32 = 3;

/// Prints the success and the steps of the successful episodes (and their
/// ratio to the oracle's `oracle`) of a searcher under the protocol's
/// exploration, over evaluation seeds `0..seeds` (`run` scores one seed).
fn print_exploring(name: &str, seeds: u64, oracle: f64, mut run: impl FnMut(u64) -> Evaluation) {
    let (mut ok, mut ok_steps, mut total) = (0usize, 0.0, 0usize);
    let (mut off_map, mut time_limit) = (0usize, 0usize);
    for seed in 0..seeds {
        for ep in &run(seed).episodes {
            total += 1;
            if ep.success {
                ok += 1;
                ok_steps += ep.steps as f64;
            }
            match ep.outcome {
                worldgen::task::Outcome::OutOfBounds => off_map += 1,
                worldgen::task::Outcome::TimeLimit => time_limit += 1,
                _ => {}
            }
        }
    }
    println!(
        "{name} with epsilon 0.1: success {:.3}, steps (successful) {:.1} ({:.2}x oracle); \
         failed: {off_map} off the map, {time_limit} at the step limit",
        ok as f64 / total as f64,
        ok_steps / ok as f64,
        ok_steps / ok as f64 / oracle
    );
}

/// Every cell labelled with the along-the-path distance (`dist`) of its
/// nearest path or target cell: a breadth-first search from all of them at
/// once, seeded in order of their label, so that of equally near ones the
/// nearer to the target wins.
fn projected(world: &World, dist: &[u32]) -> Vec<u32> {
    let mut label = vec![u32::MAX; dist.len()];
    let mut sources: Vec<usize> = (0..dist.len()).filter(|&i| dist[i] != u32::MAX).collect();
    sources.sort_by_key(|&i| (dist[i], i));
    let mut queue = std::collections::VecDeque::new();
    for i in sources {
        label[i] = dist[i];
        queue.push_back(world.point(i));
    }
    while let Some(p) = queue.pop_front() {
        let l = label[world.index(p)];
        for d in worldgen::geom::DIRS {
            let q = p + d;
            if world.contains(q) && label[world.index(q)] == u32::MAX {
                label[world.index(q)] = l;
                queue.push_back(q);
            }
        }
    }
    label
}

/// Did the episode walk away from the target along the path: is the
/// along-the-path distance of the path cell nearest some position more than
/// [`SLACK`] above that of the start's? (Projecting every position onto the
/// path counts a walk beside the path the same as one on it.)
fn walked_away(ep: &EvalEpisode, worlds: &[World], label: &[Vec<u32>]) -> bool {
    let w = &worlds[ep.world];
    let l = &label[ep.world];
    let at = |(x, y): (i32, i32)| {
        let p = glam::IVec2::new(x, y);
        w.contains(p).then(|| l[w.index(p)])
    };
    let Some(d0) = at(ep.path[0]) else {
        return false;
    };
    ep.path
        .iter()
        .filter_map(|&p| at(p))
        .any(|d| d > d0.saturating_add(SLACK))
}

/// Along-the-path distance (to the target) of the end of the path on the
/// start's side: from the path cell nearest the start among those of its label,
/// the chain of path cells one move farther each, to its last. On path cells
/// `label` is the along-the-path distance itself.
fn arm_end(world: &World, label: &[u32], start: glam::IVec2) -> Option<u32> {
    let d0 = label[world.index(start)];
    let path = |q: glam::IVec2| world.contains(q) && world.get(q) == worldgen::Cell::Path;
    let mut at = (0..label.len())
        .map(|i| world.point(i))
        .filter(|&q| path(q) && label[world.index(q)] == d0)
        .min_by_key(|&q| ((q - start).abs().element_sum(), world.index(q)))?;
    loop {
        let d = label[world.index(at)];
        let next = worldgen::geom::DIRS
            .iter()
            .map(|&dir| at + dir)
            .find(|&q| path(q) && label[world.index(q)] == d + 1);
        match next {
            Some(q) => at = q,
            None => return Some(d),
        }
    }
}

/// The along-the-path label of each position of `ep` (`None` off the map),
/// and the episode's split into legs: its turning point (the first position
/// with the episode's largest label) and the first later position labelled as
/// the start or nearer the target (the last position if none is).
fn legs_of(ep: &EvalEpisode, w: &World, label: &[u32]) -> (Vec<Option<u32>>, usize, usize) {
    let l: Vec<Option<u32>> = ep
        .path
        .iter()
        .map(|&(x, y)| {
            let p = glam::IVec2::new(x, y);
            w.contains(p).then(|| label[w.index(p)])
        })
        .collect();
    let dm = l.iter().flatten().copied().max();
    let turn = l.iter().position(|&d| d == dm).unwrap_or(0);
    let back = (turn..l.len())
        .find(|&t| matches!((l[t], l[0]), (Some(d), Some(d0)) if d <= d0))
        .unwrap_or(l.len() - 1);
    (l, turn, back)
}

/// Where a wrong-way-first episode spends its steps, summed over episodes:
/// walking away (up to its first position whose along-the-path label is the
/// episode's largest), walking back (to its first later position labelled as
/// the start or nearer the target) and the rest (from there to the target),
/// and how far short of the path's end on that side it turned.
#[derive(Default)]
struct Legs {
    /// Episodes added.
    n: usize,
    /// Moves along the path between the turning point and the path's end.
    short: f64,
    /// Moves along the path walked away (the turning point's label above the start's).
    reach: f64,
    /// Moves of a straight walk (Manhattan distance) from the turning point
    /// back to the start.
    straight: f64,
    /// Steps walking away, back and on.
    away: f64,
    back: f64,
    on: f64,
}

impl Legs {
    /// Adds a wrong-way-first episode `ep` of a start whose side of the path
    /// ends at along-the-path distance `end`.
    fn add(&mut self, ep: &EvalEpisode, w: &World, label: &[u32], end: u32) {
        let (l, turn, back) = legs_of(ep, w, label);
        let (Some(d0), Some(dm)) = (l[0], l[turn]) else {
            return;
        };
        self.n += 1;
        self.short += end.saturating_sub(dm) as f64;
        self.reach += (dm - d0) as f64;
        let (p, q) = (ep.path[turn], ep.path[0]);
        self.straight += ((p.0 - q.0).abs() + (p.1 - q.1).abs()) as f64;
        self.away += turn as f64;
        self.back += (back - turn) as f64;
        self.on += (ep.steps as usize - back) as f64;
    }

    /// One line of means.
    fn print(&self, name: &str) {
        let k = self.n as f64;
        println!(
            "{name:<21} wrong-way episodes {}: turned {:.1} moves short of the path's end, \
             after {:.1} moves along it ({:.1} straight back to the start); steps away {:.1}, \
             back to the start's place {:.1}, on to the target {:.1}",
            self.n,
            self.short / k,
            self.reach / k,
            self.straight / k,
            self.away / k,
            self.back / k,
            self.on / k
        );
    }
}

/// How often an agent's moves are ones `frontier` would make, told the same
/// views and moves (as the imitation's teacher is): a move agrees when any of
/// [`TIE_DRAWS`] teachers with their own tie streams makes it, since equally
/// good moves are drawn at random. Counted by leg of the wrong-way-first
/// episodes (as [`Legs`] splits them) and, on the way back, by whether the
/// view shows any path; and over the right-way episodes.
#[derive(Default)]
struct Agreement {
    /// (agreeing moves, moves) per part: away, back with the path in view,
    /// back with an empty view, on, right-way episodes.
    parts: [(usize, usize); 5],
}

/// Teachers per replayed episode, each with its own tie stream.
const TIE_DRAWS: u64 = 4;

impl Agreement {
    /// Replays `ep` (on `world`, under the task rules `env`) through the
    /// teachers; `wrong` says whether it went the wrong way first.
    fn add(
        &mut self,
        ep: &EvalEpisode,
        world: &World,
        env: worldgen::task::EnvConfig,
        label: &[u32],
        wrong: bool,
    ) -> Result<(), String> {
        use agent::Policy;
        let mut e = worldgen::task::Env::new(world, env).map_err(|e| e.to_string())?;
        let start = glam::IVec2::new(ep.start.0, ep.start.1);
        let mut obs = e.reset(start).map_err(|e| e.to_string())?.to_vec();
        let mut teachers: Vec<FrontierPolicy> = (0..TIE_DRAWS)
            .map(|k| FrontierPolicy::new(env.view, agent::rng::stream(k, 1 << 41)))
            .collect();
        let (_, turn, back) = legs_of(ep, world, label);
        for (t, &taken) in ep.actions.iter().enumerate() {
            let mut labels = Vec::with_capacity(teachers.len());
            for teacher in &mut teachers {
                let a = if t == 0 {
                    teacher.begin_episode(&obs)
                } else {
                    teacher.step(0.0, &obs)
                }
                .map_err(|e| e.to_string())?;
                teacher.took(a, taken);
                labels.push(a);
            }
            let part = if !wrong {
                4
            } else if t < turn {
                0
            } else if t < back {
                if obs.iter().any(|&v| v > 0.0) {
                    1
                } else {
                    2
                }
            } else {
                3
            };
            self.parts[part].0 += labels.contains(&taken) as usize;
            self.parts[part].1 += 1;
            e.step(taken);
            obs = e.observation().to_vec();
        }
        Ok(())
    }

    /// One line of shares.
    fn print(&self, name: &str) {
        let f = |(a, n): (usize, usize)| format!("{:.3} of {n}", a as f64 / n as f64);
        let p = &self.parts;
        println!(
            "{name:<21} moves `frontier` would make: wrong-way episodes away {}, back with the path in view {}, \
             back with an empty view {}, on {}; right-way episodes {}",
            f(p[0]),
            f(p[1]),
            f(p[2]),
            f(p[3]),
            f(p[4])
        );
    }
}

/// A model of a blind path follower that turns back after `t` moves along the
/// path if it has seen neither the target nor the path's end: each start is
/// `off` moves from its nearest path cell, which lies `a` moves from the target
/// along the path and `b` from the path's other end. The view shows `r` cells
/// ahead, so the target is in sight at `a - r` and the end at `b - r`. With a
/// fair coin for the first way (none better was found), the expected moves of
/// a start are `off + (right + wrong) / 2`, where going the right way first
/// costs `a` if `a - r <= t` and else `2t + 2(b - r) + a`, and going the wrong
/// way first costs `2(b - r) + a` if `b - r <= t` and else `2t + a`; a start
/// that sees the path's end (`b <= r`) knows the way (`off + a`). It prints the
/// model's mean against `t` and its best fixed `t`, chosen here on the test set
/// itself (so an optimistic figure for the rule, not a trained result).
fn turnaround(set: &TestSet, worlds: &[World], oracle: f64) {
    let r = (set.view / 2) as f64;
    let mut starts = Vec::new();
    for st in &set.starts {
        let w = &worlds[st.world];
        let d = path_distances_to_target(w);
        let far = d
            .iter()
            .copied()
            .filter(|&x| x != u32::MAX)
            .max()
            .unwrap_or(0);
        let p = st.point();
        let (off, a) = w
            .points()
            .filter(|&q| d[w.index(q)] != u32::MAX)
            .map(|q| (worldgen::geom::manhattan(p, q), d[w.index(q)]))
            .min()
            .expect("a world has a path");
        starts.push((off as f64, a as f64, (far - a) as f64));
    }
    let cost = |t: f64| {
        starts
            .iter()
            .map(|&(off, a, b)| {
                if b <= r {
                    return off + a;
                }
                let right = if a - r <= t {
                    a
                } else {
                    2.0 * t + 2.0 * (b - r) + a
                };
                let wrong = if b - r <= t {
                    2.0 * (b - r) + a
                } else {
                    2.0 * t + a
                };
                off + (right + wrong) / 2.0
            })
            .sum::<f64>()
            / starts.len() as f64
    };
    let known: f64 = starts.iter().map(|&(off, a, _)| off + a).sum::<f64>() / starts.len() as f64;
    println!(
        "turnaround model: the way known {known:.1} ({:.2}x oracle); never turning early {:.1} ({:.2}x)",
        known / oracle,
        cost(f64::INFINITY),
        cost(f64::INFINITY) / oracle
    );
    let (best_t, best) = (0..=140)
        .map(|t| (t, cost(t as f64)))
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .expect("a range");
    let curve: Vec<String> = [5, 10, 20, 30, 40, 60, 80, 100]
        .iter()
        .map(|&t| format!("t={t}: {:.1}", cost(t as f64)))
        .collect();
    println!("turnaround model: {}", curve.join(", "));
    println!(
        "turnaround model: best fixed t = {best_t} moves: {best:.1} steps ({:.2}x oracle)",
        best / oracle
    );
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("direction: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Argument `i`, parsed, or `default` when it is missing.
fn arg<T: std::str::FromStr>(i: usize, what: &str, default: T) -> Result<T, String> {
    match std::env::args().nth(i) {
        None => Ok(default),
        Some(a) => a
            .parse()
            .map_err(|_| format!("{what} must be a number, not {a:?}")),
    }
}

fn run() -> Result<(), String> {
    let name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "multi-corner".into());
    let seeds: u64 = arg(2, "the number of follower seeds (second argument)", 20)?;
    // a checked-in set by name, or a set file (such as the validation set of
    // `worldgen testset multi-corner --first 4294967296`)
    let checked_in = Path::new(env!("CARGO_MANIFEST_DIR")).join("../datasets/sets");
    let file = if name.ends_with(".json") {
        Path::new(&name).to_path_buf()
    } else {
        checked_in.join(format!("{name}.json"))
    };
    let dir = file.parent().unwrap_or(Path::new(".")).to_path_buf();
    let set = TestSet::read(&file).map_err(|e| {
        format!("{e} (give a checked-in set's name, such as multi-corner, or a set file ending in .json)")
    })?;
    let worlds = set
        .load_worlds(&dir)
        .map_err(|e| format!("the worlds of {}: {e}", file.display()))?;
    let eval = Evaluator::new(&set, &worlds, &Config::default()).map_err(|e| e.to_string())?;
    let dist: Vec<Vec<u32>> = worlds
        .iter()
        .map(|w| projected(w, &path_distances_to_target(w)))
        .collect();
    let oracle = eval.run_scripted(Scripted::Oracle, 0).expect("oracle");
    let guided = eval.run_scripted(Scripted::Guided, 0).expect("guided");
    let n = set.starts.len();
    // per start: steps of the right-way and wrong-way follower episodes
    let mut right: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut wrong: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut follow_steps = 0.0;
    // per start: the along-the-path distance of the path's end on its side
    let ends: Vec<u32> = set
        .starts
        .iter()
        .map(|st| arm_end(&worlds[st.world], &dist[st.world], st.point()).unwrap_or(0))
        .collect();
    let mut follow_legs = Legs::default();
    for seed in 0..seeds {
        let f = eval.run_scripted(Scripted::Follow, seed).expect("follow");
        for (i, ep) in f.episodes.iter().enumerate() {
            assert!(ep.success, "follow solves every start");
            follow_steps += ep.steps as f64;
            if walked_away(ep, &worlds, &dist) {
                follow_legs.add(ep, &worlds[ep.world], &dist[ep.world], ends[i]);
                wrong[i].push(ep.steps);
            } else {
                right[i].push(ep.steps);
            }
        }
    }
    let mean = |v: &[u32]| v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64;
    let o: f64 = oracle.episodes.iter().map(|e| e.steps as f64).sum::<f64>() / n as f64;
    let g: Vec<f64> = guided.episodes.iter().map(|e| e.steps as f64).collect();
    assert!(
        guided.episodes.iter().all(|e| e.success),
        "guided solves every start"
    );
    let forced: Vec<usize> = (0..n).filter(|&i| wrong[i].is_empty()).collect();
    let open: Vec<usize> = (0..n).filter(|&i| !wrong[i].is_empty()).collect();
    let right_share = open.iter().map(|&i| right[i].len()).sum::<usize>() as f64
        / (open.len() as f64 * seeds as f64);
    // on open starts, the guided steps stand for a right guess and the mean
    // wrong-way follower episode for a wrong one
    let r_open: f64 = open.iter().map(|&i| g[i]).sum::<f64>() / n as f64;
    let w_open: f64 = open.iter().map(|&i| mean(&wrong[i])).sum::<f64>() / n as f64;
    let r_forced: f64 = forced.iter().map(|&i| g[i]).sum::<f64>() / n as f64;
    // mean steps = r_forced + p * r_open + (1 - p) * w_open <= 2 o
    let need = (w_open + r_forced - 2.0 * o) / (w_open - r_open);
    println!("set {name}: {n} starts, follow over seeds 0..{seeds}");
    println!("oracle steps          {o:.1}");
    println!(
        "guided steps          {:.1} ({:.2}x oracle)",
        g.iter().sum::<f64>() / n as f64,
        g.iter().sum::<f64>() / n as f64 / o
    );
    println!(
        "follow steps          {:.1} ({:.2}x oracle)",
        follow_steps / (n as f64 * seeds as f64),
        follow_steps / (n as f64 * seeds as f64) / o
    );
    println!(
        "forced starts         {} of {n} ({:.2})",
        forced.len(),
        forced.len() as f64 / n as f64
    );
    println!("follow right-way share on the open starts {right_share:.3}");
    println!(
        "open starts: guided {:.1} steps, follow going the wrong way first {:.1} steps (per open start)",
        r_open * n as f64 / open.len() as f64,
        w_open * n as f64 / open.len() as f64
    );
    println!("right guesses needed on the open starts for 2x the oracle's steps: {need:.3}");
    turnaround(&set, &worlds, o);
    follow_legs.print("follow");
    // the frontier explorers (same view and own track as follow) and the map
    // readers: their right guesses and what their wrong ones cost, on the
    // same open starts
    for kind in [
        Scripted::Frontier,
        Scripted::FrontierSweep,
        Scripted::Planner,
        Scripted::PlannerSweep,
    ] {
        let (mut steps, mut right, mut wrong_steps, mut right_n) = (0.0, 0.0, 0.0, 0usize);
        let mut legs = Legs::default();
        // `frontier`'s own episodes replayed through the teachers: the
        // agreement a perfect imitator would get
        let mut own = (kind == Scripted::Frontier).then(Agreement::default);
        let env = Config::default().env;
        for seed in 0..seeds {
            let f = eval.run_scripted(kind, seed).expect("a scripted searcher");
            for (i, ep) in f.episodes.iter().enumerate() {
                assert!(ep.success, "{} solves every start", kind.name());
                steps += ep.steps as f64;
                if !wrong[i].is_empty() {
                    let away = walked_away(ep, &worlds, &dist);
                    if let Some(a) = own.as_mut() {
                        a.add(ep, &worlds[ep.world], env, &dist[ep.world], away)?;
                    }
                    if away {
                        legs.add(ep, &worlds[ep.world], &dist[ep.world], ends[i]);
                        wrong_steps += ep.steps as f64;
                    } else {
                        right += ep.steps as f64;
                        right_n += 1;
                    }
                }
            }
        }
        let wrong_n = open.len() * seeds as usize - right_n;
        let all = n as f64 * seeds as f64;
        println!(
            "{:<21} {:.1} ({:.2}x oracle); on the open starts right way first {:.3}, right-way episodes {:.1} steps, wrong-way {:.1}",
            format!("{} steps", kind.name()),
            steps / all,
            steps / all / o,
            right_n as f64 / (open.len() * seeds as usize) as f64,
            right / right_n as f64,
            wrong_steps / wrong_n as f64
        );
        legs.print(kind.name());
        if let Some(a) = own {
            a.print(kind.name());
        }
    }
    // the oracle under the protocol's exploration (told each random move):
    // what the exploration alone costs a searcher that knows the target
    let dists: Vec<Vec<u32>> = worlds.iter().map(worldgen::distances_to_target).collect();
    print_exploring("oracle", seeds, o, |seed| {
        eval.run_policy(0.1, seed, &mut |p: PolicyStart<'_>| {
            let rng = agent::rng::stream(seed, (1 << 40) + p.index as u64);
            let w = p.world_index;
            let inner = OraclePolicy::new(&worlds[w], &dists[w], p.start);
            Box::new(ExploringOracle::new(inner, rng, 0.1))
        })
        .expect("oracle with epsilon")
    });
    // the explorers `frontier` and `frontier-sweep` the same way: a
    // uniformly random move with probability 0.1 instead of their own (each
    // is told which move was taken, so that its track stays true)
    for (name, sweep) in [("frontier", false), ("frontier-sweep", true)] {
        print_exploring(name, seeds, o, |seed| {
            eval.run_policy(0.1, seed, &mut |p: PolicyStart<'_>| {
                let rng = agent::rng::stream(seed, (1 << 40) + p.index as u64);
                let inner = if sweep {
                    FrontierPolicy::sweeping(set.view, p.rng)
                } else {
                    FrontierPolicy::new(set.view, p.rng)
                };
                Box::new(ExploringFrontier::new(inner, rng, 0.1))
            })
            .expect("a frontier explorer with epsilon")
        });
    }
    // the map readers the same way: after a random move each walks back to
    // the waypoint of its plan it was heading for (it does not plan again);
    // `planner-sweep` walks its plan by the view, cutting the path's bends
    let maps: Vec<Option<PathMap>> = worlds
        .iter()
        .map(|w| PathMap::from_world(w, set.view))
        .collect();
    if maps.iter().all(Option::is_some) {
        for (name, sweep) in [("planner", false), ("planner-sweep", true)] {
            print_exploring(name, seeds, o, |seed| {
                eval.run_policy(0.1, seed, &mut |p: PolicyStart<'_>| {
                    let rng = agent::rng::stream(seed, (1 << 40) + p.index as u64);
                    let map = maps[p.world_index].as_ref().expect("a map of every world");
                    let inner = if sweep {
                        PlannerPolicy::sweeping(map, p.start, set.view)
                    } else {
                        PlannerPolicy::new(map, p.start, set.view)
                    };
                    Box::new(ExploringPlanner::new(inner, rng, 0.1))
                })
                .expect("a map reader with epsilon")
            });
        }
    } else {
        println!("planner with epsilon 0.1: not scored (a world's path is not one chain)");
    }
    let Some(ckpts) = std::env::args().nth(3) else {
        return Ok(());
    };
    let epsilon: f32 = arg(4, "the exploration probability (fourth argument)", 0.1)?;
    // the last checkpoint of every seed
    let mut last: BTreeMap<u64, (u32, std::path::PathBuf)> = BTreeMap::new();
    let folder = std::fs::read_dir(&ckpts).map_err(|e| {
        format!("{ckpts}: {e} (give the checkpoints folder of `bench-suite run --checkpoints`)")
    })?;
    for e in folder {
        let path = e.map_err(|e| format!("{ckpts}: {e}"))?.path();
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
        let Some((seed, episode)) = stem.split_once('-') else {
            continue;
        };
        let (Ok(seed), Ok(episode)) = (seed.parse::<u64>(), episode.parse::<u32>()) else {
            continue;
        };
        if last.get(&seed).is_none_or(|(e, _)| *e < episode) {
            last.insert(seed, (episode, path));
        }
    }
    let is_open: Vec<bool> = (0..n).map(|i| !wrong[i].is_empty()).collect();
    // open starts whose first view shows an end of the path (a path cell with
    // at most one path or target neighbour): a cue for the way not to go
    let end_in_view: Vec<bool> = set
        .starts
        .iter()
        .map(|st| {
            let w = &worlds[st.world];
            let r = (set.view / 2) as i32;
            (-r..=r).any(|dy| {
                (-r..=r).any(|dx| {
                    let q = st.point() + glam::IVec2::new(dx, dy);
                    w.get(q) == worldgen::Cell::Path
                        && worldgen::geom::DIRS
                            .iter()
                            .filter(|&&d| w.get(q + d) != worldgen::Cell::Background)
                            .count()
                            <= 1
                })
            })
        })
        .collect();
    for flag in [true, false] {
        let idx: Vec<usize> = (0..n)
            .filter(|&i| is_open[i] && end_in_view[i] == flag)
            .collect();
        let right_n: usize = idx.iter().map(|&i| right[i].len()).sum();
        println!(
            "open starts with {} path end in the first view: {}, follow's right-way share {:.3}",
            if flag { "a" } else { "no" },
            idx.len(),
            right_n as f64 / (idx.len() as f64 * seeds as f64)
        );
    }
    println!("checkpoints of {ckpts}, scored with epsilon {epsilon}:");
    println!("seed | episode | success | steps (successful) | open starts: right way first / wrong way first / failed | right-way share (failures as wrong) | the same, no path end in view | steps right way | steps wrong way first");
    let mut shares = Vec::new();
    let mut scores = Vec::new();
    let mut agent_legs = Legs::default();
    let mut agreement = Agreement::default();
    for (seed, (episode, path)) in &last {
        let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let ckpt =
            Checkpoint::from_bytes(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut ev = Evaluator::new(&set, &worlds, &ckpt.config)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let e = ev
            .run(&ckpt.network, epsilon, *seed)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        scores.push(SetScore::from_episodes(
            e.episodes.iter().map(|ep| (ep.success, ep.steps)),
        ));
        let ok: Vec<&EvalEpisode> = e.episodes.iter().filter(|e| e.success).collect();
        let steps = ok.iter().map(|e| e.steps as f64).sum::<f64>() / ok.len() as f64;
        let (mut r, mut w, mut failed) = (Vec::new(), Vec::new(), 0);
        let (mut r_blind, mut n_blind) = (0, 0);
        for (i, ep) in e.episodes.iter().enumerate() {
            if !is_open[i] {
                continue;
            }
            let right_way = ep.success && !walked_away(ep, &worlds, &dist);
            if !end_in_view[i] {
                n_blind += 1;
                r_blind += right_way as usize;
            }
            if !ep.success {
                failed += 1;
                continue;
            }
            let (world, label) = (&worlds[ep.world], &dist[ep.world]);
            agreement.add(ep, world, ckpt.config.env, label, !right_way)?;
            if right_way {
                r.push(ep.steps);
            } else {
                agent_legs.add(ep, world, label, ends[i]);
                w.push(ep.steps);
            }
        }
        let share = r.len() as f64 / (r.len() + w.len() + failed) as f64;
        let blind = r_blind as f64 / n_blind as f64;
        shares.push((share, blind));
        println!(
            "{seed} | {episode} | {:.3} | {steps:.1} | {} / {} / {failed} | {share:.3} | {blind:.3} | {:.1} | {:.1}",
            e.success_rate,
            r.len(),
            w.len(),
            mean(&r),
            mean(&w)
        );
    }
    if !shares.is_empty() {
        // the summary `bench-suite run` writes, from the same functions
        let t = SetSummary::from_scores(&scores);
        println!(
            "{} seeds, epsilon {epsilon}: success {:.3} ± {:.3}, IQM {:.3} [{:.3}, {:.3}], steps (successful) {:.1}, {:.2}x the oracle's {o:.1}",
            scores.len(),
            t.success_mean,
            t.success_std,
            t.success_iqm,
            t.success_iqm_lo,
            t.success_iqm_hi,
            t.steps_mean.unwrap_or(f64::NAN),
            t.steps_mean.unwrap_or(f64::NAN) / o
        );
        let k = shares.len() as f64;
        println!(
            "mean over {} seeds: right-way share of the open starts {:.3}; of those without a path end in view {:.3}",
            shares.len(),
            shares.iter().map(|s| s.0).sum::<f64>() / k,
            shares.iter().map(|s| s.1).sum::<f64>() / k
        );
        agent_legs.print("the checkpoints");
        agreement.print("the checkpoints");
    }
    Ok(())
}
