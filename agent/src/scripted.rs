//! The scripted reference policies, scored on test sets exactly like learned
//! agents ([`crate::Evaluator::run_scripted`]):
//!
//! * [`RandomPolicy`]: a uniformly random move every step.
//! * [`OraclePolicy`]: knows the whole world and walks a shortest route (the
//!   breadth-first distances of [`worldgen::distances_to_target`]); its steps are
//!   the lower bound on any policy's.
//! * [`FollowPolicy`]: sees only what the agent sees (the view) plus its own
//!   track (its moves since the start, as a drone's odometry knows them). It walks
//!   to the path, follows it, and at a dead end turns back along its track to the
//!   last place where unvisited path continued: a depth-first search of the path,
//!   what "a human can immediately think of" (V-D (0)). When the target is in view
//!   it walks straight to it.
//! * [`Scripted::Guided`]: the follower told, at each of its choices, which way
//!   along the path the target lies (from the world's along-the-path distances,
//!   [`path_distances_to_target`]). It never turns back, so its steps are what a
//!   path follower takes when it guesses every direction right: set beside
//!   `follow`'s, they show how much of the gap to the oracle is the direction
//!   guess. Like the oracle it knows the world; no agent can be given that.
//! * [`Scripted::Shortcut`]: `follow`, but at a dead end it walks straight
//!   (across the background) to the last place where unvisited path
//!   continued, instead of back along its trail. It knows only what `follow`
//!   knows (its view and own track); set beside `follow` it shows what a
//!   cheaper turn back is worth to a searcher without the map.
//! * [`FrontierPolicy`] (`frontier`): knows what `follow` knows, and walks to
//!   the nearest *frontier* cell (a seen path cell with a neighbour not yet
//!   seen), straight across the background if need be: it turns back as soon
//!   as it sees that the path ends, and crosses straight to the other side.
//!   [`ExploringFrontier`] scores it under the protocol's epsilon.
//! * [`Scripted::Planner`]: the map reader of [`crate::planner`]: knows every
//!   pixel of the world but the target's, and the generators' rule for where
//!   the target may be, and walks the path in the order that minimises its
//!   expected steps. Set beside `follow` (same view, no map) it shows what
//!   knowing the map is worth. [`ExploringPlanner`] scores it under the
//!   protocol's epsilon.
//!
//! [`Scripted`] names them. Each draws from the random stream it is given, one
//! per start ([`crate::rng::EVAL`]` + i` of the evaluation seed, the rule every
//! evaluated policy follows).

use crate::planner::{nearest_target, toward, view_cells, PathMap, PlannerPolicy};
use crate::policy::Policy;
use crate::seen_path::{SeenPath, PATH_ABOVE};
use crate::Error;
use glam::IVec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, HashSet};
use worldgen::task::Action;
use worldgen::World;

/// A scripted reference policy, by name.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Serialize,
    Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum Scripted {
    /// A uniformly random move every step ([`RandomPolicy`]).
    Random,
    /// A shortest route, knowing the whole world ([`OraclePolicy`]).
    Oracle,
    /// Follows the path by view and own track, turning back at dead ends
    /// ([`FollowPolicy`]).
    Follow,
    /// The follower, told at each choice which way along the path the target
    /// lies ([`FollowPolicy::guided`]).
    Guided,
    /// The follower, turning back straight across the background rather
    /// than along its trail ([`FollowPolicy::shortcut`]).
    Shortcut,
    /// Walks to the nearest frontier of the path seen so far, by view and own
    /// track ([`FrontierPolicy`]).
    Frontier,
    /// The frontier explorer that knows the path is one chain and moves only
    /// as far as its view needs ([`FrontierPolicy::sweeping`]).
    FrontierSweep,
    /// Knows the map but not the target, and walks the path in the order
    /// that minimises its expected steps ([`crate::planner::PlannerPolicy`]).
    Planner,
    /// The map reader's plan, walked by the view: for each cell of its plan
    /// only as far as it must to see what that cell would show, so that it
    /// cuts the path's corners ([`crate::planner::PlannerPolicy::sweeping`]).
    PlannerSweep,
}

impl Scripted {
    /// Every scripted policy, in the order they are listed.
    pub const ALL: [Scripted; 9] = [
        Scripted::Random,
        Scripted::Oracle,
        Scripted::Follow,
        Scripted::Guided,
        Scripted::Shortcut,
        Scripted::Frontier,
        Scripted::FrontierSweep,
        Scripted::Planner,
        Scripted::PlannerSweep,
    ];

    /// The reference policies every generalization experiment scores beside
    /// its agents (`guided`, `shortcut`, `frontier` and `planner` are scored
    /// on their own, by name).
    pub const REFERENCES: [Scripted; 3] = [Scripted::Random, Scripted::Oracle, Scripted::Follow];

    /// Its name, as `bench-suite run --agent` takes it: `random`, `oracle`,
    /// `follow`, `guided`, `shortcut`, `frontier`, `frontier-sweep`,
    /// `planner` or `planner-sweep`.
    pub fn name(self) -> &'static str {
        match self {
            Scripted::Random => "random",
            Scripted::Oracle => "oracle",
            Scripted::Follow => "follow",
            Scripted::Guided => "guided",
            Scripted::Shortcut => "shortcut",
            Scripted::Frontier => "frontier",
            Scripted::FrontierSweep => "frontier-sweep",
            Scripted::Planner => "planner",
            Scripted::PlannerSweep => "planner-sweep",
        }
    }

    /// The policy called `name` ([`Scripted::name`]).
    pub fn from_name(name: &str) -> Option<Scripted> {
        Scripted::ALL.into_iter().find(|s| s.name() == name)
    }

    /// One line on what it does.
    pub fn description(self) -> &'static str {
        match self {
            Scripted::Random => "a uniformly random move every step",
            Scripted::Oracle => "a shortest route, knowing the whole world",
            Scripted::Follow => "follows the path by view and own track, turns back at dead ends",
            Scripted::Guided => {
                "follow, told at each choice which way along the path the target lies"
            }
            Scripted::Shortcut => {
                "follow, but turns back straight across the background, not along its trail"
            }
            Scripted::Frontier => {
                "walks to the nearest seen path cell with unseen neighbours, by view and own track"
            }
            Scripted::FrontierSweep => {
                "frontier, knowing the path is one chain, walking only as far as its view needs"
            }
            Scripted::Planner => {
                "knows the map but not the target; walks the path in the order of least expected steps"
            }
            Scripted::PlannerSweep => {
                "planner, but walks only as far as its view needs, cutting the path's corners"
            }
        }
    }
}

/// Builds the scripted policy of one start: what [`Scripted`] needs of the
/// worlds is computed once (the oracle's distances), then each start gets a
/// fresh policy.
#[derive(Clone, Debug)]
pub struct ScriptedFactory {
    kind: Scripted,
    view: u32,
    /// The oracle's distances to the target (for `guided`, along the path),
    /// per world; empty for the others.
    distances: Vec<Vec<u32>>,
    /// For `planner`, the map of each world (`None` where its path is not one
    /// chain: there the planner follows, as `follow` does); empty for the others.
    maps: Vec<Option<PathMap>>,
}

impl ScriptedFactory {
    /// The factory of `kind` on `worlds` (their order is the world index of a
    /// start), for a `view` x `view` observation.
    pub fn new(kind: Scripted, worlds: &[World], view: u32) -> ScriptedFactory {
        let distances = match kind {
            Scripted::Oracle => worlds.iter().map(worldgen::distances_to_target).collect(),
            Scripted::Guided => worlds.iter().map(path_distances_to_target).collect(),
            _ => Vec::new(),
        };
        let maps = match kind {
            Scripted::Planner | Scripted::PlannerSweep => worlds
                .iter()
                .map(|w| PathMap::from_world(w, view))
                .collect(),
            _ => Vec::new(),
        };
        ScriptedFactory {
            kind,
            view,
            distances,
            maps,
        }
    }

    /// The policy for a start at `start` of `world` (index `world_index` of the
    /// factory's worlds), drawing from `rng`.
    pub fn make<'a>(
        &'a self,
        world: &'a World,
        world_index: usize,
        start: IVec2,
        rng: ChaCha8Rng,
    ) -> Box<dyn Policy + 'a> {
        match self.kind {
            Scripted::Random => Box::new(RandomPolicy::new(rng)),
            Scripted::Oracle => Box::new(OraclePolicy::new(
                world,
                &self.distances[world_index],
                start,
            )),
            Scripted::Follow => Box::new(FollowPolicy::new(self.view, rng)),
            Scripted::Guided => Box::new(FollowPolicy::guided(
                self.view,
                rng,
                world,
                &self.distances[world_index],
                start,
            )),
            Scripted::Shortcut => Box::new(FollowPolicy::shortcut(self.view, rng)),
            Scripted::Frontier => Box::new(FrontierPolicy::new(self.view, rng)),
            Scripted::FrontierSweep => Box::new(FrontierPolicy::sweeping(self.view, rng)),
            Scripted::Planner => match &self.maps[world_index] {
                Some(map) => Box::new(PlannerPolicy::new(map, start, self.view)),
                None => Box::new(FollowPolicy::new(self.view, rng)),
            },
            Scripted::PlannerSweep => match &self.maps[world_index] {
                Some(map) => Box::new(PlannerPolicy::sweeping(map, start, self.view)),
                None => Box::new(FollowPolicy::new(self.view, rng)),
            },
        }
    }
}

/// A uniformly random move every step.
#[derive(Clone, Debug)]
pub struct RandomPolicy {
    rng: ChaCha8Rng,
}

impl RandomPolicy {
    /// Moves drawn from `rng`.
    pub fn new(rng: ChaCha8Rng) -> RandomPolicy {
        RandomPolicy { rng }
    }

    fn draw(&mut self) -> Action {
        Action::from_index(self.rng.random_range(0..Action::COUNT))
    }
}

impl Policy for RandomPolicy {
    fn begin_episode(&mut self, _obs: &[f32]) -> Result<Action, Error> {
        Ok(self.draw())
    }
    fn step(&mut self, _reward: f32, _obs: &[f32]) -> Result<Action, Error> {
        Ok(self.draw())
    }
}

/// Walks a shortest route to the target, knowing the whole world. Ties between
/// equally short moves go to the first in action order.
#[derive(Clone, Debug)]
pub struct OraclePolicy<'a> {
    world: &'a World,
    dist: &'a [u32],
    pos: IVec2,
}

impl<'a> OraclePolicy<'a> {
    /// The oracle of `world`, whose breadth-first distances to the target
    /// ([`worldgen::distances_to_target`]) are `dist`, starting at `start`.
    pub fn new(world: &'a World, dist: &'a [u32], start: IVec2) -> OraclePolicy<'a> {
        OraclePolicy {
            world,
            dist,
            pos: start,
        }
    }

    fn choose(&mut self) -> Action {
        let best = Action::ALL
            .into_iter()
            .filter(|a| self.world.contains(self.pos + a.delta()))
            .min_by_key(|a| self.dist[self.world.index(self.pos + a.delta())])
            .unwrap_or(Action::Up);
        self.pos += best.delta();
        best
    }
}

impl Policy for OraclePolicy<'_> {
    fn begin_episode(&mut self, _obs: &[f32]) -> Result<Action, Error> {
        Ok(self.choose())
    }
    fn step(&mut self, _reward: f32, _obs: &[f32]) -> Result<Action, Error> {
        Ok(self.choose())
    }
}

/// Moves from every cell to the nearest target cell walking on path and target
/// cells only (breadth-first, the agent's four moves); `u32::MAX` for background
/// cells and for path cells cut off from every target. Row-major, one entry per
/// cell. [`Scripted::Guided`] steers by it.
pub fn path_distances_to_target(world: &World) -> Vec<u32> {
    let mut dist = vec![u32::MAX; world.cells().len()];
    let mut queue = std::collections::VecDeque::new();
    for t in world.targets() {
        dist[world.index(t)] = 0;
        queue.push_back(t);
    }
    while let Some(p) = queue.pop_front() {
        let dp = dist[world.index(p)];
        for d in worldgen::geom::DIRS {
            let q = p + d;
            if world.contains(q) && world.get(q) != worldgen::Cell::Background {
                let j = world.index(q);
                if dist[j] == u32::MAX {
                    dist[j] = dp + 1;
                    queue.push_back(q);
                }
            }
        }
    }
    dist
}

/// What [`FollowPolicy::guided`] is told: the world's along-the-path distances
/// and where the start is on the map.
#[derive(Clone, Debug)]
struct Guide<'a> {
    world: &'a World,
    dist: &'a [u32],
    start: IVec2,
}

impl Guide<'_> {
    /// The along-the-path distance of `cell` (relative to the start).
    fn distance(&self, cell: IVec2) -> u32 {
        let p = self.start + cell;
        if self.world.contains(p) {
            self.dist[self.world.index(p)]
        } else {
            u32::MAX
        }
    }
}

/// Follows the path by what it sees and where it has been (see the module docs).
/// Positions are kept relative to the start: the policy never knows where on the
/// map it is (unless it is [`FollowPolicy::guided`]).
#[derive(Clone, Debug)]
pub struct FollowPolicy<'a> {
    /// Its tie-breaking and fallback draws.
    rng: ChaCha8Rng,
    view: usize,
    /// Own position relative to the start.
    pos: IVec2,
    /// Cells seen so far, relative to the start: true for path (or target).
    seen: HashMap<IVec2, bool>,
    /// Path cells stood on.
    visited: HashSet<IVec2>,
    /// Own path cells in the order first stood on, for turning back.
    trail: Vec<IVec2>,
    /// For [`FollowPolicy::guided`]: which way the target lies.
    guide: Option<Guide<'a>>,
    /// For [`FollowPolicy::shortcut`]: turn back straight, not along the trail.
    shortcut: bool,
    /// The trail cell it is walking straight back to, when turning back
    /// with `shortcut`.
    heading: Option<IVec2>,
}

impl<'a> FollowPolicy<'a> {
    /// A follower for a `view` x `view` observation, drawing from `rng`.
    pub fn new(view: u32, rng: ChaCha8Rng) -> FollowPolicy<'a> {
        FollowPolicy {
            rng,
            view: view as usize,
            pos: IVec2::ZERO,
            seen: HashMap::new(),
            visited: Default::default(),
            trail: Vec::new(),
            guide: None,
            shortcut: false,
            heading: None,
        }
    }

    /// The follower of [`FollowPolicy::new`], but at a dead end it walks
    /// straight (the shortest walk, across the background) to the latest
    /// cell of its trail with unvisited path next to it, instead of back
    /// along the trail; it knows that cell's place from its own track. On the
    /// way it goes for the target if it sees it, and nothing else.
    pub fn shortcut(view: u32, rng: ChaCha8Rng) -> FollowPolicy<'a> {
        FollowPolicy {
            shortcut: true,
            ..FollowPolicy::new(view, rng)
        }
    }

    /// The follower of [`FollowPolicy::new`], told which way the target lies:
    /// where it would draw among fresh path cells next to it, or among the
    /// nearest path cells seen, it takes the one nearest the target along the
    /// path (`dist`, from [`path_distances_to_target`] of `world`), and only
    /// among equally near ones does it draw. `start` is where the episode
    /// starts on `world`.
    pub fn guided(
        view: u32,
        rng: ChaCha8Rng,
        world: &'a World,
        dist: &'a [u32],
        start: IVec2,
    ) -> FollowPolicy<'a> {
        FollowPolicy {
            guide: Some(Guide { world, dist, start }),
            ..FollowPolicy::new(view, rng)
        }
    }

    /// Keeps those of `cells` nearest the target along the path, when guided.
    fn steer(&self, cells: &mut Vec<IVec2>) {
        if let Some(g) = &self.guide {
            if let Some(best) = cells.iter().map(|&c| g.distance(c)).min() {
                cells.retain(|&c| g.distance(c) == best);
            }
        }
    }

    fn look(&mut self, obs: &[f32]) -> Option<IVec2> {
        for (cell, v) in view_cells(obs, self.view, self.pos) {
            self.seen.insert(cell, v > PATH_ABOVE);
        }
        nearest_target(obs, self.view, self.pos)
    }

    fn is_path(&self, c: IVec2) -> bool {
        self.seen.get(&c).copied().unwrap_or(false)
    }

    fn step(&mut self, a: Action) -> Action {
        self.pos += a.delta();
        a
    }
}

impl FollowPolicy<'_> {
    /// Forgets the last episode and looks at the first observation.
    fn reset(&mut self, obs: &[f32]) {
        self.pos = IVec2::ZERO;
        self.seen.clear();
        self.visited.clear();
        self.trail.clear();
        self.heading = None;
        self.look(obs);
    }

    /// The next move, given the current observation.
    fn choose(&mut self, obs: &[f32]) -> Action {
        if let Some(t) = self.look(obs) {
            return self.step(toward(self.pos, t));
        }
        if let Some(g) = self.heading {
            if g != self.pos {
                return self.step(toward(self.pos, g));
            }
            self.heading = None;
        }
        if !self.is_path(self.pos) {
            // walk to the nearest path cell seen (ties: a seeded random one)
            let mut best: Vec<IVec2> = Vec::new();
            let mut best_d = u32::MAX;
            let mut cells: Vec<(&IVec2, &bool)> = self.seen.iter().collect();
            cells.sort_by_key(|(c, _)| (c.y, c.x));
            for (c, &p) in cells {
                if p {
                    let d = worldgen::geom::manhattan(*c, self.pos);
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
                let a = Action::from_index(self.rng.random_range(0..Action::COUNT));
                return self.step(a);
            }
            self.steer(&mut best);
            let goal = best[self.rng.random_range(0..best.len())];
            return self.step(toward(self.pos, goal));
        }
        if self.visited.insert(self.pos) {
            self.trail.push(self.pos);
        }
        let mut fresh: Vec<IVec2> = Action::ALL
            .into_iter()
            .map(|a| self.pos + a.delta())
            .filter(|&c| self.is_path(c) && !self.visited.contains(&c))
            .collect();
        self.steer(&mut fresh);
        if !fresh.is_empty() {
            let c = fresh[self.rng.random_range(0..fresh.len())];
            return self.step(toward(self.pos, c));
        }
        // dead end: go back along the trail to the latest cell with unvisited path
        // next to it, one move at a time
        let has_fresh = |c: IVec2| {
            worldgen::geom::DIRS
                .iter()
                .any(|&d| self.is_path(c + d) && !self.visited.contains(&(c + d)))
        };
        let goal = self.trail.iter().rev().copied().find(|&c| has_fresh(c));
        match goal {
            Some(g) if self.shortcut => {
                self.heading = Some(g);
                self.step(toward(self.pos, g))
            }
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
                self.step(next.unwrap_or_else(|| toward(self.pos, g)))
            }
            None => {
                let a = Action::from_index(self.rng.random_range(0..Action::COUNT));
                self.step(a)
            }
        }
    }
}

impl Policy for FollowPolicy<'_> {
    fn begin_episode(&mut self, obs: &[f32]) -> Result<Action, Error> {
        self.reset(obs);
        Ok(self.choose(obs))
    }
    fn step(&mut self, _reward: f32, obs: &[f32]) -> Result<Action, Error> {
        Ok(self.choose(obs))
    }
}

/// Explores the path by its frontier, knowing only what `follow` knows (its
/// view and own track): at each step it walks (the shortest walk, across the
/// background if need be) towards the nearest *frontier* cell, a path cell
/// seen with a neighbour not yet seen, and straight to the target once it is
/// in view. Walking along the path the frontier is at the view's edge ahead;
/// when the path's end comes into view there is none left on that side, so
/// it turns back at once and crosses straight to the frontier on the other
/// side, instead of walking to the end and back along its trail as `follow`
/// does. Ties between equally near frontier cells are drawn from its stream
/// (the cells in row order).
///
/// [`FrontierPolicy::sweeping`] (`frontier-sweep`) knows one rule of the
/// generators more, that the path is one chain without branches, and moves
/// only as far as its view needs:
/// * a frontier cell is a seen path cell with fewer than two seen path
///   neighbours (an open end of a stretch seen) and a neighbour not yet seen
///   (where it finds none, a seen path cell with an unseen neighbour, as
///   `frontier`);
/// * it walks to the nearest position whose view takes in an unseen
///   neighbour of a frontier cell, not to the cell itself, and keeps that
///   neighbour as its aim until it is seen;
/// * of equally near neighbours it takes one that lies straight on from an
///   end's one seen path neighbour (the path going on without a turn)
///   first, then draws from its stream.
///
/// So at a corner it turns as soon as it sees the path turn, and it crosses
/// back only until its view reaches the other end.
#[derive(Clone, Debug)]
pub struct FrontierPolicy {
    rng: ChaCha8Rng,
    view: usize,
    /// Own position relative to the start.
    pos: IVec2,
    /// The path seen so far, relative to the start, and its frontier.
    track: SeenPath,
    /// The frontier cell it is walking to (`frontier`), or the unseen cell
    /// next to a frontier cell its view is to take in (`frontier-sweep`).
    goal: Option<IVec2>,
    /// Whether it sweeps ([`FrontierPolicy::sweeping`]).
    sweep: bool,
}

impl FrontierPolicy {
    /// A frontier explorer for a `view` x `view` observation, drawing its
    /// ties from `rng`.
    pub fn new(view: u32, rng: ChaCha8Rng) -> FrontierPolicy {
        FrontierPolicy {
            rng,
            view: view as usize,
            pos: IVec2::ZERO,
            track: SeenPath::default(),
            goal: None,
            sweep: false,
        }
    }

    /// The sweeping explorer (see the type's doc), drawing its ties from
    /// `rng`.
    pub fn sweeping(view: u32, rng: ChaCha8Rng) -> FrontierPolicy {
        FrontierPolicy {
            sweep: true,
            ..FrontierPolicy::new(view, rng)
        }
    }

    fn is_path(&self, c: IVec2) -> bool {
        self.track.is_path(c)
    }

    /// Records the view; returns the nearest target cell in it.
    fn look(&mut self, obs: &[f32]) -> Option<IVec2> {
        self.track.look(obs, self.view, self.pos);
        nearest_target(obs, self.view, self.pos)
    }

    /// Tells it that `taken` was executed instead of the `chosen` action it
    /// returned last (an exploring wrapper's random move), so that its own
    /// track stays true.
    pub fn took(&mut self, chosen: Action, taken: Action) {
        self.pos += taken.delta() - chosen.delta();
    }

    /// The nearest frontier cell, kept while it is still frontier.
    fn frontier_goal(&mut self) -> Option<IVec2> {
        let keep = self
            .goal
            .filter(|g| *g != self.pos && self.track.is_frontier(*g));
        keep.or_else(|| {
            let d = |&(y, x): &(i32, i32)| worldgen::geom::manhattan(IVec2::new(x, y), self.pos);
            let best = self.track.frontier().iter().map(d).min()?;
            let near: Vec<(i32, i32)> = self
                .track
                .frontier()
                .iter()
                .copied()
                .filter(|c| d(c) == best)
                .collect();
            let (y, x) = near[self.rng.random_range(0..near.len())];
            Some(IVec2::new(x, y))
        })
    }

    /// The nearest position from which the view takes in `u`.
    fn in_view_of(&self, u: IVec2) -> IVec2 {
        let r = IVec2::splat((self.view / 2) as i32);
        self.pos.clamp(u - r, u + r)
    }

    /// The unseen neighbour of a frontier cell to take into view, kept while
    /// it is unseen (see [`FrontierPolicy::sweeping`]).
    fn sweep_goal(&mut self) -> Option<IVec2> {
        if let Some(u) = self.goal.filter(|u| !self.track.is_seen(*u)) {
            return Some(u);
        }
        let cells: Vec<IVec2> = self
            .track
            .frontier()
            .iter()
            .map(|&(y, x)| IVec2::new(x, y))
            .collect();
        let ends: Vec<IVec2> = cells
            .iter()
            .copied()
            .filter(|&c| {
                worldgen::geom::DIRS
                    .iter()
                    .filter(|&&d| self.is_path(c + d))
                    .count()
                    < 2
            })
            .collect();
        let from = if ends.is_empty() { cells } else { ends };
        // unseen neighbours, in the frontier's row order, then DIRS order;
        // each marked when it lies straight on from an end's one seen path
        // neighbour (the path going on without a turn)
        let mut unseen: Vec<(IVec2, bool)> = Vec::new();
        for c in from {
            let back: Vec<IVec2> = worldgen::geom::DIRS
                .iter()
                .map(|&d| c + d)
                .filter(|&q| self.is_path(q))
                .collect();
            for &d in &worldgen::geom::DIRS {
                let u = c + d;
                let straight = back.len() == 1 && u == c + (c - back[0]);
                if self.track.is_seen(u) {
                    continue;
                }
                match unseen.iter_mut().find(|(v, _)| *v == u) {
                    Some(v) => v.1 |= straight,
                    None => unseen.push((u, straight)),
                }
            }
        }
        // the nearest to take into view; of those, straight on first (corners
        // are rare), then a draw
        let d = |u: &IVec2| worldgen::geom::manhattan(self.in_view_of(*u), self.pos);
        let best = unseen.iter().map(|(u, s)| (d(u), !s)).min()?;
        let near: Vec<IVec2> = unseen
            .iter()
            .filter(|(u, s)| (d(u), !s) == best)
            .map(|&(u, _)| u)
            .collect();
        Some(near[self.rng.random_range(0..near.len())])
    }

    fn choose(&mut self, obs: &[f32]) -> Action {
        let a = match self.look(obs) {
            Some(t) => toward(self.pos, t),
            None => {
                let goal = if self.sweep {
                    self.sweep_goal()
                } else {
                    self.frontier_goal()
                };
                self.goal = goal;
                let to = if self.sweep {
                    goal.map(|u| self.in_view_of(u))
                } else {
                    goal
                };
                match to {
                    Some(g) if g != self.pos => toward(self.pos, g),
                    // on the frontier cell itself, or no frontier: a random move
                    _ => Action::from_index(self.rng.random_range(0..Action::COUNT)),
                }
            }
        };
        self.pos += a.delta();
        a
    }
}

impl Policy for FrontierPolicy {
    fn begin_episode(&mut self, obs: &[f32]) -> Result<Action, Error> {
        self.pos = IVec2::ZERO;
        self.track.clear();
        self.goal = None;
        Ok(self.choose(obs))
    }
    fn step(&mut self, _reward: f32, obs: &[f32]) -> Result<Action, Error> {
        Ok(self.choose(obs))
    }
}

/// A scripted searcher that keeps its own track and can be told that another
/// move than the one it chose was executed.
pub trait Retrack: Policy {
    /// `taken` was executed instead of the `chosen` action it returned last
    /// (an exploring wrapper's random move): it moves its own track.
    fn took(&mut self, chosen: Action, taken: Action);
}

impl Retrack for FrontierPolicy {
    fn took(&mut self, chosen: Action, taken: Action) {
        FrontierPolicy::took(self, chosen, taken);
    }
}

impl Retrack for OraclePolicy<'_> {
    fn took(&mut self, chosen: Action, taken: Action) {
        self.pos += taken.delta() - chosen.delta();
    }
}

impl Retrack for PlannerPolicy {
    fn took(&mut self, chosen: Action, taken: Action) {
        PlannerPolicy::took(self, chosen, taken);
    }
}

/// A scripted searcher under exploration: with probability `epsilon` (one
/// draw a step from its own stream) a uniformly random move instead of the
/// searcher's, which it is told of ([`Retrack::took`]) so that its track
/// stays true. The protocol's epsilon-greedy scoring, for a scripted
/// searcher.
#[derive(Clone, Debug)]
pub struct Exploring<P> {
    inner: P,
    rng: ChaCha8Rng,
    epsilon: f32,
}

/// [`FrontierPolicy`] under the protocol's exploration.
pub type ExploringFrontier = Exploring<FrontierPolicy>;

/// [`OraclePolicy`] under the protocol's exploration: it walks a shortest
/// route from wherever each random move leaves it, so its steps are what the
/// exploration costs a searcher that knows the target (a yardstick, not
/// proven the fewest: near the border a random move can end an episode).
pub type ExploringOracle<'a> = Exploring<OraclePolicy<'a>>;

/// [`PlannerPolicy`] under the protocol's exploration. It does not plan again
/// after a random move: it walks back to the waypoint it was heading for, so
/// its steps bound from above what a map reader needs under exploration.
pub type ExploringPlanner = Exploring<PlannerPolicy>;

impl<P: Retrack> Exploring<P> {
    /// `inner`, exploring with probability `epsilon`, drawing from `rng`.
    pub fn new(inner: P, rng: ChaCha8Rng, epsilon: f32) -> Exploring<P> {
        Exploring {
            inner,
            rng,
            epsilon,
        }
    }

    fn maybe(&mut self, chosen: Action) -> Action {
        if self.rng.random::<f32>() < self.epsilon {
            let taken = Action::from_index(self.rng.random_range(0..Action::COUNT));
            self.inner.took(chosen, taken);
            taken
        } else {
            chosen
        }
    }
}

impl<P: Retrack> Policy for Exploring<P> {
    fn begin_episode(&mut self, obs: &[f32]) -> Result<Action, Error> {
        let a = self.inner.begin_episode(obs)?;
        Ok(self.maybe(a))
    }
    fn step(&mut self, reward: f32, obs: &[f32]) -> Result<Action, Error> {
        let a = self.inner.step(reward, obs)?;
        Ok(self.maybe(a))
    }
}
