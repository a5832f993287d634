//! The Rust crates called directly, without the lanes of [`crate::core`], so
//! that the Python tests can compare the environments with them:
//!
//! * [`rust_episode`]: `worldgen::task::Env` and `agent::ActionHistory` stepped
//!   through a list of actions from a start (the memory shown each view as
//!   `agent::Evaluator` shows it);
//! * [`rust_train_starts`]: the worlds and starts `agent::train` draws for a
//!   seed (the Rust runner itself, training a real agent for a few episodes).
//!
//! Both take the options dict of the environments.

use crate::core::{action, fresh_seed, outcome_name};
use crate::env::setup_from;
use crate::error::{Error, Result};
use crate::options::WorldSource;
use glam::IVec2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use worldgen::task::Env;
use worldgen::{World, WorldSpec};

/// Steps `worldgen::task::Env` on the one world of `options` (`world_seed`,
/// `world_file` or the static world) from `start` through `actions`, with the
/// agent's memory beside it. Returns a dict of lists: `views` and `memory` (one
/// flat list per state, the start first), `rewards`, `terminated`,
/// `truncated`, `outcomes`, `positions` (one per step). Stops at the end of the
/// episode.
#[pyfunction]
pub fn rust_episode<'py>(
    py: Python<'py>,
    options: &Bound<'py, PyDict>,
    start: (i32, i32),
    actions: Vec<i64>,
) -> PyResult<Bound<'py, PyDict>> {
    let setup = setup_from(options)?;
    let WorldSource::One { world, .. } = &setup.source else {
        return Err(
            Error::arg("rust_episode needs one world: give world_seed or world_file").into(),
        );
    };
    let mut env = Env::new(world, setup.config).map_err(Error::from)?;
    let mut memory = setup.memory();
    memory.reset();
    let obs = env
        .reset(IVec2::new(start.0, start.1))
        .map_err(Error::from)?;
    memory.see(obs);
    let mut views = vec![obs.to_vec()];
    let mut mem = vec![memory.features().to_vec()];
    let (mut rewards, mut term, mut trunc, mut outcomes, mut positions) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for a in actions {
        let a = action(a)?;
        let s = env.step(a);
        memory.push(a);
        memory.see(env.observation());
        views.push(env.observation().to_vec());
        mem.push(memory.features().to_vec());
        rewards.push(f64::from(s.reward));
        term.push(s.terminated);
        trunc.push(s.truncated);
        outcomes.push(outcome_name(s.outcome));
        positions.push((env.position().x, env.position().y));
        if s.done() {
            break;
        }
    }
    let d = PyDict::new(py);
    d.set_item("views", views)?;
    d.set_item("memory", mem)?;
    d.set_item("rewards", rewards)?;
    d.set_item("terminated", term)?;
    d.set_item("truncated", trunc)?;
    d.set_item("outcomes", outcomes)?;
    d.set_item("positions", positions)?;
    Ok(d)
}

/// Most levels [`rust_train_starts`] generates.
const MAX_TRAIN_LEVELS: u64 = 1000;

/// The training worlds and starts of `agent::train` with seed `seed` for
/// `episodes` episodes on the worlds of `options` (the runner's uniform world
/// order over levels, its in-order order over fresh worlds, one world
/// otherwise), as `(world_seed, x, y)` per episode (`world_seed` `None` for a
/// file world).
#[pyfunction]
pub fn rust_train_starts(
    options: &Bound<'_, PyDict>,
    seed: u64,
    episodes: u32,
) -> PyResult<Vec<(Option<u64>, i32, i32)>> {
    let setup = setup_from(options)?;
    if !(1..=1000).contains(&episodes) {
        return Err(Error::arg("episodes must be in 1..=1000").into());
    }
    let mut config = setup.agent.clone();
    config.episodes = episodes;
    config.checkpoint_every = 0;
    let (worlds, seeds): (Vec<World>, Vec<Option<u64>>) = match &setup.source {
        WorldSource::One { world, seed } => (vec![world.clone()], vec![*seed]),
        WorldSource::Levels {
            kind,
            params,
            start,
            count,
        } => {
            if *count > MAX_TRAIN_LEVELS {
                return Err(Error::arg("rust_train_starts takes at most 1000 levels").into());
            }
            config.world_order = agent::WorldOrder::Uniform;
            let seeds: Vec<u64> = (*start..start + count).collect();
            let worlds = seeds
                .iter()
                .map(|&s| Ok(WorldSpec::new(*kind, s, params)?.generate()))
                .collect::<Result<Vec<_>>>()?;
            (worlds, seeds.into_iter().map(Some).collect())
        }
        WorldSource::Fresh { kind, params } => {
            config.world_order = agent::WorldOrder::InOrder;
            let seeds: Vec<u64> = (0..episodes as u64).map(|e| fresh_seed(seed, e)).collect();
            let worlds = seeds
                .iter()
                .map(|&s| Ok(WorldSpec::new(*kind, s, params)?.generate()))
                .collect::<Result<Vec<_>>>()?;
            (worlds, seeds.into_iter().map(Some).collect())
        }
    };
    let result = agent::train(&config, &worlds, seed, None, |_| {}).map_err(Error::from)?;
    Ok(result
        .episodes
        .iter()
        .map(|e| (seeds[e.world], e.start.0, e.start.1))
        .collect())
}
