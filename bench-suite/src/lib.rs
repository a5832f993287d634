//! `bench-suite`: trains and scores agents over many seeds in parallel and
//! reproduces the report's tables and figures.
//!
//! The flow, in the order data passes through the modules:
//!
//! 1. [`args::Cli`] is the command line; [`commands::run`] does what it asks.
//! 2. A command builds [`arm::Arm`]s: an agent config (or a
//!    [`arm::Scripted`]) on its [`train_worlds::TrainWorlds`], scored on
//!    [`sets::LoadedSet`]s, stored in a run folder whose `config.json` is an
//!    [`arm::RunConfig`]. An experiment's arms come from its entry in
//!    [`experiments::EXPERIMENTS`] (or, for generalization, from
//!    [`generalization`]).
//! 3. [`sweep::execute`] runs every (arm, seed) job on a rayon pool, each job a
//!    pure function of its arm and seed ([`job::run_job`]) giving a
//!    [`results::SeedResult`], written atomically to the run folder
//!    ([`seed_files`], [`files`]).
//! 4. [`output::finish_run`] summarises a folder ([`results::Summary`]), its
//!    tidy tables ([`tidy`]) and figures ([`plots`]); an experiment turns its
//!    arms' summaries into one of the report's tables ([`tables`]).
//! 5. Afterwards: [`compare`] sets run folders side by side, [`store`] packs
//!    and unpacks them, [`redraw`] rebuilds every file from the stored seeds,
//!    and [`explain`] draws relevance maps along an episode of a stored
//!    checkpoint ([`explain_plot`]).
//!
//! The binary (`src/main.rs`) only parses the command line, calls
//! [`commands::run`] and maps errors to exit codes ([`error`]).
//!
//! # Example
//!
//! One short seed of the best agent on Fig. 1's world, scored on the four
//! static test sets:
//!
//! ```
//! use bench_suite::{args, arm::Arm, job, sets, train_worlds::TrainWorlds};
//!
//! let seeds = args::parse_seeds("0..=1")?;
//! assert_eq!(seeds, [0, 1]);
//! let mut config = agent::preset("best")?;
//! args::set_episodes(&mut config, Some(2))?;
//! let train = TrainWorlds::Static;
//! let test_sets = sets::default_sets(&train)?;
//! let dir = std::env::temp_dir().join(format!("bench-suite-doc-{}", std::process::id()));
//! let arm = Arm::new("best".into(), config, train, test_sets, dir.clone())?;
//! let (result, _checkpoints) = job::run_job(&arm, seeds[0], &|_episodes| {})?;
//! assert_eq!(result.episodes, 2);
//! assert!(result.final_scores.contains_key("standard"));
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), anyhow::Error>(())
//! ```

#![warn(missing_docs)]

/// `print!` that never panics: a closed pipe ends the output quietly
/// ([`files::say`]).
#[macro_export]
macro_rules! out {
    ($($t:tt)*) => { $crate::files::say(&format!($($t)*)) };
}

/// `println!` that never panics ([`files::say`]).
#[macro_export]
macro_rules! outln {
    () => { $crate::files::say("\n") };
    ($($t:tt)*) => { $crate::files::say(&format!("{}\n", format_args!($($t)*))) };
}

pub mod args;
pub mod arm;
pub mod commands;
pub mod compare;
pub mod compare_output;
pub mod compare_plot;
pub mod compare_steps;
pub mod error;
pub mod estimate;
pub mod experiments;
pub mod explain;
pub mod explain_plot;
pub mod files;
pub mod generalization;
pub mod job;
pub mod output;
pub mod plots;
pub mod progress;
pub mod redraw;
pub mod results;
mod schema;
pub mod seed_files;
pub mod sets;
/// The statistics over seeds: the `pathsearch-stats` crate, which the Python
/// package shares.
pub use pathsearch_stats as stats;
pub mod store;
pub mod sweep;
pub mod tables;
pub mod tidy;
pub mod train_worlds;
pub mod tune;
