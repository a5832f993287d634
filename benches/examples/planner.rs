//! What knowing the map is worth: the map reader of `agent::planner` (the
//! reference policy `planner`), as a model, scored on a checked-in held-out
//! set:
//! `cargo run --release -p pathsearch-benches --example planner -- multi-corner [OUT.csv]`.
//!
//! The planner knows the path and the generators' rule for placing the
//! target (`agent::planner`'s module doc has the plan). Two posteriors over
//! the target's place are scored:
//!
//! * *observation*: the generator's prior, less the places the first view
//!   rules out (`agent::planner::observation_posterior`, what the policy
//!   `planner` plans under). An agent trained on fresh worlds could at best
//!   know this much (it never sees the held-out sets' start rule).
//! * *set*: also conditioned on how the held-out sets pick their starts (up
//!   to `m` per world, uniformly from the starts whose route to the target
//!   passes a corner): a place `k` gets weight `min(1, m / |pool(k)|)` if the
//!   start is in `pool(k)`, else 0. This one uses the set's own rule, which no
//!   trained agent has seen; it is the most a map reader can know.
//!
//! It prints the mean steps of the planned walk on each start's actual target
//! (every episode succeeds; the plan's own count, which ignores what the
//! walker sees while crossing from one end of its stretch to the other, so
//! the policy run through the task's rules takes at most as many), its ratio
//! to the oracle's mean steps, the mean of the posterior expectations, and the
//! mean over the cheapest 90% of the episodes (what a policy allowed to fail
//! on 10% of the starts could gain by choosing the failures after the fact:
//! optimistic). On the starts whose observation posterior has possible
//! places on both sides of the start's nearest chain cell it prints how often
//! each plan's first way along the path is towards the actual target (the
//! learned agent's first way is right on about half of such starts). With
//! `OUT.csv` it writes one line per start.
mod sets;

use agent::planner::{normalised, observation_posterior, plan, PathMap};
use glam::IVec2;
use std::fmt::Write as _;
use std::process::ExitCode;
use worldgen::geom::chebyshev;
use worldgen::{Layout, World};

/// Cells whose view shows path: within the view's radius of a chain cell (a
/// chain cell under the target is not path, but a view that shows it shows
/// the target and is no start anyway).
fn near_path(world: &World, map: &PathMap, radius: i32) -> Vec<IVec2> {
    world
        .points()
        .filter(|&p| {
            map.chain()
                .iter()
                .any(|&c| chebyshev(p, c) as i32 <= radius)
        })
        .collect()
}

/// The held-out sets' start pool of the world with the target at place `k`:
/// valid starts (path in view, no target pixel) whose route passes a corner.
/// `near` is [`near_path`], `nearest` its nearest chain indices.
fn pool(map: &PathMap, k: usize, near: &[IVec2], nearest: &[usize]) -> Vec<IVec2> {
    near.iter()
        .zip(nearest)
        .filter(|&(&p, &e)| !map.shows(p, k) && map.corners_on_route(e, k) >= 1)
        .map(|(&p, _)| p)
        .collect()
}

/// The world's map and, for each place, its start pool.
fn map_and_pools(world: &World, view: u32) -> Result<(PathMap, Vec<Vec<IVec2>>), String> {
    let map = PathMap::from_world(world, view)
        .ok_or("a world's path is not one chain with room for a target")?;
    let near = near_path(world, &map, (view / 2) as i32);
    let nearest: Vec<usize> = near.iter().map(|&p| map.nearest(p)).collect();
    let pools = (0..map.places().len())
        .map(|k| pool(&map, k, &near, &nearest))
        .collect();
    Ok((map, pools))
}

/// The set posterior of a start `p0` (see the module doc).
fn set_posterior(p0: IVec2, pools: &[Vec<IVec2>], per_world: usize) -> Vec<f64> {
    let w = pools
        .iter()
        .map(|pool| {
            if pool.contains(&p0) {
                (per_world as f64 / pool.len() as f64).min(1.0)
            } else {
                0.0
            }
        })
        .collect();
    // the caller has checked that the start is in its own target's pool
    normalised(w).expect("a start of the set has weight")
}

/// The place of the world's actual target.
fn actual_place(world: &World, map: &PathMap) -> Result<usize, String> {
    let layout = Layout::from_world(world).map_err(|e| e.to_string())?;
    layout
        .targets
        .first()
        .and_then(|&t| map.place_at(t))
        .ok_or_else(|| {
            "a world's target is not where the one-corner and multi-corner generators put targets; the model covers their held-out sets".into()
        })
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("planner: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), String> {
    let name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "multi-corner".into());
    let out = std::env::args().nth(2);
    let (set, worlds) = sets::read_set(&name)?;
    let per_world = (0..worlds.len())
        .map(|w| set.starts.iter().filter(|s| s.world == w).count())
        .max()
        .unwrap_or(1);
    let mut csv =
        String::from("world,x,y,oracle,observation,observation_expected,set,set_expected\n");
    let (mut oracle, mut obs_steps, mut set_steps) = (Vec::new(), Vec::new(), Vec::new());
    let (mut obs_exp, mut set_exp) = (0.0, 0.0);
    // starts whose observation posterior has weight on both sides of the
    // start's nearest chain cell, and how often each plan's first way along
    // the chain is towards the actual target
    let (mut open, mut obs_right, mut set_right) = (0u32, 0u32, 0u32);
    for (wi, world) in worlds.iter().enumerate() {
        let (map, pools) =
            map_and_pools(world, set.view).map_err(|e| format!("set {name}: {e}"))?;
        let actual = actual_place(world, &map).map_err(|e| format!("set {name}: {e}"))?;
        for st in set.starts.iter().filter(|s| s.world == wi) {
            let p0 = st.point();
            if !pools[actual].contains(&p0) {
                return Err(format!(
                    "set {name}: the start ({}, {}) of world {wi} is not one the held-out sets' start rule (a route past a corner) allows; the model covers the generated sets",
                    p0.x, p0.y
                ));
            }
            // in the pool, so its first view shows no target
            let po = observation_posterior(&map, p0).expect("a pool start shows no target");
            let ps = set_posterior(p0, &pools, per_world);
            let a = plan(&map, p0, &po);
            let b = plan(&map, p0, &ps);
            oracle.push(st.distance);
            obs_steps.push(a.steps[actual]);
            set_steps.push(b.steps[actual]);
            obs_exp += a.expected;
            set_exp += b.expected;
            let e = a.walk[0];
            let centre = |k: usize| map.places()[k] + 1;
            let side = |k: usize| centre(k) > e;
            let both = (0..po.len()).any(|k| po[k] > 0.0 && centre(k) < e)
                && (0..po.len()).any(|k| po[k] > 0.0 && centre(k) > e);
            if both {
                open += 1;
                let first = |walk: &[usize]| walk.get(1).is_some_and(|&x| x > e);
                obs_right += (first(&a.walk) == side(actual)) as u32;
                set_right += (first(&b.walk) == side(actual)) as u32;
            }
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
    println!(
        "first way along the path towards the target, on the {open} starts with possible places on both sides: observation plan {:.3}, set plan {:.3}",
        obs_right as f64 / open as f64,
        set_right as f64 / open as f64
    );
    if let Some(path) = out {
        let tmp = format!("{path}.tmp");
        std::fs::write(&tmp, csv).map_err(|e| format!("writing {tmp}: {e}"))?;
        std::fs::rename(&tmp, &path).map_err(|e| format!("renaming {tmp} to {path}: {e}"))?;
        println!("wrote {path}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use worldgen::testset::{StartFilter, WorldSource};
    use worldgen::{Kind, TestSet, WorldParams, WorldSpec};

    #[test]
    fn the_model_of_the_start_pool_is_the_sets_own() {
        // the held-out sets' pool, by worldgen's own filter, against the
        // model of it with the target where the generator put it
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
                let (map, pools) = map_and_pools(&world, set.view).unwrap();
                let mut ours = pools[actual_place(&world, &map).unwrap()].clone();
                theirs.sort_by_key(|p| (p.y, p.x));
                ours.sort_by_key(|p| (p.y, p.x));
                assert!(theirs.len() > 20, "{kind:?} seed {seed}: {}", theirs.len());
                assert_eq!(ours, theirs, "{kind:?} seed {seed}");
            }
        }
    }

    #[test]
    fn knowing_more_never_costs_in_expectation() {
        // under the set posterior its own plan is at least as good as the
        // observation posterior's plan, start by start
        let spec = WorldSpec::new(Kind::MultiCorner, 5, &WorldParams::default()).unwrap();
        let world = spec.generate();
        let (map, pools) = map_and_pools(&world, 7).unwrap();
        let k = actual_place(&world, &map).unwrap();
        let mut strictly = 0;
        for &p0 in pools[k].iter().step_by(7) {
            let po = observation_posterior(&map, p0).unwrap();
            let ps = set_posterior(p0, &pools, 10);
            let under_set =
                |steps: &[u32]| -> f64 { ps.iter().zip(steps).map(|(&w, &s)| w * s as f64).sum() };
            let (a, b) = (plan(&map, p0, &po), plan(&map, p0, &ps));
            assert!((under_set(&b.steps) - b.expected).abs() < 1e-9 * b.expected);
            assert!(under_set(&b.steps) <= under_set(&a.steps) + 1e-9);
            strictly += (under_set(&b.steps) < under_set(&a.steps) - 1e-9) as u32;
        }
        assert!(
            strictly > 0,
            "the start rule should tell the planner something"
        );
    }
}
