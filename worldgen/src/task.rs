//! The task's rules: [`Env`] steps an agent through a [`World`], in the shape
//! Gymnasium users know (`reset` gives the first observation, `step` gives
//! observation, reward, `terminated` and `truncated`). [`StartSampler`] draws
//! starts by the start rule, with the expansive schedule of II-E.
//!
//! Rules (III-B):
//! * Four actions move one pixel: up, down, left, right.
//! * Stepping onto a target pixel gives [`EnvConfig::target_reward`] and terminates.
//! * Stepping off the map terminates with reward 0.
//! * The `max_steps`-th step (default 500) that does neither truncates with reward 0.
//! * The observation is the `view` x `view` window centred on the agent, outside
//!   the map read as background, as intensities 0 (background), 0.5 (path) and 1
//!   (target), row-major from the top-left. Stepping does not allocate.
//! * Reward shaping (IV-D) adds to that reward, each term off (0) by default.

use crate::cell::Cell;
use crate::path::{distances_to_target, is_valid_start};
use crate::world::World;
use glam::IVec2;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// One of the four moves. The discriminant is the action's index in Q-value order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(u8)]
pub enum Action {
    /// One pixel up (row - 1).
    Up = 0,
    /// One pixel down (row + 1).
    Down = 1,
    /// One pixel left (column - 1).
    Left = 2,
    /// One pixel right (column + 1).
    Right = 3,
}

impl Action {
    /// All actions in index order.
    pub const ALL: [Action; 4] = [Action::Up, Action::Down, Action::Left, Action::Right];
    /// Number of actions.
    pub const COUNT: usize = 4;

    /// The action of index `i` (0..4); panics on other values.
    pub fn from_index(i: usize) -> Action {
        Action::ALL[i]
    }

    /// The index of the action, 0..4.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The move as a vector (`y` grows downwards).
    pub fn delta(self) -> IVec2 {
        crate::geom::DIRS[self.index()]
    }
}

/// Extra reward terms of IV-D, each 0 (off) by default.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Shaping {
    /// (a) Reward added on every step that ends on a path (gray) pixel.
    pub on_path: f32,
    /// (b) Factor times the sum of the new observation's intensities, added on every step.
    pub view_sum: f32,
    /// (c) Reward added (use a negative value for a penalty) when the agent leaves
    /// the map or runs out of steps.
    pub failure: f32,
}

/// The rules' parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    /// Side of the square view, in pixels; odd (default 7).
    pub view: u32,
    /// Steps after which an episode is truncated (default 500).
    pub max_steps: u32,
    /// Reward for stepping onto a target pixel (default 1).
    pub target_reward: f32,
    /// Optional shaping terms (all off by default).
    pub shaping: Shaping,
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            view: 7,
            max_steps: 500,
            target_reward: 1.0,
            shaping: Shaping::default(),
        }
    }
}

/// Errors of setting up the task.
#[derive(Debug, thiserror::Error, Clone, PartialEq, Eq)]
pub enum TaskError {
    /// The view size is even or zero.
    #[error("view size {0} must be odd and at least 1, for example 7")]
    BadView(u32),
    /// `max_steps` is zero.
    #[error("max_steps must be at least 1")]
    BadMaxSteps,
    /// The world has no valid start for this view.
    #[error("the world has no valid start: no cell sees the path without seeing the target")]
    NoStart,
    /// A start is outside the map.
    #[error("start ({0}, {1}) is outside the map")]
    StartOutside(i32, i32),
}

/// How an episode stands after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Outcome {
    /// The episode goes on.
    Running,
    /// The agent stepped onto a target pixel (terminated).
    Target,
    /// The agent stepped off the map (terminated).
    OutOfBounds,
    /// The step limit was reached (truncated).
    TimeLimit,
}

/// What one step returns besides the observation ([`Env::observation`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// Reward of this step, shaping included.
    pub reward: f32,
    /// The episode ended in a terminal state (target or off the map).
    pub terminated: bool,
    /// The episode was cut by the step limit.
    pub truncated: bool,
    /// Why the episode stands as it does.
    pub outcome: Outcome,
}

impl Step {
    /// True when the episode is over (terminated or truncated).
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// The environment: one world, one agent position.
#[derive(Clone, Debug)]
pub struct Env {
    config: EnvConfig,
    width: i32,
    height: i32,
    /// Padding around the map in `grid`, in cells: half the view plus one, so the
    /// view of a position one step off the map still reads inside `grid`.
    pad: i32,
    /// Row stride of `grid`.
    stride: usize,
    /// Intensities of the padded map, row-major.
    grid: Vec<f32>,
    /// Cells of the map (unpadded), for the target test.
    cells: Vec<Cell>,
    pos: IVec2,
    steps: u32,
    obs: Vec<f32>,
}

impl Env {
    /// An environment on `world`. The agent is placed by [`Env::reset`].
    pub fn new(world: &World, config: EnvConfig) -> Result<Env, TaskError> {
        if config.view.is_multiple_of(2) {
            return Err(TaskError::BadView(config.view));
        }
        if config.max_steps == 0 {
            return Err(TaskError::BadMaxSteps);
        }
        let (width, height) = (world.width() as i32, world.height() as i32);
        let pad = (config.view / 2) as i32 + 1;
        let stride = (width + 2 * pad) as usize;
        let mut grid = vec![0.0f32; stride * (height + 2 * pad) as usize];
        for p in world.points() {
            grid[(p.y + pad) as usize * stride + (p.x + pad) as usize] = world.get(p).intensity();
        }
        let n = (config.view * config.view) as usize;
        Ok(Env {
            config,
            width,
            height,
            pad,
            stride,
            grid,
            cells: world.cells().to_vec(),
            pos: IVec2::ZERO,
            steps: 0,
            obs: vec![0.0; n],
        })
    }

    /// The rules' parameters.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// Length of an observation: `view * view`.
    pub fn observation_len(&self) -> usize {
        self.obs.len()
    }

    /// Starts an episode at `start` and returns the first observation.
    pub fn reset(&mut self, start: IVec2) -> Result<&[f32], TaskError> {
        if start.x < 0 || start.y < 0 || start.x >= self.width || start.y >= self.height {
            return Err(TaskError::StartOutside(start.x, start.y));
        }
        self.pos = start;
        self.steps = 0;
        self.fill_obs();
        Ok(&self.obs)
    }

    /// Moves the agent one pixel and applies the rules.
    pub fn step(&mut self, action: Action) -> Step {
        self.pos += action.delta();
        self.steps += 1;
        self.fill_obs();
        let inside = self.pos.x >= 0
            && self.pos.y >= 0
            && self.pos.x < self.width
            && self.pos.y < self.height;
        let cell = if inside {
            self.cells[(self.pos.y * self.width + self.pos.x) as usize]
        } else {
            Cell::Background
        };
        let s = &self.config.shaping;
        let mut reward = 0.0;
        let outcome = if cell == Cell::Target {
            reward += self.config.target_reward;
            Outcome::Target
        } else if !inside {
            reward += s.failure;
            Outcome::OutOfBounds
        } else if self.steps >= self.config.max_steps {
            reward += s.failure;
            Outcome::TimeLimit
        } else {
            Outcome::Running
        };
        if s.on_path != 0.0 && cell == Cell::Path {
            reward += s.on_path;
        }
        if s.view_sum != 0.0 {
            reward += s.view_sum * self.obs.iter().sum::<f32>();
        }
        Step {
            reward,
            terminated: matches!(outcome, Outcome::Target | Outcome::OutOfBounds),
            truncated: outcome == Outcome::TimeLimit,
            outcome,
        }
    }

    /// The current observation.
    pub fn observation(&self) -> &[f32] {
        &self.obs
    }

    /// The agent's position (may be one step off the map after leaving it).
    pub fn position(&self) -> IVec2 {
        self.pos
    }

    /// Steps taken in this episode.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    fn fill_obs(&mut self) {
        let v = self.config.view as usize;
        let r = (v / 2) as i32;
        let x0 = (self.pos.x - r + self.pad) as usize;
        let y0 = (self.pos.y - r + self.pad) as usize;
        match v {
            // fixed-size rows compile to a few vector moves instead of memcpy calls
            // (about 2x faster steps for the default view)
            7 => self.fill_rows::<7>(x0, y0),
            _ => {
                for (row, out) in self.obs.chunks_exact_mut(v).enumerate() {
                    let at = (y0 + row) * self.stride + x0;
                    out.copy_from_slice(&self.grid[at..at + v]);
                }
            }
        }
    }

    fn fill_rows<const V: usize>(&mut self, x0: usize, y0: usize) {
        for (row, out) in self.obs.chunks_exact_mut(V).enumerate() {
            let at = (y0 + row) * self.stride + x0;
            let src: &[f32; V] = self.grid[at..at + V].try_into().expect("view row in grid");
            let out: &mut [f32; V] = out.try_into().expect("view row");
            *out = *src;
        }
    }
}

/// Draws training starts by the start rule (III-B), with expansive sampling (II-E).
///
/// Schedule: starts are ranked by their shortest distance to the target. In
/// episode `e` (counted from 0) of an expansion over `K` episodes, a start is drawn
/// uniformly from those whose distance is at most
/// `d_min + (d_max - d_min) * (e + 1) / K`, where `d_min` and `d_max` are the least
/// and greatest distance of any valid start; from episode `K - 1` on that is every
/// valid start. With `K = 0` every episode draws from all valid starts.
#[derive(Clone, Debug)]
pub struct StartSampler {
    /// Valid starts sorted by (distance, row, column).
    starts: Vec<(u32, IVec2)>,
    expansion: u32,
}

impl StartSampler {
    /// The valid starts of `world` for a `view`-wide view, expanding over `expansion` episodes.
    pub fn new(world: &World, view: u32, expansion: u32) -> Result<StartSampler, TaskError> {
        if view.is_multiple_of(2) {
            return Err(TaskError::BadView(view));
        }
        let dist = distances_to_target(world);
        let mut starts: Vec<(u32, IVec2)> = world
            .points()
            .filter(|&p| is_valid_start(world, p, view))
            .map(|p| (dist[world.index(p)], p))
            .collect();
        if starts.is_empty() {
            return Err(TaskError::NoStart);
        }
        starts.sort_by_key(|&(d, p)| (d, p.y, p.x));
        Ok(StartSampler { starts, expansion })
    }

    /// Number of valid starts.
    pub fn len(&self) -> usize {
        self.starts.len()
    }

    /// Always false: a sampler has at least one start.
    pub fn is_empty(&self) -> bool {
        self.starts.is_empty()
    }

    /// How many of the closest starts episode `episode` draws from.
    pub fn pool_size(&self, episode: u32) -> usize {
        if self.expansion == 0 || episode + 1 >= self.expansion {
            return self.starts.len();
        }
        let d_min = self.starts[0].0 as u64;
        let d_max = self.starts[self.starts.len() - 1].0 as u64;
        let limit = d_min + (d_max - d_min) * (episode as u64 + 1) / self.expansion as u64;
        self.starts.partition_point(|&(d, _)| d as u64 <= limit)
    }

    /// Draws the start of episode `episode`.
    pub fn sample<R: Rng + ?Sized>(&self, episode: u32, rng: &mut R) -> IVec2 {
        let n = self.pool_size(episode);
        self.starts[rng.random_range(0..n)].1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::WorldSpec;

    fn env() -> Env {
        Env::new(&WorldSpec::static_world().generate(), EnvConfig::default()).unwrap()
    }

    #[test]
    fn stepping_onto_the_target_terminates_with_reward_one() {
        let mut e = env();
        e.reset(IVec2::new(45, 34)).unwrap();
        let s = e.step(Action::Up);
        assert_eq!((s.terminated, s.outcome), (false, Outcome::Running));
        let s = e.step(Action::Up);
        assert_eq!(s.outcome, Outcome::Target);
        assert!(s.terminated && !s.truncated);
        assert_eq!(s.reward, 1.0);
    }

    #[test]
    fn leaving_the_map_terminates_with_reward_zero_at_every_border() {
        for (start, a) in [
            (IVec2::new(0, 10), Action::Left),
            (IVec2::new(69, 10), Action::Right),
            (IVec2::new(10, 0), Action::Up),
            (IVec2::new(10, 69), Action::Down),
        ] {
            let mut e = env();
            e.reset(start).unwrap();
            let s = e.step(a);
            assert_eq!(s.outcome, Outcome::OutOfBounds, "from {start} going {a:?}");
            assert!(s.terminated && !s.truncated);
            assert_eq!(s.reward, 0.0);
            assert!(e.observation().iter().all(|&v| v == 0.0));
        }
    }

    #[test]
    fn the_max_steps_th_step_truncates() {
        let cfg = EnvConfig {
            max_steps: 3,
            ..EnvConfig::default()
        };
        let mut e = Env::new(&WorldSpec::static_world().generate(), cfg).unwrap();
        e.reset(IVec2::new(20, 20)).unwrap();
        assert!(!e.step(Action::Left).done());
        assert!(!e.step(Action::Right).done());
        let s = e.step(Action::Left);
        assert_eq!(s.outcome, Outcome::TimeLimit);
        assert!(s.truncated && !s.terminated);
    }

    #[test]
    fn observation_is_the_view_centred_on_the_agent() {
        let mut e = env();
        let obs = e.reset(IVec2::new(45, 40)).unwrap().to_vec();
        // the vertical leg is column 45: the middle column of the view is path
        for row in 0..7 {
            for col in 0..7 {
                let want = if col == 3 { 0.5 } else { 0.0 };
                assert_eq!(obs[row * 7 + col], want, "row {row} col {col}");
            }
        }
        // one step right: the path is now in column 2 of the view
        e.step(Action::Right);
        assert_eq!(e.observation()[3 * 7 + 2], 0.5);
        assert_eq!(e.observation()[3 * 7 + 3], 0.0);
    }

    #[test]
    fn outside_the_map_reads_as_background() {
        let mut e = env();
        let obs = e.reset(IVec2::new(0, 0)).unwrap();
        assert!(obs.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn shaping_terms_add_to_the_reward() {
        let cfg = EnvConfig {
            shaping: Shaping {
                on_path: 0.1,
                view_sum: 0.01,
                failure: -1.0,
            },
            ..EnvConfig::default()
        };
        let mut e = Env::new(&WorldSpec::static_world().generate(), cfg).unwrap();
        e.reset(IVec2::new(44, 45)).unwrap();
        let s = e.step(Action::Right); // onto the vertical leg, 7 path pixels in view
        assert!((s.reward - (0.1 + 0.01 * 3.5)).abs() < 1e-6, "{}", s.reward);
        e.reset(IVec2::new(0, 5)).unwrap();
        assert_eq!(e.step(Action::Left).reward, -1.0);
    }

    #[test]
    fn expansive_sampling_grows_from_near_the_target_to_all_starts() {
        let w = WorldSpec::static_world().generate();
        let s = StartSampler::new(&w, 7, 250).unwrap();
        let sizes: Vec<usize> = [0, 50, 125, 249, 500]
            .iter()
            .map(|&e| s.pool_size(e))
            .collect();
        assert!(sizes[0] >= 1 && sizes[0] < sizes[1], "{sizes:?}");
        assert!(sizes.windows(2).all(|p| p[0] <= p[1]), "{sizes:?}");
        assert_eq!(sizes[3], s.len());
        assert_eq!(sizes[4], s.len());
        let flat = StartSampler::new(&w, 7, 0).unwrap();
        assert_eq!(flat.pool_size(0), flat.len());
    }
}
