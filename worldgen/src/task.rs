//! The task's rules: [`Env`] steps an agent through a [`World`], in the shape
//! Gymnasium users know (`reset` gives the first observation, `step` gives
//! observation, reward, `terminated` and `truncated`). [`StartSampler`] draws
//! starts by the start rule, with the expansive schedule of II-E.
//!
//! Rules (III-B):
//! * Four actions move one pixel: up, down, left, right.
//! * Stepping onto a target pixel gives [`EnvConfig::target_reward`] and terminates.
//! * Stepping off the map (or, with [`OutOfBounds::CodeBox`], out of the code's
//!   box) terminates with reward 0.
//! * The `max_steps`-th step (default 500) that does neither truncates with reward 0.
//! * The observation is the `view` x `view` window centred on the agent, outside
//!   the map read as background, row-major from the top-left, as intensities 0
//!   (background), 0.5 (path) and 1 (target) ([`ObservationScale::Halves`], the
//!   default) or as gray level / the image's largest level
//!   ([`ObservationScale::ImageMax`], the code's: 0, 150/255, 1 on Fig. 1).
//!   Stepping does not allocate.
//! * Reward shaping (IV-D) adds to that reward, each term off (0) by default.
//!
//! Each rule where the report's text and the authors' code differ is a field of
//! [`EnvConfig`] whose default is the text's reading and whose doc comment
//! names the code's value.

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
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Shaping {
    /// (a) Reward added on every step that ends on a path (gray) pixel.
    pub on_path: f32,
    /// (b) Factor times the sum of the new observation's intensities, added on every step.
    pub view_sum: f32,
    /// (c) Reward added (use a negative value for a penalty) when the agent leaves
    /// the map or runs out of steps.
    pub failure: f32,
    /// Reward added on every step, whatever it ends on (use a negative value for
    /// a cost per step; not in the report). With the learner's discount at 1 the
    /// return of a successful episode of `T` steps is then
    /// `target_reward + T * step`: an objective linear in the episode's length,
    /// as the steps metric is, where a discount below 1 alone values
    /// `gamma^T`. Left out of JSON when 0, so configs without it read and
    /// write as before.
    #[serde(skip_serializing_if = "is_zero")]
    pub step: f32,
}

fn is_zero(v: &f32) -> bool {
    *v == 0.0
}

/// Where an episode ends as out of bounds.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum OutOfBounds {
    /// Stepping off the map (the report's text; the default).
    #[default]
    MapEdge,
    /// Leaving the code's box (`get_agent_bbox` in `sft/__init__.py`): x and y in
    /// `[m, size - m]`, both ends included, with margin `m = view / 2 + 1`
    /// pixels (the code's `int(view * 0.5 + 1)`): [4, 66] for a 7-pixel view on a
    /// 70 x 70 map, so 4 columns are out on the left and top, 3 on the right and
    /// bottom. A start outside the box is allowed; its first step ends the episode.
    CodeBox,
}

impl OutOfBounds {
    /// The inclusive box `(lo, hi)` of allowed positions on a `width` x `height`
    /// map, as (x, y) corners.
    pub fn bounds(self, width: u32, height: u32, view: u32) -> (IVec2, IVec2) {
        match self {
            OutOfBounds::MapEdge => (IVec2::ZERO, IVec2::new(width as i32 - 1, height as i32 - 1)),
            OutOfBounds::CodeBox => {
                let m = (view / 2 + 1) as i32;
                (
                    IVec2::splat(m),
                    IVec2::new(width as i32 - m, height as i32 - m),
                )
            }
        }
    }
}

/// How training starts are drawn (used by [`StartSampler::from_config`]).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum StartRule {
    /// Expansive sampling as the report's text says (II-E): uniform over the
    /// valid starts within a distance that grows over the expansion episodes,
    /// then over all of them (see [`StartSampler`]). The default.
    #[default]
    Expansive,
    /// Uniform over every valid start of the world, the expansion ignored.
    Uniform,
    /// The code's sampler (`sft/sampler/Simple.py` with `get_path_bbox` and
    /// `PathWorldLoader._get_init_pos`): x and y uniform in `[b, size - 1 - b]`
    /// with `b = 2 * view + 1` pixels ([15, 54] for a 7-pixel view on 70 x 70),
    /// redrawn until the view shows path and no target pixel; the expansion is
    /// ignored. On a map of another size the box keeps that border `b`; a map
    /// with no valid start in the box is refused when the sampler is made.
    CodeBox,
}

impl StartRule {
    /// The inclusive box `(lo, hi)` starts are drawn from under
    /// [`StartRule::CodeBox`], or `None` when `width` or `height` leaves no room.
    pub fn code_box(width: u32, height: u32, view: u32) -> Option<(IVec2, IVec2)> {
        let b = 2 * view as i64 + 1;
        let (hx, hy) = (width as i64 - 1 - b, height as i64 - 1 - b);
        (hx >= b && hy >= b).then(|| (IVec2::splat(b as i32), IVec2::new(hx as i32, hy as i32)))
    }
}

/// The values the agent observes for the three kinds of pixel.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum ObservationScale {
    /// 0 (background), 0.5 (path), 1 (target), whatever the gray levels
    /// ([`Cell::intensity`]; the text's reading). The default.
    #[default]
    Halves,
    /// Gray level divided by the image's largest level, as the code loads a
    /// world (`img /= np.max(img)` in `PathWorldLoader._load_worlds`; the
    /// generator's `normalize` gives the same on its worlds): 0, 150/255 =
    /// 0.588 and 1 on Fig. 1.
    ImageMax,
}

impl ObservationScale {
    /// The observed values of background, path and target on `world`.
    pub fn values(self, world: &World) -> [f32; 3] {
        match self {
            ObservationScale::Halves => [
                Cell::Background.intensity(),
                Cell::Path.intensity(),
                Cell::Target.intensity(),
            ],
            ObservationScale::ImageMax => {
                let max = world.max_level().max(1) as f32;
                [
                    0.0,
                    world.level_of(Cell::Path) as f32 / max,
                    world.level_of(Cell::Target) as f32 / max,
                ]
            }
        }
    }
}

/// Largest view accepted, in pixels (1023: a view of 1023 x 1023 is over a
/// million inputs, a quarter of the largest map).
pub const MAX_VIEW: u32 = 1023;

/// The rules' parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    /// Side of the square view, in pixels; odd, at most [`MAX_VIEW`] (default 7).
    pub view: u32,
    /// Steps after which an episode is truncated (default 500).
    pub max_steps: u32,
    /// Reward for stepping onto a target pixel (default 1).
    pub target_reward: f32,
    /// Optional shaping terms (all off by default).
    pub shaping: Shaping,
    /// Where the agent is out of bounds: `"map-edge"` (default, the text) or
    /// `"code-box"` (the code's box, x and y in [4, 66] pixels on 70 x 70 with a
    /// 7-pixel view; see [`OutOfBounds`]).
    pub out_of_bounds: OutOfBounds,
    /// How training starts are drawn: `"expansive"` (default, the text),
    /// `"uniform"` (every valid start) or `"code-box"` (the code's: x and y
    /// uniform in [15, 54] pixels on 70 x 70 with a 7-pixel view, redrawn until
    /// valid; see [`StartRule`]).
    pub start_rule: StartRule,
    /// Values observed for background, path and target: `"halves"` (default:
    /// 0, 0.5, 1) or `"image-max"` (the code's: gray level / the image's largest
    /// level, 0, 0.588, 1 on Fig. 1; see [`ObservationScale`]). Dimensionless.
    pub observation: ObservationScale,
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            view: 7,
            max_steps: 500,
            target_reward: 1.0,
            shaping: Shaping::default(),
            out_of_bounds: OutOfBounds::MapEdge,
            start_rule: StartRule::Expansive,
            observation: ObservationScale::Halves,
        }
    }
}

impl EnvConfig {
    /// Checks the fields that do not depend on a world: an odd view of at least
    /// 1 pixel and at most [`MAX_VIEW`], `max_steps` at least 1, finite rewards.
    pub fn validate(&self) -> Result<(), TaskError> {
        if self.view.is_multiple_of(2) || self.view > MAX_VIEW {
            return Err(TaskError::BadView(self.view));
        }
        if self.max_steps == 0 {
            return Err(TaskError::BadMaxSteps);
        }
        let s = &self.shaping;
        for (name, v) in [
            ("target_reward", self.target_reward),
            ("shaping.on_path", s.on_path),
            ("shaping.view_sum", s.view_sum),
            ("shaping.failure", s.failure),
            ("shaping.step", s.step),
        ] {
            if !v.is_finite() {
                return Err(TaskError::NotFinite(name));
            }
        }
        Ok(())
    }
}

/// Errors of setting up the task.
#[derive(Debug, thiserror::Error, Clone, PartialEq, Eq)]
pub enum TaskError {
    /// The view size is even, zero or larger than [`MAX_VIEW`].
    #[error("view size {0} must be odd, at least 1 and at most 1023, for example 7")]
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
    /// A reward is NaN or infinite.
    #[error("{0} must be a finite number")]
    NotFinite(&'static str),
    /// The map is too small for the code's out-of-bounds box.
    #[error("the map is {w}x{h} pixels, too small for the code's out-of-bounds box (a margin of {margin} pixels on each side); use out_of_bounds \"map-edge\"")]
    NoBox {
        /// Width, in pixels.
        w: u32,
        /// Height, in pixels.
        h: u32,
        /// The box's margin, in pixels.
        margin: u32,
    },
    /// The code's start box holds no valid start.
    #[error("no valid start lies in the code's start box x, y in [{lo}, {hi_x}] x [{lo}, {hi_y}] (or the map is too small for it); use start_rule \"expansive\" or \"uniform\"")]
    NoStartInBox {
        /// Smallest x and y of the box, in pixels.
        lo: i32,
        /// Largest x of the box.
        hi_x: i32,
        /// Largest y of the box.
        hi_y: i32,
    },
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
    /// Inclusive box of positions that are not out of bounds.
    lo: IVec2,
    hi: IVec2,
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
        config.validate()?;
        let (width, height) = (world.width() as i32, world.height() as i32);
        let (lo, hi) = config
            .out_of_bounds
            .bounds(world.width(), world.height(), config.view);
        if lo.x > hi.x || lo.y > hi.y {
            return Err(TaskError::NoBox {
                w: world.width(),
                h: world.height(),
                margin: lo.x as u32,
            });
        }
        let pad = (config.view / 2) as i32 + 1;
        let stride = (width + 2 * pad) as usize;
        let mut grid = vec![0.0f32; stride * (height + 2 * pad) as usize];
        let values = config.observation.values(world);
        for p in world.points() {
            let v = match world.get(p) {
                Cell::Background => values[0],
                Cell::Path => values[1],
                Cell::Target => values[2],
            };
            grid[(p.y + pad) as usize * stride + (p.x + pad) as usize] = v;
        }
        let n = (config.view * config.view) as usize;
        Ok(Env {
            config,
            width,
            height,
            lo,
            hi,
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
        let on_map = self.pos.x >= 0
            && self.pos.y >= 0
            && self.pos.x < self.width
            && self.pos.y < self.height;
        let inside = self.pos.cmpge(self.lo).all() && self.pos.cmple(self.hi).all();
        let cell = if on_map {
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
        if s.step != 0.0 {
            reward += s.step;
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

/// Draws training starts by the start rule (III-B), with expansive sampling (II-E)
/// or by another [`StartRule`].
///
/// Expansive schedule: starts are ranked by their shortest distance to the
/// target. In episode `e` (counted from 0) of an expansion over `K` episodes, a
/// start is drawn uniformly from those whose distance is at most
/// `d_min + (d_max - d_min) * (e + 1) / K`, where `d_min` and `d_max` are the least
/// and greatest distance of any valid start; from episode `K - 1` on that is every
/// valid start. With `K = 0` every episode draws from all valid starts.
///
/// [`StartRule::Uniform`] always draws from all valid starts; [`StartRule::CodeBox`]
/// draws x then y uniformly in the code's box until the point is a valid start.
#[derive(Clone, Debug)]
pub struct StartSampler {
    /// Valid starts sorted by (distance, row, column); under `CodeBox` only those
    /// inside the box.
    starts: Vec<(u32, IVec2)>,
    expansion: u32,
    rule: StartRule,
    /// Under `CodeBox`: the box and the validity of each of its points, row-major.
    code_box: Option<(IVec2, IVec2, Vec<bool>)>,
}

impl StartSampler {
    /// The valid starts of `world` for a `view`-wide view, expanding over
    /// `expansion` episodes ([`StartRule::Expansive`]).
    pub fn new(world: &World, view: u32, expansion: u32) -> Result<StartSampler, TaskError> {
        StartSampler::with_rule(world, view, expansion, StartRule::Expansive)
    }

    /// The sampler `config` asks for (its view and [`EnvConfig::start_rule`]);
    /// `expansion` is used by [`StartRule::Expansive`] only.
    pub fn from_config(
        world: &World,
        config: &EnvConfig,
        expansion: u32,
    ) -> Result<StartSampler, TaskError> {
        config.validate()?;
        StartSampler::with_rule(world, config.view, expansion, config.start_rule)
    }

    /// The sampler of `rule` on `world` for a `view`-wide view.
    pub fn with_rule(
        world: &World,
        view: u32,
        expansion: u32,
        rule: StartRule,
    ) -> Result<StartSampler, TaskError> {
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
        let mut code_box = None;
        if rule == StartRule::CodeBox {
            let b = 2 * view as i32 + 1;
            let no_start = |hi: IVec2| TaskError::NoStartInBox {
                lo: b,
                hi_x: hi.x,
                hi_y: hi.y,
            };
            let Some((lo, hi)) = StartRule::code_box(world.width(), world.height(), view) else {
                return Err(no_start(IVec2::new(
                    world.width() as i32 - 1 - b,
                    world.height() as i32 - 1 - b,
                )));
            };
            starts.retain(|&(_, p)| p.cmpge(lo).all() && p.cmple(hi).all());
            if starts.is_empty() {
                return Err(no_start(hi));
            }
            let mut valid = Vec::with_capacity(((hi.x - lo.x + 1) * (hi.y - lo.y + 1)) as usize);
            for y in lo.y..=hi.y {
                for x in lo.x..=hi.x {
                    valid.push(is_valid_start(world, IVec2::new(x, y), view));
                }
            }
            code_box = Some((lo, hi, valid));
        }
        starts.sort_by_key(|&(d, p)| (d, p.y, p.x));
        Ok(StartSampler {
            starts,
            expansion,
            rule,
            code_box,
        })
    }

    /// The rule this sampler follows.
    pub fn rule(&self) -> StartRule {
        self.rule
    }

    /// Number of starts it can draw.
    pub fn len(&self) -> usize {
        self.starts.len()
    }

    /// Always false: a sampler has at least one start.
    pub fn is_empty(&self) -> bool {
        self.starts.is_empty()
    }

    /// How many of the closest starts episode `episode` draws from (all of them
    /// except early in an expansive schedule).
    pub fn pool_size(&self, episode: u32) -> usize {
        if self.rule != StartRule::Expansive || self.expansion == 0 || episode + 1 >= self.expansion
        {
            return self.starts.len();
        }
        let d_min = self.starts[0].0 as u64;
        let d_max = self.starts[self.starts.len() - 1].0 as u64;
        let limit = d_min + (d_max - d_min) * (episode as u64 + 1) / self.expansion as u64;
        self.starts.partition_point(|&(d, _)| d as u64 <= limit)
    }

    /// Draws the start of episode `episode`.
    pub fn sample<R: Rng + ?Sized>(&self, episode: u32, rng: &mut R) -> IVec2 {
        if let Some((lo, hi, valid)) = &self.code_box {
            // terminates with probability 1: the box holds a valid start
            loop {
                let x = rng.random_range(lo.x..=hi.x);
                let y = rng.random_range(lo.y..=hi.y);
                let i = ((y - lo.y) * (hi.x - lo.x + 1) + (x - lo.x)) as usize;
                if valid[i] {
                    return IVec2::new(x, y);
                }
            }
        }
        let n = self.pool_size(episode);
        self.starts[rng.random_range(0..n)].1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::WorldSpec;

    fn fig1() -> World {
        WorldSpec::static_world().generate()
    }

    fn env() -> Env {
        Env::new(&fig1(), EnvConfig::default()).unwrap()
    }

    fn env_with(config: EnvConfig) -> Env {
        Env::new(&fig1(), config).unwrap()
    }

    #[test]
    fn stepping_onto_the_target_terminates_with_reward_one() {
        let mut e = env();
        e.reset(IVec2::new(15, 40)).unwrap();
        let s = e.step(Action::Up);
        assert_eq!((s.terminated, s.outcome), (false, Outcome::Running));
        let s = e.step(Action::Up); // (15, 38), the plus's lower arm
        assert_eq!(s.outcome, Outcome::Target);
        assert!(s.terminated && !s.truncated);
        assert_eq!(s.reward, 1.0);
        // the side arms of the plus are target pixels too
        e.reset(IVec2::new(12, 37)).unwrap();
        assert_eq!(e.step(Action::Right).outcome, Outcome::Running);
        assert_eq!(e.step(Action::Right).outcome, Outcome::Target);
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

    /// Outcome of one step from `start` going `a` under `bounds`.
    fn check_bounds(bounds: OutOfBounds, start: (i32, i32), a: Action, expected: Outcome) {
        let mut e = env_with(EnvConfig {
            out_of_bounds: bounds,
            ..EnvConfig::default()
        });
        e.reset(IVec2::new(start.0, start.1)).unwrap();
        let s = e.step(a);
        assert_eq!(s.outcome, expected, "{bounds:?} from {start:?} going {a:?}");
        assert_eq!(s.terminated, expected == Outcome::OutOfBounds);
    }

    #[test]
    fn the_code_box_is_4_to_66_inclusive_on_70() {
        use Action::*;
        let (oob, run) = (Outcome::OutOfBounds, Outcome::Running);
        for (start, a, want) in [
            ((5, 30), Left, run),   // onto x = 4
            ((4, 30), Left, oob),   // onto x = 3
            ((65, 30), Right, run), // onto x = 66
            ((66, 30), Right, oob), // onto x = 67
            ((30, 5), Up, run),
            ((30, 4), Up, oob),
            ((30, 65), Down, run),
            ((30, 66), Down, oob),
        ] {
            check_bounds(OutOfBounds::CodeBox, start, a, want);
        }
        // the map's edge lets the same steps go on
        check_bounds(OutOfBounds::MapEdge, (4, 30), Left, run);
        check_bounds(OutOfBounds::MapEdge, (66, 30), Right, run);
        check_bounds(OutOfBounds::MapEdge, (0, 30), Left, oob);
        assert_eq!(
            OutOfBounds::CodeBox.bounds(70, 70, 7),
            (IVec2::new(4, 4), IVec2::new(66, 66))
        );
        assert_eq!(
            OutOfBounds::CodeBox.bounds(100, 80, 5),
            (IVec2::new(3, 3), IVec2::new(97, 77))
        );
    }

    #[test]
    fn a_map_too_small_for_the_code_box_is_refused() {
        let mut w = World::blank(8, 8).unwrap();
        w.set(IVec2::new(2, 2), Cell::Path);
        w.set(IVec2::new(3, 2), Cell::Target);
        let cfg = EnvConfig {
            view: 9,
            out_of_bounds: OutOfBounds::CodeBox,
            ..EnvConfig::default()
        };
        let e = Env::new(&w, cfg).unwrap_err();
        assert_eq!(
            e,
            TaskError::NoBox {
                w: 8,
                h: 8,
                margin: 5
            }
        );
        assert!(e.to_string().contains("map-edge"), "{e}");
        assert!(Env::new(&w, EnvConfig { view: 7, ..cfg }).is_ok());
    }

    #[test]
    fn the_max_steps_th_step_truncates() {
        let mut e = env_with(EnvConfig {
            max_steps: 3,
            ..EnvConfig::default()
        });
        e.reset(IVec2::new(20, 20)).unwrap();
        assert!(!e.step(Action::Left).done());
        assert!(!e.step(Action::Right).done());
        let s = e.step(Action::Left);
        assert_eq!(s.outcome, Outcome::TimeLimit);
        assert!(s.truncated && !s.terminated);
    }

    /// The middle column of the view at `start` under `scale`, top to bottom.
    fn check_middle_column(scale: ObservationScale, start: (i32, i32), expected: [f32; 7]) {
        let mut e = env_with(EnvConfig {
            observation: scale,
            ..EnvConfig::default()
        });
        let obs = e.reset(IVec2::new(start.0, start.1)).unwrap();
        let column: Vec<f32> = (0..7).map(|row| obs[row * 7 + 3]).collect();
        assert_eq!(column, expected, "{scale:?} at {start:?}");
        let off: f32 = (0..49).filter(|i| i % 7 != 3).map(|i| obs[i]).sum();
        assert_eq!(off, 0.0, "only the middle column shows the path");
    }

    #[test]
    fn observation_is_the_view_centred_on_the_agent() {
        check_middle_column(ObservationScale::Halves, (15, 45), [0.5; 7]);
        // the lower arm of the plus at (15, 38) is the top row of the view at (15, 41)
        check_middle_column(
            ObservationScale::Halves,
            (15, 41),
            [1.0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5],
        );
        let mut e = env();
        e.reset(IVec2::new(15, 45)).unwrap();
        // one step right: the path is now in column 2 of the view
        e.step(Action::Right);
        assert_eq!(e.observation()[3 * 7 + 2], 0.5);
        assert_eq!(e.observation()[3 * 7 + 3], 0.0);
    }

    #[test]
    fn the_code_scale_is_level_over_the_image_maximum() {
        let p = 150.0f32 / 255.0;
        assert!((p - 0.588).abs() < 5e-4);
        check_middle_column(ObservationScale::ImageMax, (15, 45), [p; 7]);
        check_middle_column(
            ObservationScale::ImageMax,
            (15, 41),
            [1.0, p, p, p, p, p, p],
        );
        assert_eq!(ObservationScale::ImageMax.values(&fig1()), [0.0, p, 1.0]);
        // a world read with another path level keeps it
        let w = fig1().with_path_level(100).unwrap();
        assert_eq!(
            ObservationScale::ImageMax.values(&w),
            [0.0, 100.0 / 255.0, 1.0]
        );
        assert_eq!(ObservationScale::Halves.values(&w), [0.0, 0.5, 1.0]);
    }

    #[test]
    fn outside_the_map_reads_as_background() {
        let mut e = env();
        let obs = e.reset(IVec2::new(0, 0)).unwrap();
        assert!(obs.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn shaping_terms_add_to_the_reward() {
        let mut e = env_with(EnvConfig {
            shaping: Shaping {
                on_path: 0.1,
                view_sum: 0.01,
                failure: -1.0,
                step: 0.0,
            },
            ..EnvConfig::default()
        });
        e.reset(IVec2::new(14, 45)).unwrap();
        let s = e.step(Action::Right); // onto the vertical leg, 7 path pixels in view
        assert!((s.reward - (0.1 + 0.01 * 3.5)).abs() < 1e-6, "{}", s.reward);
        e.reset(IVec2::new(0, 5)).unwrap();
        assert_eq!(e.step(Action::Left).reward, -1.0);
    }

    #[test]
    fn a_step_cost_is_paid_on_every_step_the_target_one_included() {
        let shaping = Shaping {
            step: -0.002,
            ..Shaping::default()
        };
        let mut e = env_with(EnvConfig {
            shaping,
            ..EnvConfig::default()
        });
        // On the background, on the path and off the map alike.
        e.reset(IVec2::new(10, 10)).unwrap();
        assert_eq!(e.step(Action::Right).reward, -0.002);
        e.reset(IVec2::new(14, 45)).unwrap();
        assert_eq!(e.step(Action::Right).reward, -0.002);
        e.reset(IVec2::new(0, 5)).unwrap();
        let off = e.step(Action::Left);
        assert_eq!((off.reward, off.outcome), (-0.002, Outcome::OutOfBounds));
        e.reset(IVec2::new(15, 40)).unwrap();
        e.step(Action::Up);
        let hit = e.step(Action::Up);
        assert_eq!((hit.reward, hit.outcome), (1.0 - 0.002, Outcome::Target));
        let mut nan = EnvConfig::default();
        nan.shaping.step = f32::NAN;
        assert_eq!(
            Env::new(&fig1(), nan).unwrap_err(),
            TaskError::NotFinite("shaping.step")
        );
        // Written to JSON only when set, and read back.
        let json = serde_json::to_string(&shaping).unwrap();
        assert!(json.contains(r#""step":-0.002"#), "{json}");
        assert_eq!(serde_json::from_str::<Shaping>(&json).unwrap(), shaping);
        let off = serde_json::to_string(&Shaping::default()).unwrap();
        assert!(!off.contains("step"), "{off}");
    }

    #[test]
    fn bad_configs_are_refused_with_a_clear_error() {
        let check = |cfg: EnvConfig, expected: TaskError| {
            assert_eq!(Env::new(&fig1(), cfg).unwrap_err(), expected);
            assert_eq!(
                StartSampler::from_config(&fig1(), &cfg, 0).unwrap_err(),
                expected
            );
        };
        let d = EnvConfig::default;
        check(EnvConfig { view: 4, ..d() }, TaskError::BadView(4));
        check(
            EnvConfig {
                max_steps: 0,
                ..d()
            },
            TaskError::BadMaxSteps,
        );
        check(
            EnvConfig {
                target_reward: f32::NAN,
                ..d()
            },
            TaskError::NotFinite("target_reward"),
        );
    }

    #[test]
    fn configs_without_the_new_rules_read_as_the_text_rules() {
        let old: EnvConfig =
            serde_json::from_str(r#"{"view": 7, "max_steps": 500, "target_reward": 1.0}"#).unwrap();
        assert_eq!(old, EnvConfig::default());
        assert_eq!(old.out_of_bounds, OutOfBounds::MapEdge);
        assert_eq!(old.start_rule, StartRule::Expansive);
        assert_eq!(old.observation, ObservationScale::Halves);
        let code: EnvConfig = serde_json::from_str(
            r#"{"out_of_bounds": "code-box", "start_rule": "code-box", "observation": "image-max"}"#,
        )
        .unwrap();
        assert_eq!(
            (code.out_of_bounds, code.start_rule, code.observation),
            (
                OutOfBounds::CodeBox,
                StartRule::CodeBox,
                ObservationScale::ImageMax
            )
        );
        let back: EnvConfig = serde_json::from_str(&serde_json::to_string(&code).unwrap()).unwrap();
        assert_eq!(back, code);
        let uniform: EnvConfig = serde_json::from_str(r#"{"start_rule": "uniform"}"#).unwrap();
        assert_eq!(uniform.start_rule, StartRule::Uniform);
        let bad = serde_json::from_str::<EnvConfig>(r#"{"out_of_bounds": "box"}"#).unwrap_err();
        assert!(bad.to_string().contains("map-edge"), "{bad}");
    }

    #[test]
    fn expansive_sampling_grows_from_near_the_target_to_all_starts() {
        let w = fig1();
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
        let uniform = StartSampler::with_rule(&w, 7, 250, StartRule::Uniform).unwrap();
        assert_eq!((uniform.pool_size(0), uniform.len()), (s.len(), s.len()));
    }

    #[test]
    fn the_code_start_box_draws_valid_starts_in_15_to_54() {
        use rand::SeedableRng;
        let w = fig1();
        let cfg = EnvConfig {
            start_rule: StartRule::CodeBox,
            ..EnvConfig::default()
        };
        let s = StartSampler::from_config(&w, &cfg, 250).unwrap();
        assert_eq!(
            StartRule::code_box(70, 70, 7),
            Some((IVec2::splat(15), IVec2::splat(54)))
        );
        let in_box = crate::path::valid_starts(&w, 7)
            .into_iter()
            .filter(|p| (15..=54).contains(&p.x) && (15..=54).contains(&p.y))
            .count();
        assert_eq!(s.len(), in_box);
        assert!(in_box < StartSampler::new(&w, 7, 0).unwrap().len());
        let draw = |seed| {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            (0..2000).map(|e| s.sample(e, &mut rng)).collect::<Vec<_>>()
        };
        let a = draw(1);
        assert_eq!(a, draw(1), "same seed, same starts");
        assert_ne!(a, draw(2));
        for p in &a {
            assert!((15..=54).contains(&p.x) && (15..=54).contains(&p.y), "{p}");
            assert!(is_valid_start(&w, *p, 7), "{p}");
        }
        // from the first episode on, far starts too (no expansion)
        let far = a.iter().filter(|p| p.x >= 30).count();
        assert!(far > 200, "{far}");
        let mut distinct = a.clone();
        distinct.sort_by_key(|p| (p.y, p.x));
        distinct.dedup();
        assert!(
            distinct.len() * 10 > in_box * 9,
            "{} of {in_box}",
            distinct.len()
        );
    }

    #[test]
    fn a_world_with_no_start_in_the_code_box_is_refused() {
        let mut w = World::blank(40, 40).unwrap();
        for x in 3..10 {
            w.set(IVec2::new(x, 3), Cell::Path);
        }
        w.set(IVec2::new(10, 3), Cell::Target);
        let e = StartSampler::with_rule(&w, 7, 0, StartRule::CodeBox).unwrap_err();
        assert_eq!(
            e,
            TaskError::NoStartInBox {
                lo: 15,
                hi_x: 24,
                hi_y: 24
            }
        );
        let small = World::blank(20, 20).unwrap();
        let mut small = small;
        small.set(IVec2::new(3, 3), Cell::Path);
        small.set(IVec2::new(4, 3), Cell::Target);
        let e = StartSampler::with_rule(&small, 7, 0, StartRule::CodeBox).unwrap_err();
        assert!(matches!(e, TaskError::NoStartInBox { .. }), "{e}");
    }
}
