//! Reference policies, scored on test sets exactly like learned agents:
//!
//! * [`RandomPolicy`]: a uniformly random move every step.
//! * [`OraclePolicy`]: knows the whole world and walks a shortest route (the
//!   breadth-first distances of [`crate::distances_to_target`]); its steps are the
//!   lower bound on any policy's.
//! * [`FollowPolicy`]: sees only what the agent sees (the view) plus its own
//!   track (its moves since the start, as a drone's odometry knows them). It walks
//!   to the path, follows it, and at a dead end turns back along its track to the
//!   last place where unvisited path continued: a depth-first search of the path,
//!   what "a human can immediately think of" (V-D (0)). When the target is in view
//!   it walks straight to it.
//!
//! [`score_policy`] runs one over every start of a [`TestSet`].

use crate::geom::DIRS;
use crate::task::{Action, Env, EnvConfig, Outcome, TaskError};
use crate::testset::TestSet;
use crate::world::World;
use glam::IVec2;
use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;

/// A policy that acts from observations (and, for the oracle, the world).
pub trait Policy {
    /// Starts an episode at `start` (only the oracle may use the absolute position)
    /// with the first observation.
    fn reset(&mut self, start: IVec2, obs: &[f32]);
    /// The next move, given the current observation.
    fn act(&mut self, obs: &[f32], rng: &mut ChaCha8Rng) -> Action;
}

/// A uniformly random move every step.
#[derive(Clone, Debug, Default)]
pub struct RandomPolicy;

impl Policy for RandomPolicy {
    fn reset(&mut self, _start: IVec2, _obs: &[f32]) {}
    fn act(&mut self, _obs: &[f32], rng: &mut ChaCha8Rng) -> Action {
        Action::from_index(rng.random_range(0..Action::COUNT))
    }
}

/// Walks a shortest route to the target, knowing the whole world. Ties between
/// equally short moves go to the first in action order.
#[derive(Clone, Debug)]
pub struct OraclePolicy {
    world: World,
    dist: Vec<u32>,
    pos: IVec2,
}

impl OraclePolicy {
    /// The oracle of `world`.
    pub fn new(world: &World) -> OraclePolicy {
        OraclePolicy {
            world: world.clone(),
            dist: crate::distances_to_target(world),
            pos: IVec2::ZERO,
        }
    }
}

impl Policy for OraclePolicy {
    fn reset(&mut self, start: IVec2, _obs: &[f32]) {
        self.pos = start;
    }
    fn act(&mut self, _obs: &[f32], _rng: &mut ChaCha8Rng) -> Action {
        let best = Action::ALL
            .into_iter()
            .filter(|a| self.world.contains(self.pos + a.delta()))
            .min_by_key(|a| self.dist[self.world.index(self.pos + a.delta())])
            .unwrap_or(Action::Up);
        self.pos += best.delta();
        best
    }
}

/// Follows the path by what it sees and where it has been (see the module docs).
/// Positions are kept relative to the start: the policy never knows where on the
/// map it is.
#[derive(Clone, Debug)]
pub struct FollowPolicy {
    view: usize,
    /// Own position relative to the start.
    pos: IVec2,
    /// Cells seen so far, relative to the start: true for path (or target).
    seen: HashMap<IVec2, bool>,
    /// Path cells stood on.
    visited: std::collections::HashSet<IVec2>,
    /// Own path cells in the order first stood on, for turning back.
    trail: Vec<IVec2>,
}

impl FollowPolicy {
    /// A follower for a `view` x `view` observation.
    pub fn new(view: u32) -> FollowPolicy {
        FollowPolicy {
            view: view as usize,
            pos: IVec2::ZERO,
            seen: HashMap::new(),
            visited: Default::default(),
            trail: Vec::new(),
        }
    }

    fn look(&mut self, obs: &[f32]) -> Option<IVec2> {
        let r = (self.view / 2) as i32;
        let mut target = None;
        for row in 0..self.view {
            for col in 0..self.view {
                let v = obs[row * self.view + col];
                let d = IVec2::new(col as i32 - r, row as i32 - r);
                let cell = self.pos + d;
                self.seen.insert(cell, v > 0.25);
                if v > 0.75 {
                    let better = target.is_none_or(|t: IVec2| {
                        crate::geom::manhattan(t, self.pos) > crate::geom::manhattan(cell, self.pos)
                    });
                    if better {
                        target = Some(cell);
                    }
                }
            }
        }
        target
    }

    fn is_path(&self, c: IVec2) -> bool {
        self.seen.get(&c).copied().unwrap_or(false)
    }

    /// First step of a shortest walk from `from` to `to` (no obstacles).
    fn toward(from: IVec2, to: IVec2) -> Action {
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

    fn step(&mut self, a: Action) -> Action {
        self.pos += a.delta();
        a
    }
}

impl Policy for FollowPolicy {
    fn reset(&mut self, _start: IVec2, obs: &[f32]) {
        self.pos = IVec2::ZERO;
        self.seen.clear();
        self.visited.clear();
        self.trail.clear();
        self.look(obs);
    }

    fn act(&mut self, obs: &[f32], rng: &mut ChaCha8Rng) -> Action {
        if let Some(t) = self.look(obs) {
            return self.step(Self::toward(self.pos, t));
        }
        if !self.is_path(self.pos) {
            // walk to the nearest path cell seen (ties: a seeded random one)
            let mut best: Vec<IVec2> = Vec::new();
            let mut best_d = u32::MAX;
            let mut cells: Vec<(&IVec2, &bool)> = self.seen.iter().collect();
            cells.sort_by_key(|(c, _)| (c.y, c.x));
            for (c, &p) in cells {
                if p {
                    let d = crate::geom::manhattan(*c, self.pos);
                    if d < best_d {
                        best_d = d;
                        best.clear();
                    }
                    if d == best_d {
                        best.push(*c);
                    }
                }
            }
            if best.is_empty() {
                return self.step(Action::from_index(rng.random_range(0..Action::COUNT)));
            }
            let goal = best[rng.random_range(0..best.len())];
            return self.step(Self::toward(self.pos, goal));
        }
        if self.visited.insert(self.pos) {
            self.trail.push(self.pos);
        }
        let fresh: Vec<Action> = Action::ALL
            .into_iter()
            .filter(|a| {
                let c = self.pos + a.delta();
                self.is_path(c) && !self.visited.contains(&c)
            })
            .collect();
        if !fresh.is_empty() {
            let a = fresh[rng.random_range(0..fresh.len())];
            return self.step(a);
        }
        // dead end: go back along the trail to the latest cell with unvisited path
        // next to it, one move at a time
        let has_fresh = |c: IVec2| {
            DIRS.iter()
                .any(|&d| self.is_path(c + d) && !self.visited.contains(&(c + d)))
        };
        let goal = self.trail.iter().rev().copied().find(|&c| has_fresh(c));
        match goal {
            Some(g) => {
                // step to the neighbouring visited path cell closest (along the
                // trail order) to the goal
                let gi = self.trail.iter().position(|&c| c == g).unwrap_or(0);
                let next = Action::ALL
                    .into_iter()
                    .filter_map(|a| {
                        let c = self.pos + a.delta();
                        self.trail.iter().position(|&t| t == c).map(|i| (a, i))
                    })
                    .min_by_key(|&(_, i)| i.abs_diff(gi))
                    .map(|(a, _)| a);
                self.step(next.unwrap_or_else(|| Self::toward(self.pos, g)))
            }
            None => self.step(Action::from_index(rng.random_range(0..Action::COUNT))),
        }
    }
}

/// One start of a set, played by a policy.
#[derive(Clone, Debug, PartialEq)]
pub struct PolicyEpisode {
    /// The policy reached the target.
    pub success: bool,
    /// Steps taken.
    pub steps: u32,
    /// How it ended.
    pub outcome: Outcome,
    /// Positions, start first.
    pub path: Vec<IVec2>,
}

/// Plays every start of `set` (worlds in `set.worlds` order) once with the
/// policy `make` builds for each world, under the rules of `config`. Start `i`
/// draws from a ChaCha8 stream of `seed` with stream number `i`.
pub fn score_policy(
    set: &TestSet,
    worlds: &[World],
    config: EnvConfig,
    seed: u64,
    make: &dyn Fn(&World) -> Box<dyn Policy>,
) -> Result<Vec<PolicyEpisode>, TaskError> {
    let mut envs = worlds
        .iter()
        .map(|w| Env::new(w, config))
        .collect::<Result<Vec<_>, _>>()?;
    let mut policies: Vec<Box<dyn Policy>> = worlds.iter().map(make).collect();
    let mut out = Vec::with_capacity(set.starts.len());
    for (i, st) in set.starts.iter().enumerate() {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(i as u64);
        let env = &mut envs[st.world];
        let policy = &mut policies[st.world];
        let obs = env.reset(st.point())?;
        policy.reset(st.point(), obs);
        let mut path = vec![st.point()];
        loop {
            let a = policy.act(env.observation(), &mut rng);
            let s = env.step(a);
            path.push(env.position());
            if s.done() {
                out.push(PolicyEpisode {
                    success: s.outcome == Outcome::Target,
                    steps: env.steps(),
                    outcome: s.outcome,
                    path,
                });
                break;
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testset::GeneratedSize;
    use crate::{Kind, WorldParams};

    fn run(set: &TestSet, make: &dyn Fn(&World) -> Box<dyn Policy>) -> Vec<PolicyEpisode> {
        let worlds: Vec<World> = set
            .worlds
            .iter()
            .map(|w| match &w.source {
                crate::testset::WorldSource::Spec(s) => s.generate(),
                _ => unreachable!(),
            })
            .collect();
        score_policy(set, &worlds, EnvConfig::default(), 1, make).unwrap()
    }

    #[test]
    fn oracle_takes_exactly_the_shortest_distance() {
        let set = TestSet::standard();
        let eps = run(&set, &|w| Box::new(OraclePolicy::new(w)));
        for (e, st) in eps.iter().zip(&set.starts) {
            assert!(e.success);
            assert_eq!(e.steps, st.distance);
        }
    }

    #[test]
    fn follow_reaches_the_target_on_every_start_of_random_worlds() {
        let size = GeneratedSize {
            worlds: 20,
            starts: 10,
            first: 0,
        };
        for kind in [Kind::OneCorner, Kind::MultiCorner] {
            let set = TestSet::generated(kind, size, &WorldParams::default()).unwrap();
            let eps = run(&set, &|_| Box::new(FollowPolicy::new(7)));
            let ok = eps.iter().filter(|e| e.success).count();
            assert_eq!(ok, eps.len(), "{kind}: {ok} of {}", eps.len());
        }
    }

    #[test]
    fn random_rarely_succeeds_and_never_learns() {
        let set = TestSet::standard();
        let eps = run(&set, &|_| Box::new(RandomPolicy));
        let ok = eps.iter().filter(|e| e.success).count();
        assert!(ok < set.starts.len() / 2, "{ok}");
    }
}
