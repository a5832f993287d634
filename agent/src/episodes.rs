//! [`EpisodeStats`], what a training episode reports, and how a run gives
//! its episodes their worlds and starts: the parts the runner
//! ([`crate::train`]) and the actor-critic's vector of environments
//! ([`crate::ActorCritic`]) share, so that episode `e` of either starts in the
//! same world at the same place for the same seed.

use crate::{Config, Error, WorldOrder};
use rand::Rng;
use serde::{Deserialize, Serialize};
use worldgen::task::{Env, Outcome, StartSampler};
use worldgen::World;

/// What happened in one training episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStats {
    /// Episode index, from 0.
    pub episode: u32,
    /// Index of the training world it ran on.
    pub world: usize,
    /// Start position `(x, y)`, in pixels.
    pub start: (i32, i32),
    /// Sum of the rewards (shaping included).
    pub ret: f32,
    /// Steps taken.
    pub steps: u32,
    /// The episode reached the target.
    pub success: bool,
    /// How it ended (`running` for the episode in which the run diverged).
    pub outcome: Outcome,
    /// Exploration probability used (0 for the actor-critic, which explores
    /// by sampling its policy).
    pub epsilon: f32,
    /// Learning steps in the episode (the actor-critic: the updates since the
    /// previous episode of the run ended, whichever lane it ran on).
    pub learn_steps: u32,
    /// Mean TD loss (without the L2 term) of those learning steps; `None` without any.
    /// (The actor-critic: its whole loss, policy + value - entropy terms,
    /// which can be negative.)
    pub loss_mean: Option<f32>,
    /// Mean absolute TD error of those learning steps' samples; `None` without any.
    /// (The actor-critic: the mean |advantage|.)
    pub td_abs_mean: Option<f32>,
    /// Largest |Q| the online network produced in the episode (greedy choices and
    /// learning batches; the actor-critic: the largest |output|, logits and
    /// values); `None` if it produced none.
    pub max_abs_q: Option<f32>,
}

/// An environment and a start sampler for every world.
pub(crate) fn envs_and_samplers(
    config: &Config,
    worlds: &[World],
) -> Result<(Vec<Env>, Vec<StartSampler>), Error> {
    let mut envs = Vec::with_capacity(worlds.len());
    let mut samplers = Vec::with_capacity(worlds.len());
    for w in worlds {
        envs.push(Env::new(w, config.env)?);
        samplers.push(StartSampler::from_config(
            w,
            &config.env,
            config.expansion_episodes,
        )?);
    }
    Ok((envs, samplers))
}

/// The world of episode `e` among `count`, by `order`: drawn from `rng` (only
/// when there are several and the order is uniform) or the next in order.
pub(crate) fn pick_world<R: Rng + ?Sized>(
    order: WorldOrder,
    count: usize,
    e: u32,
    rng: &mut R,
) -> usize {
    match order {
        _ if count == 1 => 0,
        WorldOrder::Uniform => rng.random_range(0..count),
        WorldOrder::InOrder => e as usize % count,
    }
}
