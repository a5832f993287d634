//! [`Config`]: every hyperparameter of a training run, as one serde structure.
//!
//! Defaults are Table IV of the report (and III-B), so `Config::default()` is the
//! report's best agent as its text describes it (average:4 action history,
//! proportional replay 0.5, L2 1e-4; preset `text`). Every rule where the
//! authors' code differs from the text is a field whose default is the text's
//! reading and whose doc comment names the code's value; preset `best` sets
//! them all to the code's. JSON input refuses unknown fields and fills missing
//! ones with defaults, so configs written before a field existed load unchanged.

use crate::net::{ConvLayer, FrontEnd};
use crate::Error;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
use worldgen::task::{Action, EnvConfig};

/// A whole training run's configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// The Q-network's hidden layers.
    pub network: NetworkConfig,
    /// Loss function and weight penalty.
    pub loss: LossConfig,
    /// RMSProp parameters.
    pub optimizer: RmsPropConfig,
    /// Q-learning parameters: discount, batch, schedule of learning steps, targets.
    pub dqn: DqnConfig,
    /// Experience replay.
    pub replay: ReplayConfig,
    /// Action history appended to the network input (II-B); `"none"`, `"last:N"`,
    /// `"sum"`, `"normed-sum"` or `"average:N"` (default `"average:4"`; the
    /// code's best agent: `"average:4"`).
    pub history: History,
    /// Which history each stored transition carries for `s` and `s'`: `"true"`
    /// (default: the history before the transition's action for `s`, after it
    /// for `s'`) or `"code"` (what the authors' code stored; see
    /// [`HistoryStorage`]). Acting always uses the true history.
    #[serde(default)]
    pub history_storage: HistoryStorage,
    /// A visit trace (our addition for aliasing, not in the report): a second
    /// `view x view` input channel, after the history features, that is 1 at every
    /// cell of the view the agent has stood on in this episode (the current cell
    /// included) and 0 elsewhere. The agent computes it from its own moves (dead
    /// reckoning; a move never fails, since leaving the map ends the episode), so
    /// it needs no knowledge of the world. Default off.
    pub visit_trace: bool,
    /// Odometry (our addition, not in the report): two inputs after the
    /// history features and the visit trace, the agent's displacement from
    /// its start, `x / 32` and `y / 32` (x right, y down, in cells, so about
    /// -2..2 on a 70 x 70 map). The agent counts it from its own moves (dead
    /// reckoning, as a drone's odometry does), never from the world. It
    /// gives a recurrent core the way back to its start without having to
    /// integrate its moves itself. For the actor-critic learner only
    /// ([`Config::actor_critic`]; the DQN's replay stores histories as a few
    /// codes). Default off, and left out of the JSON written when off.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub odometry: bool,
    /// A frontier aim (our addition, not in the report): three inputs after
    /// the odometry, where the nearest *frontier* cell lies, a path cell seen
    /// in this episode with a neighbour not yet seen: its displacement from
    /// the agent, `x / 32` and `y / 32` (x right, y down, in cells), and a
    /// third input that is 1 when there is none (then the first two are 0).
    /// Of equally near cells it takes the first in row order. The agent keeps
    /// it from its own views and moves (dead reckoning), never from the world;
    /// it is the bookkeeping the scripted searcher `frontier` walks by, so
    /// once the view has shown an end of the path it points across to where
    /// the path seen at the other end goes on. For the actor-critic learner
    /// only ([`Config::actor_critic`]). Default off, and left out of the JSON
    /// written when off.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub frontier_aim: bool,
    /// A seen map (our addition for aliasing, not in the report): an
    /// egocentric map of what the agent has seen in this episode, `size x size`
    /// cells per channel around it, after the history features and the visit
    /// trace in the network input (see [`SeenMapConfig`]). Computed by the agent
    /// from its own views and moves (dead reckoning), never from the world.
    /// `None` (default, and when the field is missing from JSON; it is then
    /// also left out of the JSON written): no seen map.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seen_map: Option<SeenMapConfig>,
    /// The learner: `None` (default, and when the field is missing from JSON;
    /// it is then also left out of the JSON written) is Q-learning (the DQN, or
    /// DRQN with `network.recurrent`); `Some` is the synchronous advantage
    /// actor-critic (A2C) over a vector of environments, our addition after
    /// the report's A3C proposal (VI-B). It needs `network.recurrent` (its
    /// GRU core; `burn_in` and `train_len` are unused) and uses `optimizer`,
    /// `loss.l2` / `loss.l2_form`, `history`, `visit_trace`, `env`, `episodes`,
    /// `expansion_episodes`, `world_order` and the evaluation fields;
    /// `dqn`, `replay`, `epsilon` and `loss.kind` do not apply (see
    /// [`ActorCriticConfig`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub actor_critic: Option<ActorCriticConfig>,
    /// How an episode picks its training world when `train` is given several.
    pub world_order: WorldOrder,
    /// Exploration schedule during training.
    pub epsilon: EpsilonSchedule,
    /// Training episodes per run (default 1000).
    pub episodes: u32,
    /// Episodes over which expansive sampling (II-E) grows the start area to the
    /// whole world (default 250; 0 samples every valid start from the first episode).
    pub expansion_episodes: u32,
    /// The task's rules: view size (pixels), step limit (steps), target reward and
    /// reward shaping.
    pub env: EnvConfig,
    /// A checkpoint (and, if a test set is given, an evaluation) after every this many
    /// episodes; 0 = none during training (default 100). The final network is
    /// always in the [`crate::TrainResult`].
    pub checkpoint_every: u32,
    /// Probability of a random action during evaluation (default 0.1, as III-C;
    /// 0 = greedy).
    pub eval_epsilon: f32,
    /// A run stops as diverged when any Q-value it computes is NaN, infinite or
    /// larger in magnitude than this (default 1e6, in reward units).
    pub divergence_q: f32,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            network: NetworkConfig::default(),
            loss: LossConfig::default(),
            optimizer: RmsPropConfig::default(),
            dqn: DqnConfig::default(),
            replay: ReplayConfig::default(),
            history: History::Average(4),
            history_storage: HistoryStorage::True,
            visit_trace: false,
            odometry: false,
            frontier_aim: false,
            seen_map: None,
            actor_critic: None,
            world_order: WorldOrder::Uniform,
            epsilon: EpsilonSchedule::default(),
            episodes: 1000,
            expansion_episodes: 250,
            env: EnvConfig::default(),
            checkpoint_every: 100,
            eval_epsilon: 0.1,
            divergence_q: 1e6,
        }
    }
}

/// The Q-network: by default the multilayer perceptron (inputs -> hidden layers
/// (ReLU) -> 4 linear outputs), optionally behind a convolutional front-end over
/// the view; with [`NetworkConfig::recurrent`] a GRU layer and a linear head
/// instead (DRQN, [`crate::DrqnAgent`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct NetworkConfig {
    /// Widths of the hidden layers, in neurons, input side first (default `[64]`,
    /// as II-A). Every width must be at least 1; an empty list is a linear model.
    /// Unused when `recurrent` is set.
    pub hidden: Vec<usize>,
    /// Convolutional layers over the `view x view` view, input side first (V-D
    /// (1)); their flattened output replaces the view in the MLP's input, the
    /// history features follow it. Each layer has stride 1, "valid" padding (no
    /// padding: the side shrinks by `kernel - 1` pixels) and ReLU. Default empty
    /// (no front-end; the view goes straight to the MLP, and the field is left
    /// out of the JSON). Every kernel must fit its layer's input.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub conv: Vec<ConvLayer>,
    /// `Some`: a recurrent Q-network (one GRU layer, then a linear layer to the 4
    /// Q-values) trained on sequences from an episodic replay, in place of the
    /// MLP. `None` (default, and when the field is missing from JSON; it is then
    /// also left out of the JSON written): the MLP of `hidden`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recurrent: Option<RecurrentConfig>,
}

impl Default for NetworkConfig {
    fn default() -> Self {
        NetworkConfig {
            hidden: vec![64],
            conv: Vec::new(),
            recurrent: None,
        }
    }
}

/// The seen map of [`Config::seen_map`]: every cell the agent has had in view
/// in this episode, in a window of `size x size` cells centred on the agent
/// (row-major, `y` down, like the view), one channel after another in the order
/// pixels, seen, visits (channels switched off are left out).
///
/// Positions are by dead reckoning: the start is (0, 0) and each action moves
/// the agent one cell (a move never fails, since leaving the map ends the
/// episode). Every cell seen in the episode is kept, also once it has left the
/// window, and comes back when the agent returns; a new episode forgets them
/// all. Replay stores each cell as one byte (see [`crate::Replay`]).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SeenMapConfig {
    /// Side of the window, in cells (pixels of the world): odd, at least the
    /// view (`env.view`) and at most [`MAX_SEEN_MAP`] (default 15).
    pub size: u32,
    /// The pixel channel: the value last seen at each cell (the observation's
    /// value, so on the config's observation scale), 0 where nothing was seen
    /// (default true).
    pub pixels: bool,
    /// The seen channel: 1 where the cell has been in view in this episode, 0
    /// elsewhere, so that seen background and unseen cells differ (default true).
    pub seen: bool,
    /// The visit channel: 1 where the agent has stood in this episode (the
    /// current cell included), 0 elsewhere; the visit trace of
    /// [`Config::visit_trace`] over the map's window (default true).
    pub visits: bool,
}

impl Default for SeenMapConfig {
    fn default() -> Self {
        SeenMapConfig {
            size: 15,
            pixels: true,
            seen: true,
            visits: true,
        }
    }
}

impl SeenMapConfig {
    /// Number of channels switched on (0 to 3).
    pub fn channels(&self) -> usize {
        self.pixels as usize + self.seen as usize + self.visits as usize
    }

    /// Number of network inputs: `channels() * size * size`.
    pub fn len(&self) -> usize {
        self.channels() * (self.size as usize).pow(2)
    }

    /// True when the map adds no input (no channel switched on).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The recurrent Q-network and its sequence training (after Hausknecht & Stone's
/// DRQN): the hidden state is carried through an episode while acting (zero at
/// its start); a learning step replays windows of `burn_in + train_len`
/// consecutive steps of stored episodes, the first `burn_in` only to warm up the
/// hidden state from zero (no loss, no gradient), the last `train_len` with a TD
/// loss each.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct RecurrentConfig {
    /// GRU hidden-state size, in units (default 64).
    pub units: usize,
    /// Steps of a replayed window before its training part that only warm up the
    /// hidden state (default 8; 0 = start from the zero state). Steps before the
    /// episode's start are not replayed: the state is zero there, as when acting.
    pub burn_in: usize,
    /// Steps of a replayed window with a TD loss, each from one stored transition
    /// (default 16; at least 1). Steps past the episode's end are padding and
    /// masked out of the loss.
    pub train_len: usize,
}

impl Default for RecurrentConfig {
    fn default() -> Self {
        RecurrentConfig {
            units: 64,
            burn_in: 8,
            train_len: 16,
        }
    }
}

/// The actor-critic learner of [`Config::actor_critic`] (A2C, Mnih et al.
/// 2016, synchronous): `envs` environments advance in lockstep; every
/// `rollout` steps of each, one update on the `envs x rollout` transitions
/// just collected, back-propagated through time over the rollout from the
/// GRU states it started with (the states carry on across rollouts, their
/// gradient stops at the rollout's start). The head gives 4 action logits
/// and a state value; acting samples the softmax policy (stream
/// [`crate::rng::ACTION`]). The loss, a mean over the transitions, is
/// `-log pi(a|s) A + value_coef (V(s) - R)^2 / 2 - entropy_coef H(pi(.|s))`
/// with GAE(lambda) advantages `A` and returns `R = A + V(s)`, plus the L2
/// penalty of `loss.l2`; the gradient is clipped to a global norm of
/// `max_grad_norm` and applied by RMSProp (`optimizer`).
///
/// Evaluation is the protocol's, as for every agent: the argmax of the 4
/// logits with `eval_epsilon` random actions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ActorCriticConfig {
    /// Environments run in lockstep (default 16; 1..=1024). Each takes the next
    /// episode (world, start) when its episode ends, until `episodes` have
    /// started.
    pub envs: usize,
    /// Steps of every environment per update (default 16; 1..=4096): the BPTT
    /// length.
    pub rollout: usize,
    /// Discount (default 0.99).
    pub gamma: f32,
    /// GAE's lambda (default 0.95; 1 = Monte-Carlo returns within the rollout,
    /// bootstrapped at its end).
    pub gae_lambda: f32,
    /// Weight of the value loss (default 0.5).
    pub value_coef: f32,
    /// Weight of the entropy bonus (default 0.01).
    pub entropy_coef: f32,
    /// The gradient's global L2 norm is clipped to this (default 0.5; 0 = no
    /// clipping).
    pub max_grad_norm: f32,
    /// A step-limit cut: `terminal` (no bootstrap, as the report's DQN) or
    /// `bootstrap` (default: the value of the last observation, from the state
    /// the episode reached, stands for the rest).
    pub truncation: Truncation,
    /// PPO (Schulman et al. 2017) instead of A2C's single step per rollout:
    /// several epochs over the rollout in minibatches of whole lanes, with the
    /// clipped surrogate. `None` (default, and when the field is missing from
    /// JSON; it is then also left out of the JSON written): A2C, which is PPO
    /// with 1 epoch, 1 minibatch and no advantage normalisation (the ratio is
    /// then exactly 1, so the clip never acts).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ppo: Option<PpoConfig>,
    /// The learning rate over the run: `constant` (default, and when the field
    /// is missing from JSON; it is then also left out of the JSON written) or
    /// `linear`, [`RmsPropConfig::lr`] times `1 - started / episodes` at each
    /// update (`started`: episodes begun before it; 0 once every reported
    /// episode has begun), the annealing of CleanRL's PPO (`anneal_lr`). See
    /// [`LrSchedule`].
    #[serde(skip_serializing_if = "LrSchedule::is_constant")]
    pub lr_schedule: LrSchedule,
    /// Imitation of a scripted teacher over the run's first episodes
    /// (behaviour cloning, or DAgger with [`Mixing::Linear`]), then the
    /// learner's own loss. `None` (default, and when the field is missing
    /// from JSON; it is then also left out of the JSON written): no teacher.
    /// See [`ImitationConfig`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub imitation: Option<ImitationConfig>,
    /// Probability that a training step's move is replaced by a uniformly
    /// random one (of the 4, the chosen one included), as the protocol's
    /// evaluation does with `eval_epsilon` (default 0, and left out of JSON
    /// when 0; in [0, 1]). The learner then trains in the task it is scored
    /// in: the random move is the environment's, not the agent's, so the
    /// policy term keeps the log-probability of the move the agent (or, when
    /// imitating, the teacher or the agent) chose, while the memory, the
    /// teacher and the environment get the move made. One draw a step (and a
    /// second for the random move when it explores) from stream
    /// [`crate::rng::EPSILON`], as the DQN's epsilon-greedy; none when 0, so
    /// runs without it are unchanged bit for bit.
    #[serde(skip_serializing_if = "is_zero")]
    pub action_noise: f32,
}

/// Imitation of a scripted teacher ([`ActorCriticConfig::imitation`]): in
/// each of the episodes `0..episodes`, a teacher of its own per lane is told
/// every observation and gives the action it would take, the step's
/// *label*. On those steps the policy-gradient term of the loss is replaced
/// by the cross-entropy `-coef log pi(label | s)` (the A2C term with an
/// advantage of `coef` on the label, also under PPO, whose clip is not
/// applied to it); the value and entropy terms stay as they are, the value
/// learning the returns of the steps as they were taken. Episodes from
/// `episodes` on have no teacher and learn by the learner's own loss.
///
/// The teacher sees only what the agent can know (the view and its own
/// track) and is told the move taken when it was not the teacher's, so that
/// its track stays true whoever acts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ImitationConfig {
    /// The teacher: `frontier` (default) or `frontier-sweep`.
    pub teacher: Teacher,
    /// Episodes `0..episodes` of the run are imitated (default 12000; at
    /// least 1). Larger than the run's `episodes`: the whole run.
    pub episodes: u32,
    /// Weight of the cross-entropy to the teacher's action (default 1;
    /// finite, more than 0).
    pub coef: f32,
    /// Who acts on an imitated step: `teacher` (behaviour cloning) or
    /// `linear` (default; DAgger's mixing, Ross et al. 2011).
    pub mixing: Mixing,
    /// Weight of the cross-entropy to the teacher's action *added* to the
    /// learner's own loss on every step after the imitated episodes (default
    /// 0, and left out of JSON when 0: the teacher stops there). When more
    /// than 0 the teacher goes on labelling every step, the agent makes
    /// every move, and the policy term is the learner's own plus
    /// `coef_after` times the cross-entropy (a behaviour-cloning auxiliary
    /// loss, as in DQfD, Hester et al. 2018). Finite, at least 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub coef_after: f32,
    /// Episodes right after the imitated ones in which only the value term
    /// learns (default 0, and left out of JSON when 0): the agent makes every
    /// move, the policy, entropy and auxiliary terms of those steps are left
    /// out of the loss, so that the value, which learnt the returns of the
    /// teacher's and the agent's mixed moves, learns the agent's own before
    /// its advantages move the policy. (The network is shared, so the value's
    /// gradient still moves the policy's recurrent features.)
    #[serde(skip_serializing_if = "is_zero_u32")]
    pub value_warmup: u32,
}

/// True for 0 (serde leaves such a field out of written JSON).
fn is_zero(v: &f32) -> bool {
    *v == 0.0
}

/// True for 0 (serde leaves such a field out of written JSON).
fn is_zero_u32(v: &u32) -> bool {
    *v == 0
}

impl Default for ImitationConfig {
    fn default() -> Self {
        ImitationConfig {
            teacher: Teacher::Frontier,
            episodes: 12000,
            coef: 1.0,
            mixing: Mixing::Linear,
            coef_after: 0.0,
            value_warmup: 0,
        }
    }
}

/// The teacher of [`ImitationConfig::teacher`]: a scripted searcher that
/// knows only what the agent can know (the view and its own track) and can be
/// told of a move it did not choose.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum Teacher {
    /// [`crate::scripted::FrontierPolicy`]: walks to the nearest seen path
    /// cell with a neighbour not yet seen.
    #[default]
    Frontier,
    /// [`crate::scripted::FrontierPolicy::sweeping`]: the frontier explorer
    /// that knows the path is one chain and walks only as far as its view
    /// needs (it cuts the path's corners).
    FrontierSweep,
}

/// Who acts on the steps of an imitated episode ([`ImitationConfig::mixing`]).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum Mixing {
    /// The teacher, on every step: the agent learns on the teacher's own
    /// episodes only (behaviour cloning).
    Teacher,
    /// In imitated episode `e` of `episodes`, the teacher with probability
    /// `1 - e / episodes` (computed in f64, one draw a step from stream
    /// [`crate::rng::TEACHER`]), else the agent's own sample: the agent comes
    /// to learn on the states its own moves lead to, and the teacher's labels
    /// say how to recover from them (DAgger with a linearly decaying beta).
    #[default]
    Linear,
}

impl Mixing {
    /// The probability that the teacher acts in episode `e` when episodes
    /// `0..episodes` are imitated (0 from `episodes` on).
    pub fn teacher_share(self, e: u32, episodes: u32) -> f64 {
        if e >= episodes {
            return 0.0;
        }
        match self {
            Mixing::Teacher => 1.0,
            Mixing::Linear => 1.0 - f64::from(e) / f64::from(episodes),
        }
    }
}

/// How [`ActorCriticConfig::lr_schedule`] sets the learning rate of each update.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum LrSchedule {
    /// [`RmsPropConfig::lr`] throughout (SB3's A2C).
    #[default]
    Constant,
    /// Linear decay from [`RmsPropConfig::lr`] to 0 over the run's episodes:
    /// `lr * (1 - started / episodes)`, in f64 and then rounded to f32, with
    /// `started` the episodes begun before the update (at most `episodes`).
    Linear,
}

impl LrSchedule {
    /// True for [`LrSchedule::Constant`] (serde leaves it out of written JSON).
    pub fn is_constant(&self) -> bool {
        *self == LrSchedule::Constant
    }

    /// The learning rate of an update after `started` of `episodes` episodes
    /// have begun, for base rate `lr`.
    pub fn lr(self, lr: f32, started: u64, episodes: u64) -> f32 {
        match self {
            LrSchedule::Constant => lr,
            LrSchedule::Linear => {
                let frac = 1.0 - started.min(episodes) as f64 / episodes.max(1) as f64;
                (f64::from(lr) * frac) as f32
            }
        }
    }
}

/// PPO's part of [`ActorCriticConfig`]: each update runs `epochs` passes over
/// the rollout; each pass splits the lanes into `minibatches` groups (a fresh
/// order per pass from stream [`crate::rng::MINIBATCH`], contiguous groups of
/// that order, sizes differing by at most one) and takes one optimiser step
/// per group on its lanes' whole sequences, from the states they started the
/// rollout with. The policy term is `-min(r A, clip(r, 1 - clip, 1 + clip) A)`
/// with `r = pi(a|s) / pi_old(a|s)` (`pi_old`: the policy that acted); the
/// advantages and returns are computed once, from the values that acted. The
/// value loss is not clipped (CleanRL's `clip_vloss` is not implemented).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Passes over each rollout (default 4; 1..=64).
    pub epochs: usize,
    /// Groups of lanes per pass, one optimiser step each (default 4; 1 to
    /// `envs`).
    pub minibatches: usize,
    /// The ratio's clip range (default 0.1; in (0, 1)).
    pub clip: f32,
    /// Normalise the advantages of each minibatch to mean 0 and standard
    /// deviation 1 (over its transitions, the population standard deviation
    /// plus 1e-8; default true).
    pub normalize_advantages: bool,
}

impl Default for PpoConfig {
    fn default() -> Self {
        PpoConfig {
            epochs: 4,
            minibatches: 4,
            clip: 0.1,
            normalize_advantages: true,
        }
    }
}

impl Default for ActorCriticConfig {
    fn default() -> Self {
        ActorCriticConfig {
            envs: 16,
            rollout: 16,
            gamma: 0.99,
            gae_lambda: 0.95,
            value_coef: 0.5,
            entropy_coef: 0.01,
            max_grad_norm: 0.5,
            truncation: Truncation::Bootstrap,
            ppo: None,
            lr_schedule: LrSchedule::Constant,
            imitation: None,
            action_noise: 0.0,
        }
    }
}

/// The per-sample loss on the TD error.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum LossKind {
    /// Squared TD error (II-A).
    Mse,
    /// Huber loss with [`LossConfig::huber_delta`] ("error clipping" of the DQN
    /// paper: the gradient of the TD error is clipped to `[-delta, delta]`).
    Huber,
}

/// How the L2 penalty is formed from the weights (II-D says "the scaled l2-norm of
/// all weights in all layers").
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum L2Form {
    /// `l2 * sum(w^2)`: weight decay, as Keras' `l2(..)` regulariser (default).
    #[default]
    SquaredNorm,
    /// `l2 * sqrt(sum(w^2))`: the norm itself, the report's words taken
    /// literally; its gradient is `l2 * w / ||w||`, far weaker per weight.
    Norm,
}

/// The loss: `mean over the batch of loss(td) + l2 * sum(w^2)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct LossConfig {
    /// Per-sample loss on the TD error `y - Q(s, a)` (default `mse`).
    pub kind: LossKind,
    /// Huber threshold, in reward units (default 1; used by `huber` only).
    pub huber_delta: f32,
    /// L2 factor (II-D): `l2 * sum(w^2)` over the weight matrices of all layers,
    /// biases excluded (as Keras' `kernel_regularizer=l2(..)`), is added to the
    /// batch-mean loss; its gradient is `2 * l2 * w`. Default 1e-4; 0 = off.
    pub l2: f32,
    /// Squared norm (default) or the norm itself; see [`L2Form`].
    pub l2_form: L2Form,
}

impl Default for LossConfig {
    fn default() -> Self {
        LossConfig {
            kind: LossKind::Mse,
            huber_delta: 1.0,
            l2: 1e-4,
            l2_form: L2Form::SquaredNorm,
        }
    }
}

/// RMSProp: `v = rho * v + (1 - rho) * g^2; w -= lr * g / (sqrt(v) + eps)`, with
/// `v` starting at 0. By default `eps` is added after the square root, as in
/// Keras (whose parameter names, `rho` and `epsilon`, Table IV uses);
/// [`RmsPropConfig::eps_inside_sqrt`] selects TensorFlow's `sqrt(v + eps)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct RmsPropConfig {
    /// Learning rate (default 1e-4).
    pub lr: f32,
    /// Decay of the mean square (default 0.9).
    pub rho: f32,
    /// Added to `sqrt(v)` in the denominator (default 1e-6).
    pub eps: f32,
    /// Use `sqrt(v + eps)` (TensorFlow's `RMSPropOptimizer`, the DQN paper's form)
    /// instead of `sqrt(v) + eps` (default false). With `eps` = 1e-6 the
    /// denominator then never falls below 1e-3, which slows steps on small
    /// gradients (and the L2 decay of unused weights) a great deal.
    pub eps_inside_sqrt: bool,
}

impl Default for RmsPropConfig {
    fn default() -> Self {
        RmsPropConfig {
            lr: 1e-4,
            rho: 0.9,
            eps: 1e-6,
            eps_inside_sqrt: false,
        }
    }
}

/// What a truncated episode's last transition bootstraps from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Truncation {
    /// As the report: the step limit ends the episode like a terminal state, target `y = r`.
    Terminal,
    /// Time-limit aware: `y = r + gamma * max Q(s', .)` on truncation; only
    /// `terminated` transitions (target, off the map) use `y = r`.
    Bootstrap,
}

/// What [`DqnConfig::learning_starts`] counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum StartCount {
    /// Environment steps since the run began (the text).
    EnvSteps,
    /// Transitions filed in the replay memory (the code).
    Stored,
}

/// Q-learning parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DqnConfig {
    /// Discount factor per step (default 0.95).
    pub gamma: f32,
    /// Transitions per minibatch (default 32).
    pub batch_size: usize,
    /// Count (over the whole run) that must reach this before the first learning
    /// step (default 1000); what is counted is [`DqnConfig::learning_starts_count`].
    pub learning_starts: u64,
    /// What `learning_starts` counts: `"env-steps"` (default; the text's "steps
    /// to start learning") or `"stored"` (the code's: transitions filed in the
    /// replay, `len_pos + len_oth >= start_learn` in
    /// `DeepQAgentGpuPropReplay.py`; with proportional replay an episode is
    /// filed at its end, so learning waits for the end of the episode that
    /// crosses the count). The same for uniform replay, which files every step.
    pub learning_starts_count: StartCount,
    /// A learning step after every this many environment steps (default 1).
    pub learn_every: u32,
    /// The target network is a copy of the online network, refreshed after every
    /// this many learning steps (default 250).
    pub target_update: u32,
    /// Double DQN: the online network picks `argmax Q(s', .)`, the target network
    /// values it (default false).
    pub double_dqn: bool,
    /// Handling of episodes cut by the step limit (default `terminal`, as the report).
    pub truncation: Truncation,
    /// Multi-step returns (our addition; default 1, the report's one-step
    /// targets): with n > 1 a stored transition carries
    /// `r_t + gamma r_(t+1) + ... + gamma^(n-1) r_(t+n-1)` and bootstraps with
    /// `gamma^n max Q(s_(t+n), .)`; the last n - 1 transitions of an episode
    /// carry the rewards up to its end and do not bootstrap, so n > 1 requires
    /// `truncation: terminal`. Used by the MLP agent; at most 64.
    pub n_step: u32,
}

impl DqnConfig {
    /// True when a learning step is due after `env_steps` environment steps
    /// with `stored` transitions filed in the replay memory.
    pub fn learning_due(&self, env_steps: u64, stored: usize) -> bool {
        let count = match self.learning_starts_count {
            StartCount::EnvSteps => env_steps,
            StartCount::Stored => stored as u64,
        };
        count >= self.learning_starts && env_steps.is_multiple_of(self.learn_every as u64)
    }
}

impl Default for DqnConfig {
    fn default() -> Self {
        DqnConfig {
            gamma: 0.95,
            batch_size: 32,
            learning_starts: 1000,
            learning_starts_count: StartCount::EnvSteps,
            learn_every: 1,
            target_update: 250,
            double_dqn: false,
            truncation: Truncation::Terminal,
            n_step: 1,
        }
    }
}

/// Kind of experience replay.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum ReplayKind {
    /// One ring buffer; minibatches drawn uniformly with replacement. A
    /// transition can be sampled from the step it happens on.
    Uniform,
    /// Proportional replay (II-C): see [`ReplayConfig`].
    Proportional,
}

/// Experience replay.
///
/// Proportional replay splits `capacity` into two rings of `capacity / 2`
/// transitions each: one for every transition of the episodes that reached the
/// target, one for all others; each overwrites its oldest entries independently.
/// The current episode's transitions are held aside until it ends (only then is it
/// known which section they belong to), so learning sees them only after their
/// episode. A minibatch takes `round(portion * batch_size)` transitions from the
/// rewarding section and the rest from the other, each uniformly with replacement;
/// while one section is empty the whole batch comes from the other (unless
/// [`ReplayConfig::shrink_batches`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ReplayConfig {
    /// `uniform` or `proportional` (default `proportional`).
    pub kind: ReplayKind,
    /// Transitions kept in total (default 100 000).
    pub capacity: usize,
    /// Share of each minibatch from the rewarding section, in [0, 1] (default 0.5;
    /// `proportional` only).
    pub portion: f32,
    /// The code's proportional minibatch (`PropReplayBuffer.draw_batch` in
    /// `sft/agent/DeepQAgentGpuPropReplay.py`; the code's value: true): the
    /// rewarding section gives `min(its length, round(portion * batch_size))`
    /// draws and the other `min(its length, the rest)`, so an empty section
    /// gives none and is not made up by the other (a batch of 32 is 16 + 16 once
    /// both hold 16, 3 + 16 = 19 while the rewarding one holds 3, 16 while it is
    /// empty). The loss is the mean over the rows actually drawn. Default false:
    /// always `batch_size` rows. No effect on uniform replay (the code's uniform
    /// replay always draws a full batch, learning only from 1000 stored
    /// transitions on); not implemented for `network.recurrent`.
    #[serde(default)]
    pub shrink_batches: bool,
}

impl Default for ReplayConfig {
    fn default() -> Self {
        ReplayConfig {
            kind: ReplayKind::Proportional,
            capacity: 100_000,
            portion: 0.5,
            shrink_batches: false,
        }
    }
}

/// Exploration: epsilon falls linearly from `start` to `end` over the first
/// `anneal_fraction * episodes` episodes and stays at `end` after. Epsilon is
/// fixed within an episode: episode `e` (from 0) uses
/// `start + (end - start) * min(1, e / (anneal_fraction * episodes))`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct EpsilonSchedule {
    /// Epsilon of the first episode, a probability (default 1).
    pub start: f32,
    /// Epsilon after the annealing, a probability (default 0.1).
    pub end: f32,
    /// Share of the run's episodes over which epsilon is annealed (default 0.5).
    pub anneal_fraction: f32,
}

impl Default for EpsilonSchedule {
    fn default() -> Self {
        EpsilonSchedule {
            start: 1.0,
            end: 0.1,
            anneal_fraction: 0.5,
        }
    }
}

impl EpsilonSchedule {
    /// Epsilon of episode `episode` (from 0) of a run of `episodes` episodes.
    pub fn at(&self, episode: u32, episodes: u32) -> f32 {
        let span = self.anneal_fraction as f64 * episodes as f64;
        let t = if span <= 0.0 {
            1.0
        } else {
            (episode as f64 / span).min(1.0)
        };
        (self.start as f64 + (self.end as f64 - self.start as f64) * t) as f32
    }
}

/// How [`crate::train`] picks each episode's world among several.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum WorldOrder {
    /// One drawn uniformly per episode from the start stream (default): a fixed
    /// set of training worlds, as Procgen's `num_levels`.
    #[default]
    Uniform,
    /// Episode `e` runs on world `e % len`: given as many worlds as episodes,
    /// every episode meets a new world.
    InOrder,
}

/// The action-history function phi of II-B. Its features follow the view in the
/// network input; all are reset at the start of each episode (all zeros before the
/// first action). One-hot vectors use the action order Up, Down, Left, Right.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum History {
    /// No history features.
    None,
    /// `last:N`: the last N actions as N one-hot rows, most recent first (rows of
    /// actions not yet taken are zero); 4N features.
    Last(usize),
    /// `sum`: how often each action was taken, divided by the number of actions
    /// taken so far (so each element is in [0, 1] and they add up to 1); 4 features.
    /// The report's text; the code's `Sum` is [`History::NormedSum`].
    Sum,
    /// `normed-sum`: the code's `Sum` (`sft/agent/ah/Sum.py`): after each action
    /// its one-hot is added to the 4 values in place, then all 4 are divided by
    /// their largest, so the last action's value is 1 if it is the most
    /// frequent, and older counts fade (Up, Up, Right, Right gives 1, 0, 0, 0;
    /// 1, 0, 0, 0; 1, 0, 0, 1; 0.5, 0, 0, 1). 4 features.
    NormedSum,
    /// `average:N`: the running average of Fig. 2 with granularity N. After each
    /// action, rows j = N-1 down to 1 become `(H[j] + H[j-1]) / 2` in place, then
    /// row 0 becomes the new action's one-hot; 4N features. Values that halve below
    /// [`crate::TINY`] (2^-40, an action not taken for about 40 steps) become 0.
    Average(usize),
}

impl History {
    /// Number of features this history adds to the network input.
    pub fn features(&self) -> usize {
        match *self {
            History::None => 0,
            History::Last(n) | History::Average(n) => n * Action::COUNT,
            History::Sum | History::NormedSum => Action::COUNT,
        }
    }
}

impl History {
    /// True for the histories the code keeps as one array changed in place after
    /// every action (`average:N`, `sum`, `normed-sum`; the code's `RunningAvg` and
    /// `Sum`), false for `none` and `last:N` (the code's `LastN` builds a new
    /// array from the action list each time). See [`HistoryStorage::Code`].
    pub fn in_place(&self) -> bool {
        matches!(
            self,
            History::Average(_) | History::Sum | History::NormedSum
        )
    }
}

/// Which action history a stored transition carries for `s` and `s'`
/// ([`Config::history_storage`]). Only the history features are affected; the
/// visit trace, when on, is always stored as under `true`.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum HistoryStorage {
    /// `"true"`: `s` carries the history before the transition's action (the one
    /// the action was chosen with), `s'` the history after it. The default.
    #[default]
    True,
    /// `"code"`: what the authors' code stored (commit 50135a6,
    /// `sft/runner/Runner.py`, `sft/agent/DeepQAgentGpu.py`,
    /// `sft/agent/DeepQAgentGpuPropReplay.py`). The history is updated with the
    /// action before the transition is stored, and `s` and `s'` read the same
    /// history object, so both carry the history *after* the action just taken.
    /// With proportional replay and an in-place history ([`History::in_place`]:
    /// `average:N`, `sum`, `normed-sum`), the episode's transitions keep
    /// references to that one array until the episode is filed, so every
    /// transition of an episode carries the episode's final history (after its
    /// last action) for both `s` and `s'`. With uniform replay (copied at once)
    /// and with `last:N` or `none` (a new array per call) the history after the
    /// action is what is kept. A terminal `s'` (target or out of bounds; not the
    /// step limit) is stored as zeros, view and history both (the code's
    /// `np.zeros` for `new_state is None`); such a transition never bootstraps,
    /// so those zeros reach no target. Acting uses the true current history.
    Code,
}

impl fmt::Display for History {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            History::None => write!(f, "none"),
            History::Last(n) => write!(f, "last:{n}"),
            History::Sum => write!(f, "sum"),
            History::NormedSum => write!(f, "normed-sum"),
            History::Average(n) => write!(f, "average:{n}"),
        }
    }
}

impl FromStr for History {
    type Err = Error;
    fn from_str(s: &str) -> Result<History, Error> {
        let bad = || {
            Error::Config(format!(
                "history '{s}': use none, sum, normed-sum, last:N or average:N with N >= 1"
            ))
        };
        let n = |rest: &str| -> Result<usize, Error> {
            match rest.parse::<usize>() {
                Ok(n) if n >= 1 => Ok(n),
                _ => Err(bad()),
            }
        };
        match s.split_once(':') {
            None if s == "none" => Ok(History::None),
            None if s == "sum" => Ok(History::Sum),
            None if s == "normed-sum" => Ok(History::NormedSum),
            Some(("last", rest)) => Ok(History::Last(n(rest)?)),
            Some(("average", rest)) => Ok(History::Average(n(rest)?)),
            _ => Err(bad()),
        }
    }
}

/// JSON form of a [`History`]: one of the strings [`History::from_str`] accepts.
impl schemars::JsonSchema for History {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "History".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "type": "string",
            "description": "Action history appended to the network input (II-B): \"none\", \"sum\", \"normed-sum\", \"last:N\" (the last N actions, one-hot) or \"average:N\" (the running average of Fig. 2 with granularity N); N >= 1 and at most MAX_HISTORY (1024, checked when the config is validated).",
            "pattern": "^(none|sum|normed-sum|(last|average):\\+?[0-9]*[1-9][0-9]*)$",
            "examples": ["average:4", "last:1", "none"]
        })
    }
}

impl TryFrom<String> for History {
    type Error = Error;
    fn try_from(s: String) -> Result<History, Error> {
        s.parse()
    }
}

impl From<History> for String {
    fn from(h: History) -> String {
        h.to_string()
    }
}

/// The largest number of hidden layers a config may ask for.
pub const MAX_LAYERS: usize = 16;
/// The widest hidden layer a config may ask for (neurons).
pub const MAX_WIDTH: usize = 4096;
/// The largest minibatch (transitions per learning step).
pub const MAX_BATCH: usize = 65_536;
/// The largest replay capacity (transitions; about 250 bytes each for `best`).
pub const MAX_CAPACITY: usize = 10_000_000;
/// The longest action history (`history: last:N` or `average:N`, actions).
pub const MAX_HISTORY: usize = 1024;
/// Inputs of [`Config::odometry`]: the displacement from the start, x and y.
pub const ODOMETRY_LEN: usize = 2;
/// Cells per unit of the [`Config::odometry`] inputs.
pub const ODOMETRY_SCALE: f32 = 32.0;
/// Inputs of [`Config::frontier_aim`]: the displacement to the nearest
/// frontier cell, x and y (in units of [`ODOMETRY_SCALE`] cells), and 1 when
/// there is none.
pub const FRONTIER_AIM_LEN: usize = 3;
/// The most training episodes of one run.
pub const MAX_EPISODES: u32 = 10_000_000;
/// The widest view (cells per side).
pub const MAX_VIEW: u32 = 63;
/// The longest episode (steps).
pub const MAX_STEPS: u32 = 1_000_000;
/// The widest seen map (`seen_map.size`, cells per side; 3 x 127 x 127 = 48 387
/// inputs with every channel).
pub const MAX_SEEN_MAP: u32 = 127;

impl Config {
    /// Parses a JSON config (unknown fields refused, missing ones defaulted) and
    /// validates it.
    pub fn from_json(json: &str) -> Result<Config, Error> {
        let c: Config = serde_json::from_str(json).map_err(|e| Error::ConfigJson(e.to_string()))?;
        c.validate()?;
        Ok(c)
    }

    /// The config as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a config serialises")
    }

    /// Length of the view part of the network input: `view * view`.
    pub fn observation_len(&self) -> usize {
        (self.env.view * self.env.view) as usize
    }

    /// Length of the agent's memory part of the network input that replay
    /// stores as f32: the history features, then (with
    /// [`Config::visit_trace`]) `view * view` trace cells, then the odometry
    /// and the frontier aim (if on). The seen map follows them
    /// ([`Config::seen_map_len`]).
    pub fn memory_len(&self) -> usize {
        self.history.features()
            + if self.visit_trace {
                self.observation_len()
            } else {
                0
            }
            + if self.odometry { ODOMETRY_LEN } else { 0 }
            + if self.frontier_aim {
                FRONTIER_AIM_LEN
            } else {
                0
            }
    }

    /// Length of the seen-map part of the network input (0 without
    /// [`Config::seen_map`]): [`SeenMapConfig::len`].
    pub fn seen_map_len(&self) -> usize {
        self.seen_map.as_ref().map_or(0, SeenMapConfig::len)
    }

    /// Number of network inputs: view pixels, then history features, then the
    /// visit trace (if on), then the odometry (if on), then the frontier aim
    /// (if on), then the seen map (if on).
    pub fn input_len(&self) -> usize {
        self.observation_len() + self.memory_len() + self.seen_map_len()
    }

    /// The network's convolutional front-end ([`FrontEnd::none`] when
    /// `network.conv` is empty). Panics on layers that do not fit the view (see
    /// [`Config::validate`]).
    pub fn front_end(&self) -> FrontEnd {
        FrontEnd::new(self.env.view as usize, &self.network.conv).expect("a validated config")
    }

    /// The network's sizes: for the MLP its layer sizes ([`Config::layer_sizes`]),
    /// for the recurrent network inputs, GRU units and outputs (4 Q-values, or with
    /// [`Config::actor_critic`] 4 logits and a value).
    pub fn network_sizes(&self) -> Vec<usize> {
        match &self.network.recurrent {
            Some(r) => {
                let heads = if self.actor_critic.is_some() { 1 } else { 0 };
                vec![self.input_len(), r.units, Action::COUNT + heads]
            }
            None => self.layer_sizes(),
        }
    }

    /// The network's MLP layer sizes (as [`crate::QNetwork::sizes`]): its inputs
    /// (the network inputs without a front-end, else the front-end's features
    /// followed by the history features), hidden widths, 4. Panics, as
    /// [`Config::front_end`], on conv layers that do not fit the view.
    /// (The recurrent network's sizes are [`Config::network_sizes`].)
    pub fn layer_sizes(&self) -> Vec<usize> {
        let front = self.front_end();
        let mut s = vec![self.input_len() - front.input_len() + front.features()];
        s.extend_from_slice(&self.network.hidden);
        s.push(Action::COUNT);
        s
    }

    /// Checks every value's range; the message names the offending field.
    pub fn validate(&self) -> Result<(), Error> {
        let err = |m: &str| Err(Error::Config(m.to_string()));
        let unit = |v: f32| (0.0..=1.0).contains(&v);
        if self.network.hidden.contains(&0) {
            return err("network.hidden: every layer needs at least 1 neuron");
        }
        if self.network.hidden.len() > MAX_LAYERS
            || self.network.hidden.iter().any(|&h| h > MAX_WIDTH)
        {
            return Err(Error::Config(format!(
                "network.hidden: at most {MAX_LAYERS} layers of at most {MAX_WIDTH} neurons"
            )));
        }
        FrontEnd::check(self.env.view as usize, &self.network.conv)
            .map_err(|m| Error::Config(format!("network.conv: {m}")))?;
        if let Some(r) = &self.network.recurrent {
            if r.units == 0 || r.units > 4096 {
                return err("network.recurrent.units must be in 1..=4096");
            }
            if r.train_len == 0 {
                return err("network.recurrent.train_len must be at least 1");
            }
            if r.burn_in + r.train_len > 10_000 {
                return err("network.recurrent: burn_in + train_len must be at most 10000");
            }
        }
        if self.odometry && self.actor_critic.is_none() {
            return err("odometry needs the actor-critic learner (set actor_critic): the DQN's replay stores histories as a few codes");
        }
        if self.frontier_aim && self.actor_critic.is_none() {
            return err("frontier_aim needs the actor-critic learner (set actor_critic): the DQN's replay stores histories as a few codes");
        }
        if self.network.recurrent.is_some() && !self.network.conv.is_empty() {
            return err("network.conv and network.recurrent cannot be combined: the GRU takes the view directly");
        }
        if !(self.loss.huber_delta > 0.0 && self.loss.huber_delta.is_finite()) {
            return err("loss.huber_delta must be positive");
        }
        if !(self.loss.l2 >= 0.0 && self.loss.l2.is_finite()) {
            return err("loss.l2 must be >= 0");
        }
        let o = &self.optimizer;
        if !(o.lr > 0.0 && o.lr.is_finite()) {
            return err("optimizer.lr must be positive");
        }
        if !(0.0..1.0).contains(&o.rho) {
            return err("optimizer.rho must be in [0, 1)");
        }
        if !(o.eps > 0.0 && o.eps.is_finite()) {
            return err("optimizer.eps must be positive");
        }
        let d = &self.dqn;
        if !unit(d.gamma) {
            return err("dqn.gamma must be in [0, 1]");
        }
        if d.batch_size == 0 || d.batch_size > MAX_BATCH {
            return Err(Error::Config(format!(
                "dqn.batch_size must be in 1..={MAX_BATCH}"
            )));
        }
        if d.learn_every == 0 {
            return err("dqn.learn_every must be at least 1");
        }
        if d.target_update == 0 {
            return err("dqn.target_update must be at least 1");
        }
        if !(1..=64).contains(&d.n_step) {
            return err("dqn.n_step must be in 1..=64");
        }
        if d.n_step > 1 && d.truncation == Truncation::Bootstrap {
            return err("dqn.n_step > 1 needs dqn.truncation 'terminal'");
        }
        if d.n_step > 1 && self.network.recurrent.is_some() {
            return err("dqn.n_step > 1 is not implemented for network.recurrent");
        }
        let r = &self.replay;
        let min_cap = if r.kind == ReplayKind::Proportional {
            2
        } else {
            1
        };
        if r.capacity < min_cap {
            return err("replay.capacity must be at least 1 (2 for proportional)");
        }
        if r.capacity > MAX_CAPACITY {
            return Err(Error::Config(format!(
                "replay.capacity must be at most {MAX_CAPACITY}"
            )));
        }
        if !unit(r.portion) {
            return err("replay.portion must be in [0, 1]");
        }
        if self.network.recurrent.is_some()
            && (r.shrink_batches || self.history_storage == HistoryStorage::Code)
        {
            return err("replay.shrink_batches and history_storage 'code' are not implemented for network.recurrent");
        }
        if let History::Last(0) | History::Average(0) = self.history {
            return err("history: N must be at least 1");
        }
        if let History::Last(n) | History::Average(n) = self.history {
            if n > MAX_HISTORY {
                return Err(Error::Config(format!(
                    "history: N must be at most {MAX_HISTORY}"
                )));
            }
        }
        let e = &self.epsilon;
        if !unit(e.start) || !unit(e.end) {
            return err("epsilon.start and epsilon.end must be in [0, 1]");
        }
        if !(e.anneal_fraction >= 0.0 && e.anneal_fraction.is_finite()) {
            return err("epsilon.anneal_fraction must be >= 0");
        }
        if self.episodes == 0 || self.episodes > MAX_EPISODES {
            return Err(Error::Config(format!(
                "episodes must be in 1..={MAX_EPISODES}"
            )));
        }
        if self.env.view.is_multiple_of(2) || self.env.view > MAX_VIEW {
            return Err(Error::Config(format!(
                "env.view must be odd and at most {MAX_VIEW}"
            )));
        }
        if self.env.max_steps == 0 || self.env.max_steps > MAX_STEPS {
            return Err(Error::Config(format!(
                "env.max_steps must be in 1..={MAX_STEPS}"
            )));
        }
        if let Some(m) = &self.seen_map {
            if m.size.is_multiple_of(2) || m.size < self.env.view || m.size > MAX_SEEN_MAP {
                return Err(Error::SeenMapSize {
                    size: m.size,
                    view: self.env.view,
                    max: MAX_SEEN_MAP,
                });
            }
            if m.channels() == 0 {
                return err("seen_map: at least one of pixels, seen and visits must be on");
            }
            if self.network.recurrent.is_some() {
                return err("seen_map is not implemented for network.recurrent");
            }
        }
        if let Some(a) = &self.actor_critic {
            if self.network.recurrent.is_none() {
                return err("actor_critic needs network.recurrent (its GRU core); add \"network\": {\"recurrent\": {}}");
            }
            if !(1..=1024).contains(&a.envs) {
                return err("actor_critic.envs must be in 1..=1024");
            }
            if !(1..=4096).contains(&a.rollout) {
                return err("actor_critic.rollout must be in 1..=4096");
            }
            if !unit(a.gamma) {
                return err("actor_critic.gamma must be in [0, 1]");
            }
            if !unit(a.gae_lambda) {
                return err("actor_critic.gae_lambda must be in [0, 1]");
            }
            if !unit(a.action_noise) {
                return err("actor_critic.action_noise must be in [0, 1] (the protocol's evaluation uses 0.1)");
            }
            for (v, name) in [
                (a.value_coef, "value_coef"),
                (a.entropy_coef, "entropy_coef"),
                (a.max_grad_norm, "max_grad_norm"),
            ] {
                if !(v >= 0.0 && v.is_finite()) {
                    return Err(Error::Config(format!(
                        "actor_critic.{name} must be finite and at least 0"
                    )));
                }
            }
            if let Some(p) = &a.ppo {
                if !(1..=64).contains(&p.epochs) {
                    return err("actor_critic.ppo.epochs must be in 1..=64");
                }
                if p.minibatches == 0 || p.minibatches > a.envs {
                    return err("actor_critic.ppo.minibatches must be in 1..=actor_critic.envs");
                }
                if !(p.clip > 0.0 && p.clip < 1.0) {
                    return err("actor_critic.ppo.clip must be in (0, 1)");
                }
            }
            if let Some(i) = &a.imitation {
                if i.episodes == 0 {
                    return err("actor_critic.imitation.episodes must be at least 1 (or leave imitation out)");
                }
                if !(i.coef > 0.0 && i.coef.is_finite()) {
                    return err("actor_critic.imitation.coef must be finite and more than 0");
                }
                if !(i.coef_after >= 0.0 && i.coef_after.is_finite()) {
                    return err("actor_critic.imitation.coef_after must be finite and at least 0");
                }
            }
        }
        if !unit(self.eval_epsilon) {
            return err("eval_epsilon must be in [0, 1]");
        }
        if !(self.divergence_q > 0.0 && self.divergence_q.is_finite()) {
            return err("divergence_q must be positive and finite");
        }
        // every value must survive its own JSON (a float that overflowed to
        // infinity, such as 1e39 read into an f32, would be written as null, and
        // the run folder could never be resumed)
        let json = serde_json::to_string(self).map_err(|e| Error::Config(e.to_string()))?;
        match serde_json::from_str::<Config>(&json) {
            Ok(back) if back == *self => Ok(()),
            _ => err("a value does not round-trip through JSON (a number too large for f32?); use finite values"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sizes beyond the documented caps used to abort on allocation after the
    /// run folder was made; a float beyond f32 became infinity and was written
    /// as null. Each is refused up front with the field's name.
    #[test]
    fn sizes_beyond_the_caps_and_overflowing_floats_are_refused() {
        let check = |json: &str, needle: &str| {
            let e = Config::from_json(json).unwrap_err().to_string();
            assert!(e.contains(needle), "{json}: {e}");
        };
        check(r#"{"network": {"hidden": [100000]}}"#, "network.hidden");
        check(
            r#"{"network": {"hidden": [4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4]}}"#,
            "16 layers",
        );
        check(r#"{"dqn": {"batch_size": 100000000}}"#, "dqn.batch_size");
        check(
            r#"{"replay": {"capacity": 100000000000}}"#,
            "replay.capacity",
        );
        check(
            r#"{"history": "last:1000000"}"#,
            "history: N must be at most 1024",
        );
        check(r#"{"episodes": 4000000000}"#, "episodes");
        check(r#"{"env": {"max_steps": 4000000000}}"#, "env.max_steps");
        check(
            r#"{"divergence_q": 1e39}"#,
            "number out of range at line 1 column 21",
        );
        check(r#"{"optimizer": {"lr": 1e39}}"#, "number out of range");
        // at the caps: accepted
        for ok in [
            r#"{"network": {"hidden": [4096]}}"#,
            r#"{"history": "last:1024"}"#,
            r#"{"dqn": {"batch_size": 65536}}"#,
        ] {
            assert!(Config::from_json(ok).is_ok(), "{ok}");
        }
        // that every preset round-trips, so that the final JSON check refuses
        // none, is presets.rs's `every_preset_is_valid_and_round_trips_through_json`
    }

    #[test]
    fn the_code_options_default_to_the_text_and_read_their_spellings() {
        // a config written before the options existed loads as before
        let old = r#"{"history": "average:4", "replay": {"kind": "proportional", "capacity": 100000, "portion": 0.5}}"#;
        assert_eq!(Config::from_json(old).unwrap(), Config::default());
        assert_eq!(Config::from_json("{}").unwrap(), Config::default());
        let d = Config::default();
        assert_eq!(d.history_storage, HistoryStorage::True);
        assert!(!d.replay.shrink_batches);
        let c = Config::from_json(
            r#"{"history": "normed-sum", "history_storage": "code", "replay": {"shrink_batches": true}}"#,
        )
        .unwrap();
        assert_eq!(c.history, History::NormedSum);
        assert_eq!(c.history_storage, HistoryStorage::Code);
        assert!(c.replay.shrink_batches);
        assert_eq!(c.input_len(), 49 + 4);
        assert!(c.to_json().contains(r#""history_storage": "code""#));
        assert!(d.to_json().contains(r#""history_storage": "true""#));
        assert_eq!(Config::from_json(&c.to_json()).unwrap(), c);
        for bad in [
            r#"{"history_storage": true}"#,
            r#"{"history_storage": "text"}"#,
            r#"{"history": "normed_sum"}"#,
            r#"{"replay": {"shrink_batches": "yes"}}"#,
        ] {
            assert!(Config::from_json(bad).is_err(), "{bad}");
        }
        assert!(History::Average(4).in_place() && History::NormedSum.in_place());
        assert!(!History::Last(4).in_place() && !History::None.in_place());
    }

    #[test]
    fn conv_layers_are_read_checked_and_left_out_when_empty() {
        let c =
            Config::from_json(r#"{"network": {"conv": [{"filters": 8, "kernel": 3}]}}"#).unwrap();
        assert_eq!(c.network.conv, vec![ConvLayer::DEFAULT]);
        assert_eq!(c.network.hidden, vec![64]);
        assert_eq!(c.layer_sizes(), vec![200 + 16, 64, 4]);
        assert_eq!(Config::from_json(&c.to_json()).unwrap(), c);
        // the default has no conv field in its JSON, and reads back without it
        assert!(!Config::default().to_json().contains("conv"));
        assert_eq!(
            Config::from_json(r#"{"network": {"hidden": [64]}}"#).unwrap(),
            Config::default()
        );
        // a kernel larger than its input, zero filters, unknown fields
        for bad in [
            r#"{"network": {"conv": [{"filters": 8, "kernel": 8}]}}"#,
            r#"{"network": {"conv": [{"filters": 8, "kernel": 5}, {"filters": 4, "kernel": 4}]}}"#,
            r#"{"network": {"conv": [{"filters": 0, "kernel": 3}]}}"#,
            r#"{"network": {"conv": [{"filters": 8, "kernel": 0}]}}"#,
        ] {
            let e = Config::from_json(bad).unwrap_err();
            assert!(
                matches!(&e, Error::Config(m) if m.contains("network.conv")),
                "{bad}: {e}"
            );
        }
        for bad in [
            r#"{"network": {"conv": [{"filters": 8, "kernel": 3, "stride": 2}]}}"#,
            r#"{"network": {"conv": [{"filters": 8}]}}"#,
        ] {
            assert!(matches!(
                Config::from_json(bad).unwrap_err(),
                Error::ConfigJson(_)
            ));
        }
        // a smaller view must still fit the kernel
        let mut c = Config::default();
        c.network.conv = vec![ConvLayer::DEFAULT];
        c.env.view = 3;
        assert!(c.validate().is_ok());
        assert_eq!(c.layer_sizes()[0], 8 + 16);
        c.env.view = 1;
        assert!(c.validate().is_err());
    }

    #[test]
    fn seen_map_size_must_be_odd_at_least_the_view_and_at_most_the_limit() {
        // (size, view) -> refused with the typed error, or accepted
        let check = |size: u32, view: u32, ok: bool| {
            let json = format!(r#"{{"seen_map": {{"size": {size}}}, "env": {{"view": {view}}}}}"#);
            match Config::from_json(&json) {
                Ok(c) => {
                    assert!(ok, "{json} was accepted");
                    assert_eq!(c.seen_map_len(), 3 * (size * size) as usize);
                    assert_eq!(
                        c.input_len(),
                        (view * view) as usize + 16 + c.seen_map_len()
                    );
                }
                Err(e) => {
                    assert!(!ok, "{json}: {e}");
                    assert_eq!(
                        e,
                        Error::SeenMapSize {
                            size,
                            view,
                            max: MAX_SEEN_MAP
                        },
                        "{json}"
                    );
                    assert!(e.to_string().contains("seen_map.size"), "{e}");
                }
            }
        };
        check(15, 7, true);
        check(7, 7, true);
        check(MAX_SEEN_MAP, 7, true);
        check(3, 3, true);
        check(14, 7, false);
        check(5, 7, false);
        check(0, 7, false);
        check(MAX_SEEN_MAP + 2, 7, false);
        check(13, 15, false);
        // a missing field is the default, 15 with all three channels
        let c = Config::from_json(r#"{"seen_map": {}}"#).unwrap();
        assert_eq!(c.seen_map, Some(SeenMapConfig::default()));
        assert_eq!(c.seen_map_len(), 675);
        // channels: each can be left out, not all
        let c = Config::from_json(r#"{"seen_map": {"size": 9, "pixels": false}}"#).unwrap();
        assert_eq!(c.seen_map_len(), 2 * 81);
        let e =
            Config::from_json(r#"{"seen_map": {"pixels": false, "seen": false, "visits": false}}"#)
                .unwrap_err();
        assert!(
            matches!(&e, Error::Config(m) if m.contains("seen_map")),
            "{e}"
        );
        // not with the recurrent network; unknown fields refused
        let e = Config::from_json(r#"{"seen_map": {}, "network": {"recurrent": {}}}"#).unwrap_err();
        assert!(
            matches!(&e, Error::Config(m) if m.contains("seen_map")),
            "{e}"
        );
        assert!(matches!(
            Config::from_json(r#"{"seen_map": {"size": 15, "grid": 64}}"#).unwrap_err(),
            Error::ConfigJson(_)
        ));
        // without one: no field in the JSON, no inputs
        assert!(!Config::default().to_json().contains("seen_map"));
        assert_eq!(Config::default().seen_map_len(), 0);
    }
}
