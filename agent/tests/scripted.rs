//! The scripted reference policies, scored through the evaluator as
//! bench-suite scores them.

use agent::scripted::Scripted;
use agent::{Config, Evaluation, Evaluator};
use worldgen::testset::{GeneratedSize, WorldSource};
use worldgen::{Kind, TestSet, World, WorldParams};

/// The worlds of a built-in set, made from their specs.
fn worlds_of(set: &TestSet) -> Vec<World> {
    set.worlds
        .iter()
        .map(|w| match &w.source {
            WorldSource::Spec(s) => s.generate(),
            _ => unreachable!("built-in sets are generated"),
        })
        .collect()
}

fn run(set: &TestSet, kind: Scripted) -> Evaluation {
    let worlds = worlds_of(set);
    Evaluator::new(set, &worlds, &Config::default())
        .unwrap()
        .run_scripted(kind, 1)
        .unwrap()
}

#[test]
fn oracle_takes_exactly_the_shortest_distance() {
    let set = TestSet::standard();
    let e = run(&set, Scripted::Oracle);
    for (ep, st) in e.episodes.iter().zip(&set.starts) {
        assert!(ep.success);
        assert_eq!(ep.steps, st.distance);
    }
}

/// One-corner and multi-corner sets of 20 generated worlds, 10 starts each.
fn random_sets() -> Vec<(Kind, TestSet)> {
    let size = GeneratedSize {
        worlds: 20,
        starts: 10,
        first: 0,
    };
    [Kind::OneCorner, Kind::MultiCorner]
        .into_iter()
        .map(|kind| {
            let set = TestSet::generated(kind, size, &WorldParams::default()).unwrap();
            (kind, set)
        })
        .collect()
}

#[test]
fn follow_reaches_the_target_on_every_start_of_random_worlds() {
    for (kind, set) in random_sets() {
        let e = run(&set, Scripted::Follow);
        let ok = e.episodes.iter().filter(|e| e.success).count();
        assert_eq!(ok, e.episodes.len(), "{kind}: {ok} of {}", e.episodes.len());
    }
}

#[test]
fn random_rarely_succeeds() {
    let set = TestSet::standard();
    let e = run(&set, Scripted::Random);
    let ok = e.episodes.iter().filter(|e| e.success).count();
    assert!(ok < set.starts.len() / 2, "{ok}");
}

#[test]
fn scripted_names_round_trip() {
    for s in Scripted::ALL {
        assert_eq!(Scripted::from_name(s.name()), Some(s));
    }
    assert_eq!(Scripted::from_name("best"), None);
}

/// A U: path from (2, 2) down to (2, 8), across to (8, 8), up to (8, 3), and
/// the target at (8, 2).
fn u_world() -> World {
    use glam::IVec2;
    use worldgen::Cell;
    let mut w = World::blank(12, 12).unwrap();
    for y in 2..=8 {
        w.set(IVec2::new(2, y), Cell::Path);
        w.set(IVec2::new(8, y), Cell::Path);
    }
    for x in 2..=8 {
        w.set(IVec2::new(x, 8), Cell::Path);
    }
    w.set(IVec2::new(8, 2), Cell::Target);
    w
}

#[test]
fn path_distances_walk_the_path_not_the_background() {
    use agent::scripted::path_distances_to_target;
    use glam::IVec2;
    let w = u_world();
    let d = path_distances_to_target(&w);
    let check = |x: i32, y: i32, expected: u32| {
        assert_eq!(d[w.index(IVec2::new(x, y))], expected, "({x}, {y})");
    };
    check(8, 2, 0);
    check(8, 8, 6);
    check(2, 8, 12);
    // the far end of the U: 18 along the path, 6 across the background
    check(2, 2, 18);
    assert_eq!(
        worldgen::distances_to_target(&w)[w.index(IVec2::new(2, 2))],
        6
    );
    check(5, 5, u32::MAX);
}

#[test]
fn guided_never_walks_away_from_the_target_and_beats_follow() {
    use agent::scripted::path_distances_to_target;
    for (kind, set) in random_sets() {
        let guided = run(&set, Scripted::Guided);
        let follow = run(&set, Scripted::Follow);
        let worlds = worlds_of(&set);
        let mut turned = 0;
        for (ep, st) in guided.episodes.iter().zip(&set.starts) {
            assert!(ep.success, "{kind}: guided fails from {:?}", ep.start);
            assert!(ep.steps >= st.distance);
            let w = &worlds[st.world];
            let d = path_distances_to_target(w);
            let along: Vec<u32> = ep
                .path
                .iter()
                .map(|&(x, y)| glam::IVec2::new(x, y))
                .filter(|&p| w.contains(p) && d[w.index(p)] != u32::MAX)
                .map(|p| d[w.index(p)])
                .collect();
            if along.windows(2).any(|p| p[1] > p[0]) {
                turned += 1;
            }
        }
        assert_eq!(turned, 0, "{kind}: guided walked away from the target");
        let steps = |e: &Evaluation| e.episodes.iter().map(|e| e.steps).sum::<u32>();
        assert!(
            steps(&guided) < steps(&follow),
            "{kind}: guided {} steps, follow {}",
            steps(&guided),
            steps(&follow)
        );
    }
}

#[test]
fn planner_succeeds_within_its_plan_and_between_guided_and_follow() {
    use agent::planner::{observation_posterior, plan, PathMap};
    for (kind, set) in random_sets() {
        let planner = run(&set, Scripted::Planner);
        let worlds = worlds_of(&set);
        let mut within = 0;
        for (ep, st) in planner.episodes.iter().zip(&set.starts) {
            assert!(ep.success, "{kind}: planner fails from {:?}", ep.start);
            assert!(ep.steps >= st.distance);
            // run through the task's rules it sees the target no later than
            // its plan counts (the plan ignores sightings while crossing)
            let w = &worlds[st.world];
            let map = PathMap::from_world(w, set.view).expect("a chain");
            let layout = worldgen::Layout::from_world(w).unwrap();
            let actual = map.place_at(layout.targets[0]).expect("an allowed place");
            let p0 = st.point();
            let planned = plan(&map, p0, &observation_posterior(&map, p0).unwrap()).steps[actual];
            assert!(
                ep.steps <= planned,
                "{kind}: {} steps, planned {planned}",
                ep.steps
            );
            within += (ep.steps == planned) as u32;
        }
        // on most starts the walk is the plan's, step for step
        assert!(within as usize > set.starts.len() / 2, "{kind}: {within}");
        let steps = |e: &Evaluation| e.episodes.iter().map(|e| e.steps).sum::<u32>();
        let (guided, follow) = (run(&set, Scripted::Guided), run(&set, Scripted::Follow));
        let (g, p, f) = (steps(&guided), steps(&planner), steps(&follow));
        assert!(g < p, "{kind}: guided {g}, planner {p}");
        // on multi-corner worlds knowing the map beats following blind; on
        // one-corner ones it need not: the sets' start rule puts the target
        // beyond the corner, which the planner's posterior does not know, so
        // it searches its own leg first
        if kind == Kind::MultiCorner {
            assert!(p < f, "{kind}: planner {p}, follow {f}");
        }
    }
}

#[test]
fn cheaper_turning_back_beats_follow_without_the_map() {
    // shortcut (straight back across the background) and frontier (also
    // turning as soon as the path's end is in view) know only what follow
    // knows; both solve every start, and each saves steps on the one before
    for (kind, set) in random_sets() {
        let steps = |e: &Evaluation| e.episodes.iter().map(|e| e.steps).sum::<u32>();
        let follow = run(&set, Scripted::Follow);
        let shortcut = run(&set, Scripted::Shortcut);
        let frontier = run(&set, Scripted::Frontier);
        for e in [&shortcut, &frontier] {
            for (ep, st) in e.episodes.iter().zip(&set.starts) {
                assert!(ep.success, "{kind}: fails from {:?}", ep.start);
                assert!(ep.steps >= st.distance);
            }
        }
        let (f, s, fr) = (steps(&follow), steps(&shortcut), steps(&frontier));
        assert!(s <= f, "{kind}: shortcut {s}, follow {f}");
        assert!(fr < s, "{kind}: frontier {fr}, shortcut {s}");
    }
}

#[test]
fn frontier_turns_back_when_the_paths_end_is_in_view() {
    // a straight path from (5, 10) to (40, 10) with the target at its left
    // end; started at (20, 10) and sent right first (its tie draw), the
    // frontier explorer turns once it sees that the path ends (the
    // background at x = 41 in view), at x = 38, where follow walks on to
    // x = 40
    use agent::scripted::FrontierPolicy;
    use agent::Policy;
    use glam::IVec2;
    use worldgen::task::{Env, EnvConfig};
    use worldgen::Cell;
    let mut w = World::blank(50, 20).unwrap();
    for x in 5..=40 {
        w.set(IVec2::new(x, 10), Cell::Path);
    }
    w.set(IVec2::new(5, 10), Cell::Target);
    let cfg = EnvConfig::default();
    let mut far = 0;
    for seed in 0..8 {
        let mut env = Env::new(&w, cfg).unwrap();
        let mut obs = env.reset(IVec2::new(20, 10)).unwrap().to_vec();
        let mut p = FrontierPolicy::new(7, agent::rng::stream(seed, 0));
        let mut a = p.begin_episode(&obs).unwrap();
        let (mut x, mut steps) = (20, 0);
        loop {
            let s = env.step(a);
            steps += 1;
            x += a.delta().x;
            far = far.max(x);
            if s.done() {
                assert!(s.reward > 0.0, "seed {seed}: ended without the target");
                break;
            }
            obs = env.observation().to_vec();
            a = p.step(s.reward, &obs).unwrap();
        }
        // left first: 15 moves onto the target at x = 5; right first: 18 out
        // to x = 38, then 33 back onto it
        assert!(
            steps == 15 || steps == 18 + 33,
            "seed {seed}: {steps} steps"
        );
    }
    assert_eq!(far, 38, "some seed went right first and turned at x = 38");
}

#[test]
fn frontier_told_of_moves_it_did_not_choose_keeps_its_track() {
    // with a random move in place of its own on 30% of the steps, the
    // explorer still finds nearly every target of the random sets (a random
    // move may leave the map): it is told the move taken, so the frontier it
    // walks to stays where it saw it (untold, it found 186 of 200 one-corner
    // targets when this test was written)
    for (kind, set) in random_sets() {
        let worlds = worlds_of(&set);
        let eval = Evaluator::new(&set, &worlds, &Config::default()).unwrap();
        let e = eval
            .run_policy(0.3, 0, &mut |p: agent::PolicyStart<'_>| {
                Box::new(agent::scripted::ExploringFrontier::new(
                    agent::scripted::FrontierPolicy::new(7, p.rng.clone()),
                    agent::rng::stream(9, p.index as u64),
                    0.3,
                ))
            })
            .unwrap();
        let ok = e.episodes.iter().filter(|e| e.success).count();
        assert!(
            ok * 100 >= e.episodes.len() * 99,
            "{kind}: {ok} of {}",
            e.episodes.len()
        );
    }
}

#[test]
fn oracle_told_of_random_moves_walks_a_shortest_route_from_where_they_leave_it() {
    // under a random move on 30% of the steps, the oracle told the move taken
    // finds every target; no episode is shorter than the greedy oracle's from
    // the same start, and exploration costs steps on the whole; not told (its
    // position drifting by every random move), it finds fewer targets or
    // takes longer
    for (kind, set) in random_sets() {
        let worlds = worlds_of(&set);
        let dists: Vec<Vec<u32>> = worlds.iter().map(worldgen::distances_to_target).collect();
        let eval = Evaluator::new(&set, &worlds, &Config::default()).unwrap();
        let greedy = run(&set, Scripted::Oracle);
        let score = |told: bool| {
            eval.run_policy(0.3, 0, &mut |p: agent::PolicyStart<'_>| {
                let w = p.world_index;
                let inner = agent::scripted::OraclePolicy::new(&worlds[w], &dists[w], p.start);
                exploring(told, inner, agent::rng::stream(9, p.index as u64))
            })
            .unwrap()
        };
        let told = score(true);
        // it finds nearly every target; a random move may step off the map
        // (which ends an episode), but it never runs out of time
        let n = told.episodes.len();
        let ok = told.episodes.iter().filter(|e| e.success).count();
        assert!(ok * 100 >= n * 97, "{kind}: {ok} of {n}");
        assert!(told
            .episodes
            .iter()
            .all(|e| e.success || e.outcome == worldgen::task::Outcome::OutOfBounds));
        for (e, g) in told.episodes.iter().zip(&greedy.episodes) {
            assert!(
                !e.success || e.steps >= g.steps,
                "{kind}: {} < {}",
                e.steps,
                g.steps
            );
        }
        let steps = |e: &Evaluation| {
            let ok = e.episodes.iter().filter(|e| e.success);
            ok.map(|e| e.steps as f64).sum::<f64>()
                / e.episodes.iter().filter(|e| e.success).count() as f64
        };
        assert!(steps(&told) > steps(&greedy), "{kind}");
        let untold = score(false);
        let ok_untold = untold.episodes.iter().filter(|e| e.success).count();
        eprintln!(
            "{kind}: told {ok} of {n} at {:.1} steps (greedy {:.1}), untold {ok_untold}",
            steps(&told),
            steps(&greedy)
        );
        assert!(
            ok_untold < ok || steps(&untold) > steps(&told),
            "{kind}: untold {ok_untold} of {n}"
        );
    }
}

/// `inner` under a random move on 30% of the steps: told of each
/// ([`agent::scripted::Exploring`]) or not ([`Untold`]).
fn exploring<'a, P: agent::scripted::Retrack + 'a>(
    told: bool,
    inner: P,
    rng: rand_chacha::ChaCha8Rng,
) -> Box<dyn agent::Policy + 'a> {
    if told {
        Box::new(agent::scripted::Exploring::new(inner, rng, 0.3))
    } else {
        Box::new(Untold {
            inner,
            rng,
            epsilon: 0.3,
        })
    }
}

/// A searcher under exploration as [`agent::scripted::Exploring`]
/// draws it, but not told of the random moves (its track drifts).
struct Untold<P> {
    inner: P,
    rng: rand_chacha::ChaCha8Rng,
    epsilon: f32,
}

impl<P> Untold<P> {
    fn maybe(&mut self, chosen: worldgen::task::Action) -> worldgen::task::Action {
        use rand::Rng;
        if self.rng.random::<f32>() < self.epsilon {
            worldgen::task::Action::from_index(self.rng.random_range(0..4))
        } else {
            chosen
        }
    }
}

impl<P: agent::Policy> agent::Policy for Untold<P> {
    fn begin_episode(&mut self, obs: &[f32]) -> Result<worldgen::task::Action, agent::Error> {
        let a = self.inner.begin_episode(obs)?;
        Ok(self.maybe(a))
    }
    fn step(&mut self, reward: f32, obs: &[f32]) -> Result<worldgen::task::Action, agent::Error> {
        let a = self.inner.step(reward, obs)?;
        Ok(self.maybe(a))
    }
}

#[test]
fn planner_told_of_moves_it_did_not_choose_keeps_its_track() {
    // the map reader under a random move on 30% of the steps: told the move
    // taken, it walks back to its plan and finds nearly every target; not
    // told (its own position drifting by every random move), it walks its
    // plan beside the path and needs more steps or finds fewer targets
    for (kind, set) in random_sets() {
        let worlds = worlds_of(&set);
        let maps: Vec<_> = worlds
            .iter()
            .map(|w| agent::planner::PathMap::from_world(w, 7).expect("one chain"))
            .collect();
        let eval = Evaluator::new(&set, &worlds, &Config::default()).unwrap();
        let score = |told: bool| {
            let e = eval
                .run_policy(0.3, 0, &mut |p: agent::PolicyStart<'_>| {
                    let inner =
                        agent::planner::PlannerPolicy::new(&maps[p.world_index], p.start, 7);
                    exploring(told, inner, agent::rng::stream(9, p.index as u64))
                })
                .unwrap();
            let ok: Vec<_> = e.episodes.iter().filter(|e| e.success).collect();
            let steps = ok.iter().map(|e| e.steps as f64).sum::<f64>() / ok.len() as f64;
            (ok.len(), e.episodes.len(), steps)
        };
        let (ok, n, steps) = score(true);
        let (ok_untold, _, steps_untold) = score(false);
        eprintln!(
            "{kind}: told {ok} of {n} at {steps:.1} steps, untold {ok_untold} at {steps_untold:.1}"
        );
        assert!(ok * 100 >= n * 99, "{kind}: {ok} of {n}");
        assert!(
            ok > ok_untold || (ok == ok_untold && steps < steps_untold),
            "{kind}: told {ok} at {steps:.1} steps, untold {ok_untold} at {steps_untold:.1}"
        );
    }
}

/// A U-bend: a path right from (5, 10) to (30, 10), down to (30, 30), left
/// to (5, 30), with the plus target centred at (9, 30).
fn u_bend() -> World {
    use glam::IVec2;
    use worldgen::Cell;
    let mut w = World::blank(40, 40).unwrap();
    for x in 5..=30 {
        w.set(IVec2::new(x, 10), Cell::Path);
        w.set(IVec2::new(x, 30), Cell::Path);
    }
    for y in 10..=30 {
        w.set(IVec2::new(30, y), Cell::Path);
    }
    let c = IVec2::new(9, 30);
    w.set(c, Cell::Target);
    for d in worldgen::geom::DIRS {
        w.set(c + d, Cell::Target);
    }
    w
}

/// Runs `policy` on `world` from `start` until the episode ends; the
/// positions walked (the start first) and whether it found the target.
fn walk(
    world: &World,
    start: glam::IVec2,
    mut policy: impl agent::Policy,
) -> (Vec<glam::IVec2>, bool) {
    use worldgen::task::{Env, EnvConfig};
    let mut env = Env::new(world, EnvConfig::default()).unwrap();
    let mut obs = env.reset(start).unwrap().to_vec();
    let mut a = policy.begin_episode(&obs).unwrap();
    let mut at = vec![start];
    loop {
        let s = env.step(a);
        at.push(*at.last().unwrap() + a.delta());
        if s.done() {
            return (at, s.reward > 0.0);
        }
        obs = env.observation().to_vec();
        a = policy.step(s.reward, &obs).unwrap();
    }
}

#[test]
fn sweeping_walks_inside_a_u_bend() {
    // from the path's first end, one way only. On the path, the planner walks
    // 25 right, 20 down and 17 left to (13, 30), where the target's arm at
    // (10, 30) comes into view, then 3 onto it: 65. Sweeping, it turns down
    // at x = 27 (the corner (30, 10) and the leg below it are in view) and
    // left at y = 27: 22 + 17, then 14 left to (13, 27) and 6 onto the
    // target: 59, 3 fewer at each bend, and it never loses the path from
    // view. `frontier` wastes a move at each bend (towards the unseen cell
    // beside the corner, as near as the one below it); `frontier-sweep`
    // takes the path's straight continuation first and walks as the
    // sweeping planner does
    use agent::planner::{PathMap, PlannerPolicy};
    use agent::scripted::FrontierPolicy;
    use glam::IVec2;
    let w = u_bend();
    let start = IVec2::new(5, 10);
    let map = PathMap::from_world(&w, 7).unwrap();
    let steps = |(at, ok): (Vec<IVec2>, bool)| {
        assert!(ok, "no target");
        at
    };
    let on_path = steps(walk(&w, start, PlannerPolicy::new(&map, start, 7)));
    let swept = steps(walk(&w, start, PlannerPolicy::sweeping(&map, start, 7)));
    assert_eq!((on_path.len() - 1, swept.len() - 1), (65, 59));
    let in_view = |p: IVec2| {
        map.chain()
            .iter()
            .any(|&c| worldgen::geom::chebyshev(p, c) <= 3)
    };
    assert!(swept.iter().all(|&p| in_view(p)), "{swept:?}");
    for seed in 0..8 {
        let rng = || agent::rng::stream(seed, 0);
        let f = steps(walk(&w, start, FrontierPolicy::new(7, rng())));
        let fs = steps(walk(&w, start, FrontierPolicy::sweeping(7, rng())));
        assert_eq!((f.len() - 1, fs.len() - 1), (61, 59), "seed {seed}");
        assert_eq!(fs, swept, "seed {seed}");
    }
}

#[test]
fn sweeping_searchers_solve_every_start_and_save_steps() {
    for (kind, set) in random_sets() {
        let steps = |e: &Evaluation| e.episodes.iter().map(|e| e.steps).sum::<u32>();
        let runs: Vec<Evaluation> = [
            Scripted::Frontier,
            Scripted::FrontierSweep,
            Scripted::Planner,
            Scripted::PlannerSweep,
        ]
        .into_iter()
        .map(|k| run(&set, k))
        .collect();
        for e in &runs[1..] {
            for (ep, st) in e.episodes.iter().zip(&set.starts) {
                assert!(ep.success, "{kind}: fails from {:?}", ep.start);
                assert!(ep.steps >= st.distance);
            }
        }
        let t: Vec<u32> = runs.iter().map(steps).collect();
        assert!(
            t[1] < t[0],
            "{kind}: frontier-sweep {}, frontier {}",
            t[1],
            t[0]
        );
        assert!(
            t[3] < t[2],
            "{kind}: planner-sweep {}, planner {}",
            t[3],
            t[2]
        );
    }
}
