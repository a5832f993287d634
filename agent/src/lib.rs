//! The report's DQN agent and its variants (sections II and III, Table IV).
//!
//! Data flows through these types in this order:
//!
//! * [`Config`] (from [`preset`] or JSON): every hyperparameter of a run, Table
//!   IV's values by default.
//! * [`train`]: the runner. It owns the loop between the task
//!   ([`worldgen::task::Env`] and [`worldgen::task::StartSampler`], one per
//!   training world) and the learner ([`Agent`], or [`DrqnAgent`] when
//!   [`NetworkConfig::recurrent`] is set), reports [`EpisodeStats`] and
//!   [`Checkpoint`]s (with an optional [`Evaluation`]) to a callback as
//!   [`Event`]s, and returns a [`TrainResult`] (flagged `diverged` when Q-values
//!   blew up).
//! * [`Agent`]: sees only observations, rewards and its own actions. It builds the
//!   network input from the view and an [`ActionHistory`], acts epsilon-greedily
//!   with its [`QNetwork`] (an MLP, optionally behind a convolutional
//!   [`FrontEnd`] over the view: `network.conv`, preset `conv`), stores
//!   transitions in a [`Replay`] (uniform or proportional) and learns with
//!   [`RmsProp`] against a target network.
//! * [`DrqnAgent`]: the recurrent variant (after Hausknecht & Stone's DRQN, preset
//!   `drqn`): a [`GruNetwork`] (one GRU layer, a linear Q head) whose hidden state
//!   is carried through each episode, an [`EpisodeReplay`] of whole episodes
//!   (proportional split kept), and learning steps on windows of burn-in +
//!   training steps with backpropagation through time. Same protocol, streams,
//!   loss, penalty, optimiser and divergence checks as [`Agent`].
//! * [`Network`]: the trained network of either kind, [`Network::Mlp`] or
//!   [`Network::Recurrent`], as checkpoints hold it and evaluation takes it.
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
//! # Against the report
//! The 20-seed tables of every experiment are in the repository's `RESULTS.md`;
//! the first measurements, made while building this crate, were:
//! Measured with this crate (release build, `standard` test set, epsilon 0.1,
//! 1000 episodes on the static world, mean +- std over seeds): `best` 0.48 +- 0.26
//! (10 seeds; the report: 0.91 +- 0.12). Over 6 seeds: `prop-ah` (no L2) 0.76,
//! `best` with L2 5e-5 0.65, `best` with `eps_inside_sqrt` 0.62, `history-sum`
//! 0.85, `replay` 0.52, `prop` 0.50, `replay-ah` 0.73, `replay-l2` 0.03. Here L2
//! 1e-4 (as `l2 * sum(w^2)` with RMSProp) hurts, most of all with uniform replay,
//! where the report finds it helps every agent; the action history does help.
//! The pieces are checked on their own (finite-difference gradients, exact Q* of
//! a small chain, Fig. 2's history), so the gap is most likely in details the
//! report leaves open (loss and penalty scaling, RMSProp's epsilon, input scaling).
//! The `conv` preset (V-D (1): `best` with one conv layer of 8 filters 3x3 in
//! front of the MLP), seeds 0..4: 0.697, 0.545, 0.727, 0.212 (mean 0.545)
//! against `best`'s 0.758, 0.455, 0.212, 0.515 (mean 0.485) for the same seeds;
//! too few seeds to call it better.
//!
//! The recurrent `drqn` preset (not in the report, which names recurrent networks
//! as future work in V-D), 300 episodes on the static world with learning from
//! step 200: 0.64, 0.21 and 0.21 on `standard` for seeds 0, 1, 2 (untrained
//! networks of the same seeds: 0.18, 0.06, 0.00; 200 episodes give seed 0 only
//! 0.21). One learning step (32 windows of 8 + 16 steps, criterion
//! `agent/learn-step/drqn-gru64`) took 3.9 ms on a shared 2-core machine, over
//! 200 times an MLP step, so a 300-episode run takes about a minute.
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
mod drqn;
mod error;
mod eval;
mod gru;
mod history;
mod net;
mod network;
mod optim;
mod presets;
mod replay;
pub mod rng;
mod runner;

pub use checkpoint::Checkpoint;
pub use config::{
    Config, ConvLayer, DqnConfig, EpsilonSchedule, History, L2Form, LossConfig, LossKind,
    NetworkConfig, RecurrentConfig, ReplayConfig, ReplayKind, RmsPropConfig, Truncation,
    WorldOrder,
};
pub use dqn::{add_l2_gradient, argmax, td_loss, Agent, AgentEpisodeStats, Divergence, EpisodeEnd};
pub use drqn::{add_l2_gradient_gru, DrqnAgent, EpisodeReplay};
pub use error::{CheckpointError, Error};
pub use eval::{evaluate, EvalEpisode, Evaluation, Evaluator};
pub use gru::{gru_param_count, GruNetwork, GruWorkspace};
pub use history::ActionHistory;
pub use net::{param_count, FrontEnd, QNetwork, Workspace, WIDE};
pub use network::Network;
pub use optim::{RmsProp, TINY_GRAD};
pub use presets::{preset, preset_names, PRESETS};
pub use replay::{Batch, Replay, Transition};
pub use runner::{train, EpisodeStats, EvalTarget, Event, TrainResult};
