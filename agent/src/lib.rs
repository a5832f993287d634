//! The report's DQN agent and its variants (sections II and III, Table IV).
//!
//! Data flows through these types in this order:
//!
//! * [`Config`] (from [`preset`] / [`preset_on`] or JSON): every hyperparameter
//!   of a run, Table IV's text by default; every rule where the authors' code
//!   differs from the text is a field whose doc names the code's value
//!   (`history_storage`, `replay.shrink_batches`, `optimizer.lr` and
//!   `eps_inside_sqrt`, `dqn.truncation`, `env.out_of_bounds`, `env.start_rule`,
//!   `env.observation`; preset `best` sets them all to the code's).
//! * [`Policy`]: what every actor is to the code that runs it (begin an
//!   episode, a step per reward and observation, the end), played by
//!   [`run_episode`], the one episode loop; a [`Learner`] is a policy that
//!   stores and learns as it goes.
//! * [`train`]: the runner. It owns the loop between the task
//!   ([`worldgen::task::Env`] and [`worldgen::task::StartSampler`], one per
//!   training world) and the learner ([`Agent`], or [`DrqnAgent`] when
//!   [`NetworkConfig::recurrent`] is set, or the vector of environments of
//!   [`ActorCritic`] when [`Config::actor_critic`] is), reports [`EpisodeStats`] and
//!   [`Checkpoint`]s (with an optional [`Evaluation`]) to a callback as
//!   [`Event`]s, and returns a [`TrainResult`] (flagged `diverged` when Q-values
//!   blew up).
//! * [`Agent`]: sees only observations, rewards and its own actions. It builds the
//!   network input from the view and an [`ActionHistory`] (the report's action
//!   history and, with [`Config::visit_trace`], a channel of the cells in view it
//!   has visited, by dead reckoning from its own moves; with
//!   [`Config::seen_map`], an egocentric map of the pixels it has seen in the
//!   episode, placed by the same dead reckoning), acts epsilon-greedily
//!   with its [`QNetwork`] (an MLP, optionally behind a convolutional
//!   [`FrontEnd`] over the view: `network.conv`, preset `conv`), stores
//!   transitions in a [`Replay`] (uniform or proportional; one-step or, with
//!   `dqn.n_step`, n-step returns) and learns with [`RmsProp`] against a target
//!   network.
//! * [`DrqnAgent`]: the recurrent variant (after Hausknecht & Stone's DRQN, preset
//!   `drqn`): a [`GruNetwork`] (one GRU layer, a linear Q head) whose hidden state
//!   is carried through each episode, an [`EpisodeReplay`] of whole episodes
//!   (proportional split kept), and learning steps on windows of burn-in +
//!   training steps with backpropagation through time. Same protocol, streams,
//!   loss, penalty, optimiser and divergence checks as [`Agent`].
//! * [`ActorCritic`]: the synchronous advantage actor-critic (A2C, preset
//!   `a2c-gru`; the modern form of the report's A3C proposal, VI-B): `envs`
//!   environments in lockstep, a [`GruNetwork`] core with a head of 4 action
//!   logits and a value, an update every `rollout` steps with GAE(lambda),
//!   entropy bonus, backpropagation through the rollout, gradient-norm
//!   clipping and [`RmsProp`]; with [`ActorCriticConfig::ppo`], PPO's
//!   epochs of minibatches on the clipped surrogate instead (preset
//!   `ppo-gru`). It sees what the other learners see and is bit-for-bit
//!   reproducible in the same way.
//! * [`Network`]: the trained network of either kind, [`Network::Mlp`] or
//!   [`Network::Recurrent`], as checkpoints hold it and evaluation takes it.
//! * [`Checkpoint`]: network, config, seed and episode as bytes
//!   ([`Checkpoint::to_bytes`], [`Checkpoint::from_bytes`]).
//! * [`evaluate`] / [`Evaluator`]: runs a [`worldgen::TestSet`] without learning,
//!   and gives success, steps, path and Q-values per start ([`Evaluation`]): a
//!   network with every start advancing together (one batched forward pass per
//!   step), any [`Policy`] start by start ([`Evaluator::run_policy`]), or a
//!   scripted reference policy ([`scripted`]: random, oracle, follow, guided,
//!   and the map reader of [`planner`]).
//! * [`relevance`]: relevance maps (VI-A-2), the share of each input (view
//!   pixel, memory feature) in one action's Q-value, or in the difference
//!   of two ([`relevance_contrast`]), by gradient x input or LRP-epsilon
//!   ([`RelevanceMethod`]), for the MLP and its conv front-end.
//!
//! Underneath, [`kernels`] holds every f32 kernel of the networks and the
//! optimiser: fused multiply-add chains in a fixed order per output, run on the
//! fastest instruction set the machine has ([`kernels::KernelPath`]: AVX-512,
//! AVX2 + FMA, or portable), chosen at run time.
//!
//! One `u64` seed fixes a run: the five stochastic processes of III-A draw from
//! separate ChaCha8 streams of it ([`rng`]), the crate uses no threads, and the
//! kernels give the same bits on every path, so the same seed gives
//! bit-identical weights on every run, kernel path and machine with the same
//! build. The crate reads and writes no files.
//!
//! # Against the report
//! `best` is the report's best agent as the authors' code ran it (see
//! [`preset`] for every rule where code and text differ: lr 0.001, epsilon
//! inside RMSProp's square root, the code's history storage and shrinking
//! proportional batches, its out-of-bounds and start boxes, observation scale
//! and step-limit bootstrap); `text` is the report's text read literally
//! (`Config::default()`), and `clean` the code's optimiser and episode rules
//! with textbook replay semantics. How close each comes to the report's
//! numbers, and which difference carries the gap, is measured in the
//! repository's `RESULTS.md` (its ablation); the pieces are checked on their
//! own here (finite-difference gradients of the MLP, the conv front-end and the
//! GRU through time, exact Q* of a small chain, Fig. 2's history, the stored
//! n-step returns).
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

mod a2c;
mod checkpoint;
mod config;
mod dqn;
mod drqn;
mod episodes;
mod error;
mod eval;
mod gru;
mod history;
pub mod kernels;
mod net;
mod network;
mod optim;
pub mod planner;
mod policy;
mod presets;
mod relevance;
mod replay;
pub mod rng;
mod runner;
pub mod scripted;
mod seen;
mod seen_path;

pub use a2c::{ActorCritic, UpdateStats};
pub use checkpoint::Checkpoint;
pub use config::{
    ActorCriticConfig, Config, DqnConfig, EpsilonSchedule, History, HistoryStorage,
    ImitationConfig, L2Form, LossConfig, LossKind, LrSchedule, Mixing, NetworkConfig, PpoConfig,
    RecurrentConfig, ReplayConfig, ReplayKind, RmsPropConfig, SeenMapConfig, StartCount, Teacher,
    Truncation, WorldOrder, MAX_BATCH, MAX_CAPACITY, MAX_EPISODES, MAX_HISTORY, MAX_LAYERS,
    MAX_SEEN_MAP, MAX_STEPS, MAX_VIEW, MAX_WIDTH,
};
pub use dqn::{add_l2_gradient, argmax, td_loss, Agent};
pub use drqn::{add_l2_gradient_gru, DrqnAgent, EpisodeReplay};
pub use episodes::{EpisodeStats, Worlds};
pub use error::{CheckpointError, Divergence, Error};
pub use eval::{evaluate, EvalEpisode, Evaluation, Evaluator, NetworkPolicy, PolicyStart};
pub use gru::{gru_param_count, GruNetwork, GruWorkspace};
pub use history::ActionHistory;
pub use net::{param_count, ConvLayer, FrontEnd, QNetwork, Workspace, WIDE};
pub use network::Network;
pub use optim::{RmsProp, TINY_GRAD};
pub use policy::{
    run_episode, AgentEpisodeStats, EpisodeEnd, EpisodeRun, Learner, Policy, StepRecord,
};
pub use presets::{preset, preset_names, preset_on, resolve_alias, Base, ALIASES, PRESETS};
pub use relevance::{
    relevance, relevance_contrast, relevance_mlp, Relevance, RelevanceError, RelevanceMethod,
};
pub use replay::{Batch, ObsCodec, Replay, Transition};
pub use runner::{train, train_on, EvalTarget, Event, TrainResult};
