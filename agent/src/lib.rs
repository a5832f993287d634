//! The report's DQN agent and its variants (sections II and III, Table IV).
//!
//! Data flows through these types in this order:
//!
//! * [`Config`] (from [`preset`] or JSON): every hyperparameter of a run, Table
//!   IV's values by default.
//! * [`train`]: the runner. It owns the loop between the task
//!   ([`worldgen::task::Env`] and [`worldgen::task::StartSampler`], one per
//!   training world) and the [`Agent`], reports [`EpisodeStats`] and
//!   [`Checkpoint`]s (with an optional [`Evaluation`]) to a callback as
//!   [`Event`]s, and returns a [`TrainResult`] (flagged `diverged` when Q-values
//!   blew up).
//! * [`Agent`]: sees only observations, rewards and its own actions. It builds the
//!   network input from the view and an [`ActionHistory`], acts epsilon-greedily
//!   with its [`QNetwork`], stores transitions in a [`Replay`] (uniform or
//!   proportional) and learns with [`RmsProp`] against a target network.
//! * [`Checkpoint`]: network, config, seed and episode as bytes
//!   ([`Checkpoint::to_bytes`], [`Checkpoint::from_bytes`]).
//! * [`evaluate`] / [`Evaluator`]: runs a [`worldgen::TestSet`] without learning
//!   and gives success, steps, path and Q-values per start ([`Evaluation`]).
//!
//! One `u64` seed fixes a run: the five stochastic processes of III-A draw from
//! separate ChaCha8 streams of it ([`rng`]), and the crate uses no threads, so the
//! same seed gives bit-identical weights on every run and machine with the same
//! build. The crate reads and writes no files.
//!
//! ```
//! use agent::{preset, train, Checkpoint};
//! use worldgen::WorldSpec;
//!
//! let mut config = preset("best")?;
//! config.episodes = 20; // a short run for the example
//! config.checkpoint_every = 10;
//! let world = WorldSpec::static_world().generate();
//! let mut successes = 0;
//! let mut checkpoints = Vec::new();
//! let result = train(&config, &[world], 7, None, |event| match event {
//!     agent::Event::Episode(s) => successes += s.success as u32,
//!     agent::Event::Checkpoint { checkpoint, .. } => checkpoints.push(checkpoint.to_bytes()),
//! })?;
//! assert_eq!(result.episodes.len(), 20);
//! assert_eq!(checkpoints.len(), 2);
//! let back = Checkpoint::from_bytes(&checkpoints[1])?;
//! assert_eq!(back.network, result.checkpoint.network);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

/// Values below this magnitude (2^-40, about 9.1e-13) are flushed to zero in
/// the parameters (after each RMSProp update) and in the average action history,
/// so that no product of two such values is subnormal. Far below f32's resolution
/// next to the O(1) values around them, they cannot change an output beyond
/// rounding; subnormal arithmetic would make learning steps several times slower.
pub const TINY: f32 = 1.0 / (1u64 << 40) as f32;

mod checkpoint;
mod config;
mod dqn;
mod error;
mod eval;
mod history;
mod net;
mod optim;
mod presets;
mod replay;
pub mod rng;
mod runner;

pub use checkpoint::Checkpoint;
pub use config::{
    Config, DqnConfig, EpsilonSchedule, History, LossConfig, LossKind, NetworkConfig, ReplayConfig,
    ReplayKind, RmsPropConfig, Truncation,
};
pub use dqn::{argmax, td_loss, Agent, AgentEpisodeStats, Divergence, EpisodeEnd};
pub use error::{CheckpointError, Error};
pub use eval::{evaluate, EvalEpisode, Evaluation, Evaluator};
pub use history::ActionHistory;
pub use net::{param_count, QNetwork, Workspace};
pub use optim::RmsProp;
pub use presets::{preset, preset_names, PRESETS};
pub use replay::{Batch, Replay, Transition};
pub use runner::{train, EpisodeStats, EvalTarget, Event, TrainResult};
