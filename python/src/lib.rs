//! `pathsearch._core`: the Rust side of the Python package `pathsearch`.
//!
//! It calls the workspace's crates and re-implements none of the task: worlds
//! come from `worldgen::WorldSpec` and `worldgen::World::from_png`, the rules from
//! `worldgen::task` (`Env`, `EnvConfig`, `StartSampler`), the agent's history,
//! visit trace and seen map from `agent::ActionHistory`, the random streams from
//! `agent::rng`, the reference policies and their scoring from
//! `agent::scripted` and `agent::Evaluator`, the statistics over seeds from
//! `pathsearch_stats` (the crate bench-suite computes its summaries with). The Python files of the package (`pathsearch/*.py`) hold
//! the Gymnasium classes and the registration.
//!
//! * [`options`]: the keyword arguments of an environment, read from a Python
//!   dict through JSON and checked once.
//! * [`core`]: N environments ([`core::Lane`]s) on worlds chosen as the Rust
//!   runner chooses them.
//! * [`env`]: the Python classes `Env` and `VecEnv`.
//! * [`data`]: PNG worlds, generated worlds and test sets.
//! * [`eval`]: scoring a policy with the bench-suite's rules and statistics
//!   (`pathsearch_stats`).
//! * [`reference`]: the Rust crates called directly, for the tests.
//!
//! A Rust panic never reaches Python: every input is checked and every error
//! is an [`error::Error`], raised as `ValueError` or `OSError` with the Rust
//! message.

pub mod core;
pub mod data;
pub mod env;
pub mod error;
pub mod eval;
pub mod options;
pub mod reference;

use pyo3::prelude::*;

/// The Rust core of pathsearch: environments, test sets and scoring.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::Env>()?;
    m.add_class::<env::VecEnv>()?;
    m.add_class::<data::LoadedSet>()?;
    m.add_function(wrap_pyfunction!(env::outcomes, m)?)?;
    m.add_function(wrap_pyfunction!(data::load_world, m)?)?;
    m.add_function(wrap_pyfunction!(data::generate_world, m)?)?;
    m.add_function(wrap_pyfunction!(data::world_png, m)?)?;
    m.add_function(wrap_pyfunction!(data::load_testset, m)?)?;
    m.add_function(wrap_pyfunction!(data::builtin_testset, m)?)?;
    m.add_function(wrap_pyfunction!(data::builtin_testsets, m)?)?;
    m.add_function(wrap_pyfunction!(data::default_rules, m)?)?;
    m.add_function(wrap_pyfunction!(eval::score, m)?)?;
    m.add_function(wrap_pyfunction!(eval::summarize, m)?)?;
    m.add_function(wrap_pyfunction!(reference::rust_episode, m)?)?;
    m.add_function(wrap_pyfunction!(reference::rust_train_starts, m)?)?;
    m.add("TEST_SEED_BASE", worldgen::TEST_SEED_BASE)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
