//! [`EpisodeStats`], what a training episode reports, and how a run gives
//! its episodes their worlds and starts: the parts the runner
//! ([`crate::train`]) and the actor-critic's vector of environments
//! ([`crate::ActorCritic`]) share, so that episode `e` of either starts in the
//! same world at the same place for the same seed.

use crate::{Config, Error, WorldOrder};
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use worldgen::task::{Env, EnvConfig, Outcome, StartSampler};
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

/// A run's training worlds: listed in full, or made one at a time when an
/// episode needs one.
///
/// Both give the same bits for the same worlds: an episode's environment and
/// start sampler are built from its world's pixels alone, and a run draws its
/// worlds' indices the same way ([`WorldOrder`]) from either.
#[derive(Clone)]
pub enum Worlds<'a> {
    /// Every training world, held for the whole run: an environment and a
    /// start sampler are built for each before the first episode (about 45 kB
    /// a 70 x 70 world).
    Listed(&'a [World]),
    /// `count` worlds, world `i` made by `make(i)` when an episode needs it
    /// and dropped when an episode needs another; memory stays that of one
    /// world whatever the count (fresh worlds for runs of any length). `make`
    /// must be a pure function of `i`: a world met again (uniform order, or
    /// the actor-critic's lanes past the last reported episode) is made again.
    Made {
        /// How many worlds, at least 1.
        count: usize,
        /// World `i`, for `i < count`.
        make: Arc<dyn Fn(usize) -> World + Send + Sync>,
    },
}

impl Worlds<'_> {
    /// How many worlds.
    pub fn count(&self) -> usize {
        match self {
            Worlds::Listed(w) => w.len(),
            Worlds::Made { count, .. } => *count,
        }
    }

    /// World `i` (`i < count`): a copy of the listed one, or made.
    pub fn world(&self, i: usize) -> World {
        match self {
            Worlds::Listed(w) => w[i].clone(),
            Worlds::Made { make, .. } => make(i),
        }
    }
}

impl std::fmt::Debug for Worlds<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Worlds::Listed(w) => write!(f, "Worlds::Listed({} worlds)", w.len()),
            Worlds::Made { count, .. } => write!(f, "Worlds::Made({count} worlds)"),
        }
    }
}

/// The environments and start samplers of a run's worlds: built for every
/// world at once ([`Worlds::Listed`]) or for the world last asked for
/// ([`Worlds::Made`]).
#[derive(Clone)]
pub(crate) enum Pool {
    Built {
        envs: Vec<Env>,
        samplers: Vec<StartSampler>,
    },
    Made {
        count: usize,
        make: Arc<dyn Fn(usize) -> World + Send + Sync>,
        config: EnvConfig,
        expansion: u32,
        current: Option<Box<(usize, Env, StartSampler)>>,
    },
}

impl std::fmt::Debug for Pool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Pool::Built { envs, .. } => write!(f, "Pool::Built({} worlds)", envs.len()),
            Pool::Made { count, current, .. } => write!(
                f,
                "Pool::Made({count} worlds, at {:?})",
                current.as_ref().map(|c| c.0)
            ),
        }
    }
}

impl Pool {
    /// The pool of `worlds` for `config`; every listed world is checked here,
    /// a made one when it is first needed.
    pub(crate) fn new(config: &Config, worlds: Worlds<'_>) -> Result<Pool, Error> {
        if worlds.count() == 0 {
            return Err(Error::NoWorlds);
        }
        Ok(match worlds {
            Worlds::Listed(worlds) => {
                let mut envs = Vec::with_capacity(worlds.len());
                let mut samplers = Vec::with_capacity(worlds.len());
                for w in worlds {
                    let (env, sampler) = build(w, config.env, config.expansion_episodes)?;
                    envs.push(env);
                    samplers.push(sampler);
                }
                Pool::Built { envs, samplers }
            }
            Worlds::Made { count, make } => Pool::Made {
                count,
                make,
                config: config.env,
                expansion: config.expansion_episodes,
                current: None,
            },
        })
    }

    /// How many worlds.
    pub(crate) fn count(&self) -> usize {
        match self {
            Pool::Built { envs, .. } => envs.len(),
            Pool::Made { count, .. } => *count,
        }
    }

    /// World `wi`'s environment and start sampler (`wi < count`).
    pub(crate) fn get(&mut self, wi: usize) -> Result<(&mut Env, &StartSampler), Error> {
        match self {
            Pool::Built { envs, samplers } => Ok((&mut envs[wi], &samplers[wi])),
            Pool::Made {
                make,
                config,
                expansion,
                current,
                ..
            } => {
                if current.as_ref().is_none_or(|c| c.0 != wi) {
                    let (env, sampler) = build(&make(wi), *config, *expansion)?;
                    *current = Some(Box::new((wi, env, sampler)));
                }
                let (_, env, sampler) = &mut **current.as_mut().expect("just built");
                Ok((env, &*sampler))
            }
        }
    }
}

/// A world's environment and start sampler.
fn build(w: &World, config: EnvConfig, expansion: u32) -> Result<(Env, StartSampler), Error> {
    Ok((
        Env::new(w, config)?,
        StartSampler::from_config(w, &config, expansion)?,
    ))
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
