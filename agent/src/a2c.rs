//! [`ActorCritic`]: the synchronous advantage actor-critic (A2C) with a GRU
//! core, and PPO on the same rollouts, our addition after the report's A3C
//! proposal (VI-B), used in place of the Q-learners when
//! [`Config::actor_critic`] is set (see [`crate::ActorCriticConfig`] for the
//! loss and [`crate::PpoConfig`] for PPO's passes and clip).
//!
//! # The loop
//! [`ActorCritic::new`] places `envs` lanes, each on an episode of its own
//! (world and start drawn as the DQN runner draws them, episode by episode
//! from the start stream, so episode `e` of an A2C run starts where episode
//! `e` of a DQN run with the same seed does). [`ActorCritic::collect`] then
//! advances every lane `rollout` steps in lockstep: one batched GRU step for
//! all lanes, then each lane, in order, samples its action from the softmax
//! of its 4 logits (stream [`rng::ACTION`]) and steps its environment. A lane
//! whose episode ends takes the next one at once (its state starts from
//! zero). Lanes never idle, so every update has `envs x rollout`
//! transitions: the episodes from `episodes` on are played and learned from
//! but never reported (the runner stops once episodes `0..episodes` have all
//! ended; with fresh training worlds, played in order, they meet the first
//! worlds again). Letting lanes go idle instead made the last updates of a
//! run steps on the few transitions of its last, longest episodes, which
//! undid much of what a long run had learned (measured on 24 000-episode
//! one-corner runs: 0.94 at the last checkpoint before that tail, 0.81 at the
//! end). [`ActorCritic::update`] runs
//! the rollout again as one sequence batch from the states it started with
//! (bit-identical to the acting passes, see [`crate::GruNetwork`]), computes
//! GAE(lambda) advantages backwards per lane, back-propagates the loss
//! through the rollout, adds the L2 gradient, clips the global norm and takes
//! one RMSProp step. The states carry on into the next rollout. With
//! `actor_critic.ppo`, the advantages and returns are computed once from the
//! values that acted, and `epochs` passes over the rollout each take one
//! step per minibatch of lanes (their whole sequences, from the states they
//! started the rollout with), on the clipped surrogate.
//!
//! # Imitation
//! With [`crate::ImitationConfig`] (`actor_critic.imitation`) every lane has a
//! teacher, a [`FrontierPolicy`] of its own (ties from stream
//! [`rng::TEACHER_TIES`]` + lane`), begun on each imitated episode's first
//! observation and told every later one: its action is the step's label.
//! Who acts is the teacher, or under [`crate::Mixing::Linear`] the teacher
//! with the share [`crate::Mixing::teacher_share`] (one draw a step from
//! [`rng::TEACHER`]), else the lane's own sample (drawn in any case, so that
//! the action stream is the same); the teacher is told the move taken
//! ([`FrontierPolicy::took`]). The update replaces the policy term of a
//! labelled step by the cross-entropy to its label (see [`loss_gradient`]);
//! the value learns the returns of the steps as taken. With
//! [`crate::ImitationConfig::coef_after`] the teachers go on labelling
//! after the imitated episodes, the agent makes every move, and the
//! cross-entropy is added to the policy term instead. With
//! [`crate::ImitationConfig::value_warmup`] the episodes right after the
//! imitated ones learn their value term alone. Like the agent, the teacher
//! sees only the observations of its lane's [`Env`], never the world.
//!
//! # Action noise
//! With [`crate::ActorCriticConfig::action_noise`] a step's move is, with
//! that probability, a uniformly random one (stream [`rng::EPSILON`], drawn
//! as the evaluation's epsilon-greedy draws): the protocol's random moves,
//! in training too. They are the environment's: the rollout keeps the move
//! chosen (the agent's sample, or the teacher's when it acts) for the
//! policy term, and the memory, the teacher and the environment get the
//! move made.
//!
//! Bootstrapping: a terminal step (target, off the map) has no successor
//! value; a step-limit cut uses the value of the last observation (computed
//! from the state the episode reached) with `truncation: bootstrap`, none
//! with `terminal`; the rollout's last step uses the value of the lanes'
//! next observation.
//!
//! # Determinism
//! Single-threaded and bit-for-bit reproducible on every kernel path: the
//! network runs through [`crate::kernels`], the softmax and its logarithm
//! through plain f32 arithmetic ([`crate::gru`]'s `exp`, and [`ln`] here), and
//! every sum (advantages, the loss, the gradient norm) runs in a fixed order.
//!
//! [`crate::train`] runs it for a config with `actor_critic`; completed
//! episodes are reported in episode order, so checkpoints fall after the
//! same episode counts as for the DQN.

use crate::config::{ActorCriticConfig, Config, Teacher, Truncation};
use crate::drqn::add_l2_gradient_gru;
use crate::episodes::{EpisodeStats, Pool, Worlds};
use crate::gru::{exp, GruNetwork, GruWorkspace};
use crate::history::ActionHistory;
use crate::network::Network;
use crate::optim::RmsProp;
use crate::policy::{LearnStats, Policy, Steps};
use crate::rng;
use crate::scripted::FrontierPolicy;
use crate::Error;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use worldgen::task::{Action, Env, Outcome};
use worldgen::World;

const NA: usize = Action::COUNT;
/// Outputs per row: 4 logits, then the value.
const NO: usize = NA + 1;
/// The label of a step without a teacher.
const NO_LABEL: u8 = u8::MAX;

/// `ln x` for a positive normal `x`, within about 2 ulp, in plain f32
/// arithmetic (the same bits on every platform, unlike `f32::ln`, which
/// calls the platform's `logf`): `x = m 2^k` with `m` in `[sqrt(1/2),
/// sqrt(2))`, `ln m = 2 atanh(s)`, `s = (m - 1) / (m + 1)`, by its series to
/// `s^11`.
pub(crate) fn ln(x: f32) -> f32 {
    let bits = x.to_bits();
    let mut k = ((bits >> 23) & 0xff) as i32 - 127;
    let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000); // in [1, 2)
    if m > std::f32::consts::SQRT_2 {
        m *= 0.5;
        k += 1;
    }
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let p = 1.0 / 11.0;
    let p = p * s2 + 1.0 / 9.0;
    let p = p * s2 + 1.0 / 7.0;
    let p = p * s2 + 1.0 / 5.0;
    let p = p * s2 + 1.0 / 3.0;
    let p = p * s2 + 1.0;
    let lnm = 2.0 * s * p;
    k as f32 * std::f32::consts::LN_2 + lnm
}

/// The policy of 4 logits: probabilities and their logarithms.
pub(crate) fn softmax(logits: &[f32]) -> ([f32; NA], [f32; NA]) {
    let m = logits[..NA]
        .iter()
        .copied()
        .fold(f32::NEG_INFINITY, f32::max);
    let mut e = [0.0f32; NA];
    let mut s = 0.0f32;
    for k in 0..NA {
        e[k] = exp(logits[k] - m);
        s += e[k];
    }
    let ls = ln(s);
    let mut p = [0.0f32; NA];
    let mut lp = [0.0f32; NA];
    for k in 0..NA {
        p[k] = e[k] / s;
        lp[k] = (logits[k] - m) - ls;
    }
    (p, lp)
}

/// How a rollout step ended its lane's episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
enum StepEnd {
    /// The episode goes on (or the row is padding).
    #[default]
    Running,
    /// A terminal state, or a cut treated as one: no successor value.
    Terminal,
    /// A step-limit cut bootstrapped with the value stored for the step.
    Truncated,
}

/// The transitions of one rollout, time-major (`t * envs + lane`).
#[derive(Clone, Debug, Default)]
pub(crate) struct Rollout {
    /// Steps filled.
    len: usize,
    /// Network inputs, `rollout x envs x input_len`.
    x: Vec<f32>,
    /// True where a lane's episode starts at the step (its state is zero there).
    reset: Vec<bool>,
    /// True where the row is a transition (false: padding of a lane without
    /// an episode, which the vector never has now; kept so that a minibatch
    /// of such rows would be skipped rather than divide by zero).
    valid: Vec<bool>,
    actions: Vec<u8>,
    /// The teacher's action at the step ([`crate::ImitationConfig`]), or
    /// [`NO_LABEL`].
    labels: Vec<u8>,
    /// True where the step's episode is imitated (its label replaces the
    /// policy term); false where a label is an auxiliary loss
    /// ([`crate::ImitationConfig::coef_after`]) or there is none.
    imitated: Vec<bool>,
    /// True where the step's episode is in the value warm-up
    /// ([`crate::ImitationConfig::value_warmup`]): only its value term learns.
    warmup: Vec<bool>,
    rewards: Vec<f32>,
    end: Vec<StepEnd>,
    /// The bootstrap value of a [`StepEnd::Truncated`] step.
    boot: Vec<f32>,
    /// The GRU states the rollout started from, `envs x units`.
    h0: Vec<f32>,
    /// The value of every lane's next observation after the last step.
    last_value: Vec<f32>,
    /// The outputs the lanes acted on, `rollout x envs x 5` (the update's
    /// forward pass gives the same bits; checked in debug builds).
    acted: Vec<f32>,
}

/// One lane's episode in progress.
#[derive(Clone, Debug)]
struct Running {
    index: u32,
    world: usize,
    start: (i32, i32),
    ret: f32,
}

/// One environment of the vector.
#[derive(Clone, Debug)]
struct EnvLane {
    env: Env,
    history: ActionHistory,
    episode: Option<Running>,
    /// The episode started since the last acting step.
    fresh: bool,
    /// The lane's teacher, when the config imitates one.
    teacher: Option<FrontierPolicy>,
    /// The teacher's action for the lane's current observation, in an
    /// episode the teacher labels.
    label: Option<Action>,
}

/// The A2C learner and its vector of environments (see the module doc).
#[derive(Clone, Debug)]
pub struct ActorCritic {
    config: Config,
    ac: ActorCriticConfig,
    input_len: usize,
    net: GruNetwork,
    optimizer: RmsProp,
    pool: Pool,
    start_rng: ChaCha8Rng,
    action_rng: ChaCha8Rng,
    batch_rng: ChaCha8Rng,
    teacher_rng: ChaCha8Rng,
    /// The draws of [`crate::ActorCriticConfig::action_noise`] (stream
    /// [`rng::EPSILON`]).
    noise_rng: ChaCha8Rng,
    lanes: Vec<EnvLane>,
    started: u32,
    states: Vec<f32>,
    rollout: Rollout,
    ws_act: GruWorkspace,
    ws_learn: GruWorkspace,
    input: Vec<f32>,
    grads: crate::kernels::Floats,
    d_out: crate::kernels::Floats,
    adv: Vec<f32>,
    mb: Minibatch,
    steps: Steps,
    stats: LearnStats,
    finished: BTreeMap<u32, EpisodeStats>,
}

/// What [`ActorCritic::update`] reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UpdateStats {
    /// The loss (policy, value and entropy terms, without L2), mean over the
    /// rollout's transitions (PPO: the mean over its optimiser steps).
    pub loss: f32,
    /// Mean |advantage| over them.
    pub adv_abs: f32,
    /// The gradient's global norm before clipping (L2 included; PPO: the
    /// mean over its optimiser steps).
    pub grad_norm: f32,
    /// Transitions in the rollout.
    pub transitions: usize,
    /// Optimiser steps taken (1 for A2C; PPO: epochs x minibatches, less
    /// any minibatch of idle lanes only).
    pub steps: usize,
}

impl ActorCritic {
    /// A fresh learner for `config` (validated here; `actor_critic` and
    /// `network.recurrent` must be set) on `worlds`, its streams from `seed`;
    /// the first `envs` episodes are placed (fewer if `episodes` is smaller).
    pub fn new(config: &Config, worlds: &[World], seed: u64) -> Result<ActorCritic, Error> {
        ActorCritic::on(config, Worlds::Listed(worlds), seed)
    }

    /// [`ActorCritic::new`] on worlds listed in full or made one at a time
    /// ([`Worlds`]): the same bits for the same worlds either way.
    pub fn on(config: &Config, worlds: Worlds<'_>, seed: u64) -> Result<ActorCritic, Error> {
        config.validate()?;
        let ac = config
            .actor_critic
            .clone()
            .ok_or_else(|| Error::Config("actor_critic must be set for ActorCritic".into()))?;
        let units = config
            .network
            .recurrent
            .as_ref()
            .map(|r| r.units)
            .ok_or_else(|| Error::Config("actor_critic needs network.recurrent".into()))?;
        let mut pool = Pool::new(config, worlds)?;
        let net = GruNetwork::with_outputs(
            config.input_len(),
            units,
            NO,
            &mut rng::stream(seed, rng::INIT),
        );
        let n = ac.envs;
        let history = ActionHistory::for_config(config);
        // every lane's environment is replaced by its first episode's
        let first = pool.get(0)?.0.clone();
        let lanes = (0..n)
            .map(|l| EnvLane {
                env: first.clone(),
                history: history.clone(),
                episode: None,
                fresh: false,
                teacher: ac.imitation.as_ref().map(|im| {
                    let rng = rng::stream(seed, rng::TEACHER_TIES + l as u64);
                    match im.teacher {
                        Teacher::Frontier => FrontierPolicy::new(config.env.view, rng),
                        Teacher::FrontierSweep => FrontierPolicy::sweeping(config.env.view, rng),
                    }
                }),
                label: None,
            })
            .collect();
        let mut learner = ActorCritic {
            input_len: config.input_len(),
            optimizer: RmsProp::new(&config.optimizer, net.params().len()),
            grads: crate::kernels::Floats::zeros(net.params().len()),
            net,
            pool,
            start_rng: rng::stream(seed, rng::START),
            action_rng: rng::stream(seed, rng::ACTION),
            batch_rng: rng::stream(seed, rng::MINIBATCH),
            teacher_rng: rng::stream(seed, rng::TEACHER),
            noise_rng: rng::stream(seed, rng::EPSILON),
            lanes,
            started: 0,
            states: vec![0.0; n * units],
            rollout: Rollout::default(),
            ws_act: GruWorkspace::new(),
            ws_learn: GruWorkspace::new(),
            input: Vec::new(),
            d_out: crate::kernels::Floats::default(),
            adv: Vec::new(),
            mb: Minibatch::default(),
            steps: Steps::default(),
            stats: LearnStats::default(),
            finished: BTreeMap::new(),
            config: config.clone(),
            ac,
        };
        for l in 0..n {
            learner.begin_episode(l)?;
        }
        Ok(learner)
    }

    /// The network (4 logits and a value per state).
    pub fn network(&self) -> &GruNetwork {
        &self.net
    }

    /// A copy of the network, as a checkpoint holds it.
    pub fn snapshot(&self) -> Network {
        Network::Recurrent(self.net.clone())
    }

    /// Environment steps taken so far (transitions).
    pub fn env_steps(&self) -> u64 {
        self.steps.env
    }

    /// Updates done so far.
    pub fn updates(&self) -> u64 {
        self.steps.learn
    }

    /// Places the next episode on lane `l`.
    fn begin_episode(&mut self, l: usize) -> Result<(), Error> {
        let lane = &mut self.lanes[l];
        let e = self.started;
        self.started += 1;
        let wi = crate::episodes::pick_world(
            self.config.world_order,
            self.pool.count(),
            e,
            &mut self.start_rng,
        );
        let (env, sampler) = self.pool.get(wi)?;
        let start = sampler.sample(e, &mut self.start_rng);
        lane.env.clone_from(env);
        let obs = lane.env.reset(start)?;
        lane.history.reset();
        lane.history.see(obs);
        let labelled = self
            .ac
            .imitation
            .as_ref()
            .is_some_and(|i| e < i.episodes || i.coef_after > 0.0);
        lane.label = match lane.teacher.as_mut() {
            Some(t) if labelled => Some(t.begin_episode(obs)?),
            _ => None,
        };
        lane.episode = Some(Running {
            index: e,
            world: wi,
            start: (start.x, start.y),
            ret: 0.0,
        });
        lane.fresh = true;
        Ok(())
    }

    /// Per lane, whether its state starts from zero at the next step: its
    /// episode has just begun (or it has none).
    fn reset_flags(&self) -> Vec<bool> {
        self.lanes
            .iter()
            .map(|l| l.fresh || l.episode.is_none())
            .collect()
    }

    /// Writes every lane's network input (its observation and memory
    /// features; zeros for an idle lane) into `out`.
    fn inputs(&self, out: &mut Vec<f32>) {
        out.clear();
        for lane in &self.lanes {
            if lane.episode.is_some() {
                out.extend_from_slice(lane.env.observation());
                out.extend_from_slice(lane.history.features());
            } else {
                out.resize(out.len() + self.input_len, 0.0);
            }
        }
    }

    /// Advances every lane `rollout` steps, storing the transitions for
    /// [`ActorCritic::update`]. Episodes `0..episodes` that end are kept for
    /// [`ActorCritic::take_finished`].
    pub fn collect(&mut self) -> Result<(), Error> {
        let (n, t_max, ni) = (self.ac.envs, self.ac.rollout, self.input_len);
        let units = self.net.units();
        let ro = &mut self.rollout;
        ro.len = 0;
        ro.x.clear();
        ro.reset.clear();
        ro.valid.clear();
        ro.actions.clear();
        ro.labels.clear();
        ro.imitated.clear();
        ro.warmup.clear();
        ro.rewards.clear();
        ro.end.clear();
        ro.boot.clear();
        ro.acted.clear();
        ro.h0.clone_from(&self.states);
        let mut input = std::mem::take(&mut self.input);
        for _ in 0..t_max {
            self.inputs(&mut input);
            let reset = self.reset_flags();
            let out =
                self.net
                    .forward_seq(&input, 1, n, Some(&self.states), &reset, &mut self.ws_act);
            let m = self.steps.check(out, self.config.divergence_q, "q")?;
            self.stats.q(m);
            let out = out.to_vec();
            self.states.copy_from_slice(self.ws_act.state(1, n, units));
            let ro = &mut self.rollout;
            ro.x.extend_from_slice(&input);
            ro.reset.extend_from_slice(&reset);
            ro.acted.extend_from_slice(&out);
            for l in 0..n {
                let lane = &mut self.lanes[l];
                lane.fresh = false;
                let Some(ep) = lane.episode.as_mut() else {
                    let ro = &mut self.rollout;
                    ro.valid.push(false);
                    ro.actions.push(0);
                    ro.labels.push(NO_LABEL);
                    ro.imitated.push(false);
                    ro.warmup.push(false);
                    ro.rewards.push(0.0);
                    ro.end.push(StepEnd::Running);
                    ro.boot.push(0.0);
                    continue;
                };
                let (p, _) = softmax(&out[l * NO..l * NO + NA]);
                let own = Action::from_index(sample(&p, self.action_rng.random::<f32>()));
                let (chosen, label) = match (lane.label, self.ac.imitation.as_ref()) {
                    (Some(label), Some(i)) => {
                        let share = i.mixing.teacher_share(ep.index, i.episodes);
                        let teacher_acts = share >= 1.0
                            || (share > 0.0 && f64::from(self.teacher_rng.random::<f32>()) < share);
                        (if teacher_acts { label } else { own }, Some(label))
                    }
                    _ => (own, None),
                };
                // the environment's random move (`action_noise`): the policy
                // term keeps the chosen move, everything else sees the move made
                let noise = self.ac.action_noise;
                let action = if noise > 0.0 && self.noise_rng.random::<f32>() < noise {
                    Action::from_index(self.noise_rng.random_range(0..Action::COUNT))
                } else {
                    chosen
                };
                if let (Some(label), Some(t)) = (label, lane.teacher.as_mut()) {
                    t.took(label, action);
                }
                let a = chosen.index();
                lane.history.push(action);
                let s = lane.env.step(action);
                lane.history.see(lane.env.observation());
                ep.ret += s.reward;
                self.steps.env += 1;
                let end = if s.terminated {
                    StepEnd::Terminal
                } else if s.truncated {
                    match self.ac.truncation {
                        Truncation::Terminal => StepEnd::Terminal,
                        Truncation::Bootstrap => StepEnd::Truncated,
                    }
                } else {
                    StepEnd::Running
                };
                let ro = &mut self.rollout;
                ro.valid.push(true);
                ro.actions.push(a as u8);
                ro.labels
                    .push(lane.label.map_or(NO_LABEL, |b| b.index() as u8));
                let imitation = self.ac.imitation.as_ref();
                ro.imitated
                    .push(imitation.is_some_and(|i| ep.index < i.episodes));
                ro.warmup.push(imitation.is_some_and(|i| {
                    (i.episodes..i.episodes.saturating_add(i.value_warmup)).contains(&ep.index)
                }));
                ro.rewards.push(s.reward);
                ro.end.push(end);
                ro.boot.push(0.0);
                if let (Some(t), Some(_), false) = (lane.teacher.as_mut(), lane.label, s.done()) {
                    lane.label = Some(t.step(s.reward, lane.env.observation())?);
                }
                if s.done() {
                    let ep = lane.episode.take().expect("running");
                    if end == StepEnd::Truncated {
                        // the value of the last observation, one more GRU step
                        // from the state the episode reached
                        let mut x = lane.env.observation().to_vec();
                        x.extend_from_slice(lane.history.features());
                        let h = &self.states[l * units..(l + 1) * units];
                        let o = self
                            .net
                            .forward_seq(&x, 1, 1, Some(h), &[], &mut self.ws_act);
                        let v = o[NA];
                        self.steps.check(&[v], self.config.divergence_q, "q")?;
                        let ro = &mut self.rollout;
                        let at = ro.boot.len() - 1;
                        ro.boot[at] = v;
                    }
                    let a = self.stats.take();
                    let steps = lane.env.steps();
                    if ep.index < self.config.episodes {
                        self.finished.insert(
                            ep.index,
                            EpisodeStats {
                                episode: ep.index,
                                world: ep.world,
                                start: ep.start,
                                ret: ep.ret,
                                steps,
                                success: s.outcome == Outcome::Target,
                                outcome: s.outcome,
                                epsilon: 0.0,
                                learn_steps: a.learn_steps,
                                loss_mean: a.loss_mean,
                                td_abs_mean: a.td_abs_mean,
                                max_abs_q: a.max_abs_q,
                            },
                        );
                    }
                    self.begin_episode(l)?;
                }
            }
            self.rollout.len += 1;
        }
        // the value of every lane's next observation (its state unchanged)
        self.inputs(&mut input);
        let reset = self.reset_flags();
        let out = self
            .net
            .forward_seq(&input, 1, n, Some(&self.states), &reset, &mut self.ws_act);
        self.rollout.last_value = (0..n).map(|l| out[l * NO + NA]).collect();
        self.input = input;
        assert_eq!(self.rollout.x.len(), self.rollout.len * n * ni);
        Ok(())
    }

    /// The episodes completed so far and not yet taken, in episode order, up
    /// to the first that is still running (so that they come out in order).
    pub fn take_finished(&mut self, next: u32) -> Vec<EpisodeStats> {
        let mut out = Vec::new();
        let mut e = next;
        while let Some(s) = self.finished.remove(&e) {
            out.push(s);
            e += 1;
        }
        out
    }

    /// One update on the rollout [`ActorCritic::collect`] gathered (see the
    /// module doc); `None` when it holds no transition. Public for
    /// benchmarks; [`crate::train`] calls it after every rollout.
    pub fn update(&mut self) -> Result<Option<UpdateStats>, Error> {
        let ro = &self.rollout;
        let (n, t_len) = (self.ac.envs, ro.len);
        let count = ro.valid.iter().filter(|&&v| v).count();
        if count == 0 {
            return Ok(None);
        }
        // advantages and returns from the values that acted (the update's
        // first pass over the whole rollout gives the same bits)
        gae(
            ro,
            &ro.acted,
            n,
            self.ac.gamma,
            self.ac.gae_lambda,
            &mut self.adv,
        );
        let adv_abs = (self
            .adv
            .iter()
            .zip(&ro.valid)
            .filter(|(_, &v)| v)
            .map(|(a, _)| f64::from(a.abs()))
            .sum::<f64>()
            / count as f64) as f32;
        let (epochs, groups, clip, normalize) = match &self.ac.ppo {
            None => (1, 1, None, false),
            Some(p) => (
                p.epochs,
                p.minibatches,
                Some(p.clip),
                p.normalize_advantages,
            ),
        };
        self.optimizer.set_lr(self.ac.lr_schedule.lr(
            self.config.optimizer.lr,
            u64::from(self.started),
            u64::from(self.config.episodes),
        ));
        let mut order: Vec<usize> = (0..n).collect();
        let (mut loss_sum, mut norm_sum, mut steps) = (0.0f64, 0.0f64, 0usize);
        for _ in 0..epochs {
            if groups > 1 {
                // Fisher-Yates, from the last position down
                for i in (1..n).rev() {
                    let j = self.batch_rng.random_range(0..=i);
                    order.swap(i, j);
                }
            }
            for g in 0..groups {
                let lanes = &order[g * n / groups..(g + 1) * n / groups];
                let units = self.net.units();
                self.mb
                    .gather(&self.rollout, &self.adv, lanes, n, self.input_len, units);
                if self.mb.count == 0 {
                    continue;
                }
                if normalize {
                    self.mb.normalize_advantages();
                }
                let mb = &self.mb;
                let b = lanes.len();
                let out = self.net.forward_seq(
                    &mb.x,
                    t_len,
                    b,
                    Some(&mb.h0),
                    &mb.reset,
                    &mut self.ws_learn,
                );
                assert!(
                    self.ac.ppo.is_some()
                        || out
                            .iter()
                            .zip(&self.rollout.acted)
                            .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "the update's forward pass differs from the acting passes"
                );
                let m = self.steps.check(out, self.config.divergence_q, "q")?;
                self.stats.q(m);
                let loss = loss_gradient(
                    mb,
                    out,
                    Coefs {
                        value: self.ac.value_coef,
                        entropy: self.ac.entropy_coef,
                        imitation: self.ac.imitation.as_ref().map_or(0.0, |i| i.coef),
                        after: self.ac.imitation.as_ref().map_or(0.0, |i| i.coef_after),
                    },
                    clip,
                    &mut self.d_out,
                );
                if !loss.is_finite() {
                    return Err(self.steps.diverged(loss, "loss"));
                }
                self.net.backward_seq(
                    &mb.x,
                    t_len,
                    b,
                    &mb.reset,
                    0,
                    &self.d_out,
                    &mut self.ws_learn,
                    &mut self.grads,
                );
                add_l2_gradient_gru(
                    &self.net,
                    &mut self.grads,
                    self.config.loss.l2,
                    self.config.loss.l2_form,
                );
                let norm = clip_global_norm(&mut self.grads, self.ac.max_grad_norm);
                self.optimizer.step(self.net.params_mut(), &self.grads);
                self.steps.learn += 1;
                self.stats.learned(loss, adv_abs);
                loss_sum += f64::from(loss);
                norm_sum += f64::from(norm);
                steps += 1;
            }
        }
        Ok(Some(UpdateStats {
            loss: (loss_sum / steps as f64) as f32,
            adv_abs,
            grad_norm: (norm_sum / steps as f64) as f32,
            transitions: count,
            steps,
        }))
    }
}

/// The lanes of one optimiser step: their rows of a [`Rollout`] (whole
/// sequences, time-major), advantages, returns and the log-probabilities of
/// the actions taken under the policy that acted.
#[derive(Clone, Debug, Default)]
struct Minibatch {
    /// Transitions (valid cells).
    count: usize,
    x: Vec<f32>,
    reset: Vec<bool>,
    valid: Vec<bool>,
    actions: Vec<u8>,
    /// The teacher's actions ([`NO_LABEL`] where none).
    labels: Vec<u8>,
    /// Whether a label replaces the policy term (else it is auxiliary).
    imitated: Vec<bool>,
    /// Whether only the value term learns (the value warm-up).
    warmup: Vec<bool>,
    adv: Vec<f32>,
    /// `A + V_old`.
    ret: Vec<f32>,
    /// `log pi_old(a|s)`.
    old_lp: Vec<f32>,
    h0: Vec<f32>,
}

impl Minibatch {
    /// The rows of `lanes` (of `n`) of `ro`, in that order, with the
    /// advantages `adv` of the whole rollout.
    fn gather(
        &mut self,
        ro: &Rollout,
        adv: &[f32],
        lanes: &[usize],
        n: usize,
        ni: usize,
        units: usize,
    ) {
        self.x.clear();
        self.reset.clear();
        self.valid.clear();
        self.actions.clear();
        self.labels.clear();
        self.imitated.clear();
        self.warmup.clear();
        self.adv.clear();
        self.ret.clear();
        self.old_lp.clear();
        self.h0.clear();
        for &l in lanes {
            self.h0
                .extend_from_slice(&ro.h0[l * units..(l + 1) * units]);
        }
        for t in 0..ro.len {
            for &l in lanes {
                let c = t * n + l;
                self.x.extend_from_slice(&ro.x[c * ni..(c + 1) * ni]);
                self.reset.push(ro.reset[c]);
                self.valid.push(ro.valid[c]);
                let a = ro.actions[c];
                self.actions.push(a);
                self.labels.push(ro.labels[c]);
                self.imitated.push(ro.imitated[c]);
                self.warmup.push(ro.warmup[c]);
                self.adv.push(adv[c]);
                let old = &ro.acted[c * NO..(c + 1) * NO];
                self.ret.push(adv[c] + old[NA]);
                self.old_lp.push(softmax(old).1[a as usize]);
            }
        }
        self.count = self.valid.iter().filter(|&&v| v).count();
    }

    /// Scales the advantages of the valid cells to mean 0 and standard
    /// deviation 1 (population, plus 1e-8), summed in f64 in cell order.
    fn normalize_advantages(&mut self) {
        let cells = || {
            self.adv
                .iter()
                .zip(&self.valid)
                .filter(|(_, &v)| v)
                .map(|(&a, _)| f64::from(a))
        };
        let k = self.count as f64;
        let mean = cells().sum::<f64>() / k;
        let var = cells().map(|a| (a - mean) * (a - mean)).sum::<f64>() / k;
        let sd = var.sqrt() + 1e-8;
        for (a, &v) in self.adv.iter_mut().zip(&self.valid) {
            if v {
                *a = ((f64::from(*a) - mean) / sd) as f32;
            }
        }
    }
}

/// GAE(lambda) advantages of every cell of `ro` (0 on padding) into `adv`,
/// from the outputs `out` of the rollout (`NO` per cell): backwards per lane,
/// `delta = r + gamma V(s') - V(s)`, `A = delta + gamma lambda A'`, where
/// `V(s')` is 0 after a terminal step, the stored value after a bootstrapped
/// cut, the next step's value within the rollout and the lane's last value
/// after its final step, and `A'` is 0 after any end of an episode.
fn gae(ro: &Rollout, out: &[f32], n: usize, gamma: f32, lambda: f32, adv: &mut Vec<f32>) {
    let t_len = ro.len;
    adv.clear();
    adv.resize(t_len * n, 0.0);
    for l in 0..n {
        let mut next_v = ro.last_value[l];
        let mut next_a = 0.0f32;
        for t in (0..t_len).rev() {
            let c = t * n + l;
            if !ro.valid[c] {
                next_v = 0.0;
                next_a = 0.0;
                continue;
            }
            let (succ, carry) = match ro.end[c] {
                StepEnd::Running => (next_v, next_a),
                StepEnd::Terminal => (0.0, 0.0),
                StepEnd::Truncated => (ro.boot[c], 0.0),
            };
            let v = out[c * NO + NA];
            let delta = ro.rewards[c] + gamma * succ - v;
            next_a = delta + gamma * lambda * carry;
            adv[c] = next_a;
            next_v = v;
        }
    }
}

/// The weights of [`loss_gradient`]'s terms.
#[derive(Clone, Copy, Debug)]
struct Coefs {
    /// Of the value loss.
    value: f32,
    /// Of the entropy bonus.
    entropy: f32,
    /// Of the cross-entropy to a labelled cell's teacher action
    /// ([`crate::ImitationConfig::coef`]).
    imitation: f32,
    /// Of the auxiliary cross-entropy of a labelled cell outside the imitated
    /// episodes ([`crate::ImitationConfig::coef_after`]).
    after: f32,
}

/// The loss of the module doc, mean over the valid cells of `mb`, with its
/// advantages and returns held constant, and its gradient with respect to
/// every output (`NO` per cell, 0 on padding) into `d_out`. Returns the
/// loss, summed in f64 in cell order.
///
/// On a cell with a teacher's label `b` ([`crate::ImitationConfig`]) the policy
/// term is the cross-entropy `-c_i log p_b`, with gradient `-c_i (1[k = b] -
/// p_k)`: A2C's term with advantage `c_i` on the label, whatever the
/// learner (PPO's clip does not apply to it). On a labelled cell outside
/// the imitated episodes the learner's own policy term stays and `-c_a log
/// p_b` is added, with gradient `-c_a (1[k = b] - p_k)`. On a cell of the
/// value warm-up ([`crate::ImitationConfig::value_warmup`]) the value term is
/// the whole loss.
///
/// Per cell, with `p = softmax(logits)`, `H = -sum p log p`: the entropy
/// term `-c_e H` has gradient `c_e p_k (log p_k + H)` at logit `k`; the value
/// term `c_v (V - R)^2 / 2` has `c_v (V - R)` at the value. The policy term
/// is A2C's `-A log p_a` (`clip` `None`), with gradient `-A (1[k = a] - p_k)`,
/// or PPO's `-min(r A, clip(r, 1 - e, 1 + e) A)`, `r = exp(log p_a - log
/// p_old_a)`, with gradient `-r A (1[k = a] - p_k)`, or 0 where the clipped
/// term is the smaller (`A > 0` and `r > 1 + e`, or `A < 0` and `r < 1 - e`).
fn loss_gradient(
    mb: &Minibatch,
    out: &[f32],
    coefs: Coefs,
    clip: Option<f32>,
    d_out: &mut crate::kernels::Floats,
) -> f32 {
    let Coefs {
        value: value_coef,
        entropy: entropy_coef,
        imitation,
        after,
    } = coefs;
    let cells = mb.valid.len();
    let inv = 1.0 / mb.count as f32;
    d_out.clear();
    d_out.resize(cells * NO, 0.0);
    let mut loss = 0.0f64;
    for c in 0..cells {
        if !mb.valid[c] {
            continue;
        }
        let o = &out[c * NO..(c + 1) * NO];
        let dv = o[NA] - mb.ret[c];
        if mb.warmup[c] {
            // the value warm-up: the value term alone
            loss += f64::from(0.5 * value_coef * dv * dv);
            d_out[c * NO + NA] = inv * value_coef * dv;
            continue;
        }
        let (p, lp) = softmax(o);
        let label = mb.labels[c];
        let imitated = label != NO_LABEL && mb.imitated[c];
        let (a, ad, clip) = if imitated {
            (label as usize, imitation, None)
        } else {
            (mb.actions[c] as usize, mb.adv[c], clip)
        };
        // the auxiliary cross-entropy's label and weight, if any
        let aux = (label != NO_LABEL && !imitated).then_some((label as usize, after));
        let mut h = 0.0f32;
        for k in 0..NA {
            h -= p[k] * lp[k];
        }
        let (policy, g) = match clip {
            None => (-lp[a] * ad, -ad),
            Some(e) => {
                let r = exp(lp[a] - mb.old_lp[c]);
                let rc = r.clamp(1.0 - e, 1.0 + e);
                let clipped = (ad > 0.0 && r > 1.0 + e) || (ad < 0.0 && r < 1.0 - e);
                (-(r * ad).min(rc * ad), if clipped { 0.0 } else { -r * ad })
            }
        };
        let policy = match aux {
            Some((b, w)) => policy - w * lp[b],
            None => policy,
        };
        loss += f64::from(policy + 0.5 * value_coef * dv * dv - entropy_coef * h);
        let d = &mut d_out[c * NO..(c + 1) * NO];
        for k in 0..NA {
            let onehot = if k == a { 1.0 } else { 0.0 };
            d[k] = inv * (g * (onehot - p[k]) + entropy_coef * p[k] * (lp[k] + h));
            if let Some((b, w)) = aux {
                let onehot = if k == b { 1.0 } else { 0.0 };
                d[k] += inv * (-w * (onehot - p[k]));
            }
        }
        d[NA] = inv * value_coef * dv;
    }
    (loss / mb.count as f64) as f32
}

/// The first action whose cumulative probability exceeds `u` (in `[0, 1)`),
/// the last one if rounding leaves `u` above them all.
fn sample(p: &[f32; NA], u: f32) -> usize {
    let mut c = 0.0f32;
    for (k, &pk) in p.iter().enumerate() {
        c += pk;
        if u < c {
            return k;
        }
    }
    NA - 1
}

/// Scales `g` to a global L2 norm of at most `max` (0: never); returns the norm
/// before, summed in f64 in index order.
fn clip_global_norm(g: &mut [f32], max: f32) -> f32 {
    let norm = g
        .iter()
        .map(|&v| f64::from(v) * f64::from(v))
        .sum::<f64>()
        .sqrt();
    if max > 0.0 && norm > f64::from(max) {
        let s = (f64::from(max) / norm) as f32;
        for v in g.iter_mut() {
            *v *= s;
        }
    }
    norm as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RecurrentConfig;
    use crate::gru::tests::forward_f64;
    use rand::SeedableRng;
    use worldgen::WorldSpec;

    /// A small A2C config: 3 x 3 view, no history, 4 GRU units, 3 lanes of 5
    /// steps, no L2, no clipping (so that the update's gradient is the loss's).
    fn small() -> Config {
        let mut c = crate::preset("a2c-gru").unwrap();
        c.env.view = 3;
        c.history = crate::History::None;
        c.network.recurrent = Some(RecurrentConfig {
            units: 4,
            ..RecurrentConfig::default()
        });
        let ac = c.actor_critic.as_mut().unwrap();
        ac.envs = 3;
        ac.rollout = 5;
        ac.max_grad_norm = 0.0;
        c.loss.l2 = 0.0;
        c.episodes = 30;
        c.checkpoint_every = 10;
        c
    }

    fn static_world() -> Vec<World> {
        vec![WorldSpec::static_world().generate()]
    }

    #[test]
    fn ln_is_accurate_over_the_normal_range() {
        let mut x = f32::MIN_POSITIVE;
        while x < 1e38 {
            let want = (x as f64).ln();
            let got = ln(x) as f64;
            assert!(
                (got - want).abs() <= 2.5e-7 * want.abs().max(1.0),
                "ln({x}) = {got}, want {want}"
            );
            x *= 1.013;
        }
        for k in 0..=3000 {
            let x = 1.0 + k as f32 / 1000.0; // a softmax's sum lies in [1, 4]
            let want = (x as f64).ln();
            assert!((ln(x) as f64 - want).abs() < 2e-7, "ln({x})");
        }
        assert_eq!(ln(1.0), 0.0);
    }

    #[test]
    fn softmax_matches_an_f64_reference() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..1000 {
            let z: Vec<f32> = (0..NA)
                .map(|_| (rng.random::<f32>() - 0.5) * 40.0)
                .collect();
            let (p, lp) = softmax(&z);
            let m = z.iter().copied().fold(f32::NEG_INFINITY, f32::max) as f64;
            let s: f64 = z.iter().map(|&v| (v as f64 - m).exp()).sum();
            for k in 0..NA {
                let want = z[k] as f64 - m - s.ln();
                assert!((lp[k] as f64 - want).abs() < 1e-5, "{z:?}");
                assert!((p[k] as f64 - want.exp()).abs() < 1e-6, "{z:?}");
            }
            assert!((p.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn sampling_follows_the_cumulative_probabilities() {
        let p = [0.1, 0.2, 0.3, 0.4];
        let check = |u: f32, want: usize| assert_eq!(sample(&p, u), want, "u = {u}");
        check(0.0, 0);
        check(0.099, 0);
        check(0.1001, 1);
        check(0.5, 2);
        check(0.61, 3);
        check(0.999_999_9, 3);
        // rounding that leaves u above the total picks the last action
        assert_eq!(sample(&[0.25; 4], 1.0), 3);
    }

    /// A one-lane rollout with the given rewards, ends and values (`V` of each
    /// step, stored as the outputs' value column).
    fn lane(
        rewards: &[f32],
        ends: &[StepEnd],
        values: &[f32],
        boot: &[f32],
        last: f32,
    ) -> (Rollout, Vec<f32>) {
        let t = rewards.len();
        let ro = Rollout {
            len: t,
            valid: vec![true; t],
            rewards: rewards.to_vec(),
            end: ends.to_vec(),
            boot: boot.to_vec(),
            last_value: vec![last],
            actions: vec![0; t],
            ..Rollout::default()
        };
        let mut out = vec![0.0; t * NO];
        for (k, &v) in values.iter().enumerate() {
            out[k * NO + NA] = v;
        }
        (ro, out)
    }

    fn check_gae(ro: &Rollout, out: &[f32], gamma: f32, lambda: f32, want: &[f32]) {
        let mut adv = Vec::new();
        gae(ro, out, 1, gamma, lambda, &mut adv);
        for (k, (a, w)) in adv.iter().zip(want).enumerate() {
            assert!((a - w).abs() < 1e-6, "step {k}: {a} vs {w} ({adv:?})");
        }
    }

    #[test]
    fn gae_bootstraps_where_the_episode_goes_on_and_stops_at_its_end() {
        use StepEnd::*;
        let (g, v) = (0.9f32, [0.5f32, 0.25, 0.125]);
        // lambda 1: discounted return to the terminal step minus the value
        let (ro, out) = lane(
            &[0.0, 0.0, 1.0],
            &[Running, Running, Terminal],
            &v,
            &[0.0; 3],
            7.0,
        );
        check_gae(&ro, &out, g, 1.0, &[g * g - v[0], g - v[1], 1.0 - v[2]]);
        // lambda 0: one-step TD errors; the rollout's end bootstraps with the last value
        let (ro, out) = lane(&[0.0, 0.5, 0.0], &[Running; 3], &v, &[0.0; 3], 2.0);
        check_gae(
            &ro,
            &out,
            g,
            0.0,
            &[g * v[1] - v[0], 0.5 + g * v[2] - v[1], g * 2.0 - v[2]],
        );
        // a bootstrapped cut at step 1 uses its stored value and starts a new
        // episode: nothing flows back across it
        let (ro, out) = lane(
            &[0.0, 0.0, 1.0],
            &[Running, Truncated, Terminal],
            &v,
            &[0.0, 3.0, 0.0],
            9.0,
        );
        let d1 = g * 3.0 - v[1];
        check_gae(
            &ro,
            &out,
            g,
            0.5,
            &[g * v[1] - v[0] + g * 0.5 * d1, d1, 1.0 - v[2]],
        );
        // padding after a lane's last episode has no advantage
        let (mut ro, out) = lane(&[1.0, 0.0], &[Terminal, Running], &v[..2], &[0.0; 2], 5.0);
        ro.valid[1] = false;
        check_gae(&ro, &out, g, 0.95, &[1.0 - v[0], 0.0]);
    }

    /// The loss of `loss_gradient` in f64 from the outputs `out`, the
    /// minibatch's advantages, returns and old log-probabilities held
    /// constant; `clip` as there, `ci` and `ca` the weights of the
    /// cross-entropy on imitated and on other labelled cells.
    fn loss_f64(mb: &Minibatch, out: &[f64], w: [f64; 4], clip: Option<f64>) -> f64 {
        let [vc, ec, ci, ca] = w;
        let (mut sum, mut count) = (0.0, 0usize);
        for c in 0..mb.valid.len() {
            if !mb.valid[c] {
                continue;
            }
            count += 1;
            let o = &out[c * NO..(c + 1) * NO];
            let value = 0.5 * vc * (o[NA] - mb.ret[c] as f64).powi(2);
            if mb.warmup[c] {
                sum += value;
                continue;
            }
            let m = o[..NA].iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let lse = m + o[..NA].iter().map(|&z| (z - m).exp()).sum::<f64>().ln();
            let lp: Vec<f64> = o[..NA].iter().map(|&z| z - lse).collect();
            let h: f64 = -lp.iter().map(|&l| l.exp() * l).sum::<f64>();
            let (a, lpa) = (mb.adv[c] as f64, lp[mb.actions[c] as usize]);
            let label = mb.labels[c] as usize;
            let labelled = mb.labels[c] != NO_LABEL;
            let policy = match clip {
                _ if labelled && mb.imitated[c] => -ci * lp[label],
                None => -lpa * a,
                Some(e) => {
                    let r = (lpa - mb.old_lp[c] as f64).exp();
                    -(r * a).min(r.clamp(1.0 - e, 1.0 + e) * a)
                }
            };
            let policy = if labelled && !mb.imitated[c] {
                policy - ca * lp[label]
            } else {
                policy
            };
            sum += policy + value - ec * h;
        }
        sum / count as f64
    }

    /// Central differences (h = 1e-6) of `loss_f64` in every output against
    /// `loss_gradient`'s, A2C's and PPO's (old log-probabilities spread so
    /// that some ratios fall outside the clip range on either side), with a
    /// teacher's label on every third cell: on half of those the imitation's
    /// cross-entropy replaces the policy term, on the other half it is added;
    /// every fifth cell is in a value warm-up (its value term alone).
    fn check_output_gradient(clip: Option<f32>) {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let cells = 24;
        let valid: Vec<bool> = (0..cells).map(|c| c % 7 != 3).collect();
        let mb = Minibatch {
            count: valid.iter().filter(|&&v| v).count(),
            actions: (0..cells).map(|_| rng.random_range(0..NA) as u8).collect(),
            labels: (0..cells)
                .map(|c| if c % 3 == 1 { (c % NA) as u8 } else { NO_LABEL })
                .collect(),
            imitated: (0..cells).map(|c| c % 6 == 1).collect(),
            warmup: (0..cells).map(|c| c % 5 == 2).collect(),
            adv: (0..cells).map(|_| rng.random::<f32>() - 0.5).collect(),
            ret: (0..cells)
                .map(|_| rng.random::<f32>() * 2.0 - 1.0)
                .collect(),
            old_lp: (0..cells)
                .map(|_| -0.2 - 2.0 * rng.random::<f32>())
                .collect(),
            valid,
            ..Minibatch::default()
        };
        let out: Vec<f32> = (0..cells * NO)
            .map(|_| (rng.random::<f32>() - 0.5) * 3.0)
            .collect();
        let (vc, ec, ci, ca) = (0.5f32, 0.05f32, 0.7f32, 0.3f32);
        let mut d = crate::kernels::Floats::default();
        let coefs = Coefs {
            value: vc,
            entropy: ec,
            imitation: ci,
            after: ca,
        };
        let loss = loss_gradient(&mb, &out, coefs, clip, &mut d);
        let o64: Vec<f64> = out.iter().map(|&v| v as f64).collect();
        let c64 = clip.map(f64::from);
        let w = [vc, ec, ci, ca].map(f64::from);
        let f = |o: &[f64]| loss_f64(&mb, o, w, c64);
        assert!(
            (loss as f64 - f(&o64)).abs() < 1e-5,
            "{loss} vs {}",
            f(&o64)
        );
        let h = 1e-6;
        let mut zero_policy = 0;
        for i in 0..o64.len() {
            let mut up = o64.clone();
            up[i] += h;
            let mut down = o64.clone();
            down[i] -= h;
            let num = (f(&up) - f(&down)) / (2.0 * h);
            assert!(
                (num - d[i] as f64).abs() < 1e-6 + 1e-4 * num.abs(),
                "{clip:?} output {i}: numeric {num}, analytic {}",
                d[i]
            );
            if !mb.valid[i / NO] {
                assert_eq!(d[i], 0.0);
            }
            if i % NO == 0 && mb.valid[i / NO] {
                // the entropy term alone: where the clip cut the policy term
                let c = i / NO;
                let (p, lp) = softmax(&out[c * NO..(c + 1) * NO]);
                let hh: f32 = -(0..NA).map(|k| p[k] * lp[k]).sum::<f32>();
                let entropy_only = ec * p[0] * (lp[0] + hh) / mb.count as f32;
                if (d[i] - entropy_only).abs() < 1e-9 {
                    zero_policy += 1;
                }
            }
        }
        if clip.is_some() {
            assert!(zero_policy > 0, "no ratio fell outside the clip range");
        }
    }

    #[test]
    fn loss_gradient_matches_finite_differences_in_every_output() {
        check_output_gradient(None);
        check_output_gradient(Some(0.2));
    }

    /// The whole update's gradient (through the GRU, over a real rollout with
    /// resets and cut episodes, for the lanes of a minibatch in a shuffled
    /// order) against central differences of the f64 loss in every
    /// parameter, the advantages and returns held at their values: A2C's and
    /// PPO's (the network perturbed away from the one that acted, so that the
    /// ratios differ from 1).
    #[test]
    fn update_gradient_matches_finite_differences_for_every_parameter() {
        for clip in [None, Some(0.2f32)] {
            check_update_gradient(clip, None);
        }
        check_update_gradient(None, Some((0.0, 0)));
        check_update_gradient(Some(0.2), Some((0.3, 0)));
        check_update_gradient(Some(0.2), Some((0.0, 1)));
    }

    /// `imitate`: the first 4 episodes are imitated, so that the rollout
    /// holds imitated cells and others, with that `coef_after` (0: the
    /// others have no label; more: they have an auxiliary one) and that
    /// `value_warmup` (the episodes after the imitated ones whose cells learn
    /// their value alone).
    fn check_update_gradient(clip: Option<f32>, imitate: Option<(f32, u32)>) {
        let worlds = static_world();
        let mut config = small();
        config.actor_critic.as_mut().unwrap().rollout = 30;
        config.env.max_steps = 20;
        if let Some((after, warmup)) = imitate {
            config.actor_critic.as_mut().unwrap().imitation = Some(crate::ImitationConfig {
                episodes: 4,
                coef: 0.7,
                coef_after: after,
                value_warmup: warmup,
                ..Default::default()
            });
        }
        let mut ac = ActorCritic::new(&config, &worlds, 3).unwrap();
        ac.collect().unwrap();
        let ro = ac.rollout.clone();
        let labelled = |c: usize| ro.labels[c] != NO_LABEL;
        let cells = 0..ro.labels.len();
        match imitate {
            None => assert!(cells.clone().all(|c| !labelled(c))),
            Some((after, warmup)) => {
                assert!(cells.clone().any(|c| ro.imitated[c] && labelled(c)));
                // the others: no label without coef_after, an auxiliary one with it
                let others: Vec<usize> = cells.clone().filter(|&c| !ro.imitated[c]).collect();
                assert!(!others.is_empty());
                assert!(others.iter().all(|&c| labelled(c) == (after > 0.0)));
                // cells in the warm-up, and cells after it, where it is asked
                let warm = |c: &usize| ro.valid[*c] && ro.warmup[*c];
                assert_eq!(others.iter().any(warm), warmup > 0);
                assert!(others.iter().any(|c| ro.valid[*c] && !warm(c)));
                assert!(cells.clone().all(|c| !(ro.imitated[c] && ro.warmup[c])));
            }
        }
        // episodes are cut (bootstrapped) and the next start within the rollout
        assert!(ro.reset[ac.ac.envs..].iter().any(|&r| r));
        assert!(ro.end.contains(&StepEnd::Truncated));
        let (n, t) = (ac.ac.envs, ro.len);
        // non-zero biases and larger weights, so that every group matters
        let mut net = ac.net.clone();
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for v in net.params_mut() {
            *v += 0.3 * (rng.random::<f32>() - 0.5);
        }
        let mut adv = Vec::new();
        gae(&ro, &ro.acted, n, ac.ac.gamma, ac.ac.gae_lambda, &mut adv);
        // rewards are rare: spread the advantages (any constants will do)
        for a in adv.iter_mut() {
            *a += rng.random::<f32>() - 0.5;
        }
        // two of the three lanes, or all three where the warm-up's one
        // episode may be on the third
        let warmup = imitate.is_some_and(|i| i.1 > 0);
        let lanes: &[usize] = if warmup { &[2, 0, 1] } else { &[2, 0] };
        let mut mb = Minibatch::default();
        mb.gather(&ro, &adv, lanes, n, ac.input_len, net.units());
        // the minibatch's lanes hold warm-up cells where there are any
        let warm = mb.warmup.iter().zip(&mb.valid).any(|(w, v)| *w && *v);
        assert_eq!(warm, warmup);
        let b = lanes.len();
        let (vc, ec) = (ac.ac.value_coef as f64, ac.ac.entropy_coef as f64);
        let ci = if imitate.is_some() { 0.7 } else { 0.0 };
        let ca = f64::from(imitate.map_or(0.0, |i| i.0));
        // the analytic gradient, as update computes it
        let mut ws = GruWorkspace::new();
        let out = net
            .forward_seq(&mb.x, t, b, Some(&mb.h0), &mb.reset, &mut ws)
            .to_vec();
        let mut d = crate::kernels::Floats::default();
        let coefs = Coefs {
            value: vc as f32,
            entropy: ec as f32,
            imitation: ci as f32,
            after: ca as f32,
        };
        loss_gradient(&mb, &out, coefs, clip, &mut d);
        let mut grads = vec![0.0; net.params().len()];
        net.backward_seq(&mb.x, t, b, &mb.reset, 0, &d, &mut ws, &mut grads);
        // the first rollout starts from zero states, as the f64 reference does
        assert!(mb.h0.iter().all(|&v| v == 0.0));
        let p: Vec<f64> = net.params().iter().map(|&v| v as f64).collect();
        let c64 = clip.map(f64::from);
        let loss = |p: &[f64]| {
            let o = forward_f64(&net, p, &mb.x, t, b, &mb.reset);
            loss_f64(&mb, &o, [vc, ec, ci, ca], c64)
        };
        let h = 1e-6;
        let mut big = 0;
        for i in 0..p.len() {
            let mut pp = p.clone();
            pp[i] += h;
            let up = loss(&pp);
            pp[i] -= 2.0 * h;
            let num = (up - loss(&pp)) / (2.0 * h);
            let err = (num - grads[i] as f64).abs() / (1e-5 + num.abs());
            assert!(
                err < 1e-3,
                "{clip:?} param {i}: numeric {num}, analytic {}",
                grads[i]
            );
            if num.abs() > 1e-4 {
                big += 1;
            }
        }
        // (inputs that are always 0, the view's black pixels, have none)
        assert!(
            big * 8 > p.len(),
            "only {big} of {} gradients are sizeable",
            p.len()
        );
    }

    #[test]
    fn the_linear_schedule_runs_the_rate_down_to_zero_over_the_episodes() {
        use crate::LrSchedule::{Constant, Linear};
        let check = |sched: crate::LrSchedule, started: u64, want: f32| {
            assert_eq!(sched.lr(0.5, started, 1000), want, "{sched:?} at {started}");
        };
        check(Constant, 0, 0.5);
        check(Constant, 5000, 0.5);
        check(Linear, 0, 0.5);
        check(Linear, 250, 0.375);
        check(Linear, 500, 0.25);
        check(Linear, 1000, 0.0);
        // lanes go on beginning episodes after the last reported one
        check(Linear, 1016, 0.0);
    }

    /// With `linear`, an update once every episode has begun has rate 0 and
    /// leaves the weights alone; the same update with `constant` moves them.
    #[test]
    fn a_linear_schedule_stops_learning_once_every_episode_has_begun() {
        let worlds = static_world();
        for (sched, moves) in [
            (crate::LrSchedule::Constant, true),
            (crate::LrSchedule::Linear, false),
        ] {
            let mut config = small();
            // every episode is placed on a lane at the start
            config.episodes = 3;
            config.checkpoint_every = 3;
            config.actor_critic.as_mut().unwrap().lr_schedule = sched;
            let mut ac = ActorCritic::new(&config, &worlds, 5).unwrap();
            let before = ac.network().params().to_vec();
            ac.collect().unwrap();
            let stats = ac.update().unwrap().unwrap();
            assert!(stats.grad_norm > 0.0);
            let after = ac.network().params();
            let same = before
                .iter()
                .zip(after)
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert_eq!(!same, moves, "{sched:?}");
        }
    }

    /// `small()` on `worlds` with a 7 x 7 view and 16 GRU units, imitating
    /// `frontier` over every episode with `mixing`.
    fn imitating(mixing: crate::Mixing, episodes: u32) -> Config {
        let mut c = small();
        c.env.view = 7;
        c.network.recurrent.as_mut().unwrap().units = 16;
        c.episodes = episodes;
        let ac = c.actor_critic.as_mut().unwrap();
        ac.envs = 4;
        ac.rollout = 16;
        ac.imitation = Some(crate::ImitationConfig {
            episodes,
            mixing,
            ..Default::default()
        });
        c
    }

    /// The imitation settings of a config made by [`imitating`].
    fn imitation_of(c: &mut Config) -> &mut crate::ImitationConfig {
        c.actor_critic
            .as_mut()
            .and_then(|ac| ac.imitation.as_mut())
            .expect("an imitating config")
    }

    /// Runs `config` until episodes `0..episodes` have ended; returns them
    /// and the learner.
    fn run_all(config: &Config, worlds: &[World]) -> (Vec<EpisodeStats>, ActorCritic) {
        let mut ac = ActorCritic::new(config, worlds, 5).unwrap();
        let mut done = Vec::new();
        while done.len() < config.episodes as usize {
            ac.collect().unwrap();
            ac.update().unwrap();
            let next = done.len() as u32;
            done.extend(ac.take_finished(next));
        }
        (done, ac)
    }

    fn one_corner_worlds(n: u64) -> Vec<World> {
        (0..n)
            .map(|s| {
                WorldSpec::new(
                    worldgen::Kind::OneCorner,
                    s,
                    &worldgen::WorldParams::default(),
                )
                .unwrap()
                .generate()
            })
            .collect()
    }

    /// With the teacher acting on every step, every training episode is
    /// `frontier`'s, which finds the target from every start; the untrained
    /// network on its own finds it on few.
    #[test]
    fn a_teacher_acting_on_every_step_solves_every_episode() {
        let worlds = one_corner_worlds(4);
        let config = imitating(crate::Mixing::Teacher, 24);
        let (eps, _) = run_all(&config, &worlds);
        assert!(eps.iter().all(|e| e.success), "{eps:?}");
        let mut own = config.clone();
        own.actor_critic.as_mut().unwrap().imitation = None;
        let (eps, _) = run_all(&own, &worlds);
        let solved = eps.iter().filter(|e| e.success).count();
        assert!(solved * 2 < eps.len(), "{solved} of {}", eps.len());
    }

    /// The teacher named is the one that acts: cloned on every step, the
    /// sweeping explorer solves every episode, in other walks than
    /// `frontier`'s on the same worlds (which of the two is shorter on so few
    /// episodes is the draw's: on the one-corner test set they differ by
    /// 1.5%),
    /// and the teacher's name goes into the JSON.
    #[test]
    fn the_teacher_named_is_the_one_that_acts() {
        let worlds = one_corner_worlds(8);
        let frontier = imitating(crate::Mixing::Teacher, 40);
        let mut sweep = frontier.clone();
        let im = imitation_of(&mut sweep);
        im.teacher = Teacher::FrontierSweep;
        let json = serde_json::to_string(&sweep).unwrap();
        assert!(json.contains(r#""teacher":"frontier-sweep""#), "{json}");
        assert_eq!(serde_json::from_str::<Config>(&json).unwrap(), sweep);
        let steps = |c: &Config| {
            let (eps, _) = run_all(c, &worlds);
            assert!(eps.iter().all(|e| e.success), "{eps:?}");
            eps.iter().map(|e| e.steps).collect::<Vec<u32>>()
        };
        assert_ne!(steps(&frontier), steps(&sweep));
    }

    /// Behaviour cloning of `frontier` on 8 one-corner worlds with
    /// `action_noise` `noise` and a memory of the last move (`last:1`), run
    /// until `episodes` have ended: the share that succeeded, whether every
    /// labelled step stored the teacher's label as its action (the lanes'
    /// episodes past `episodes` have no teacher), and the share of steps
    /// whose next input remembers the stored action as the last move.
    fn cloning_under_noise(noise: f32, episodes: u32) -> (f64, bool, f64) {
        let worlds = one_corner_worlds(8);
        let mut config = imitating(crate::Mixing::Teacher, episodes);
        config.history = crate::History::Last(1);
        config.actor_critic.as_mut().unwrap().action_noise = noise;
        let mut ac = ActorCritic::new(&config, &worlds, 5).unwrap();
        let (n, ni, view) = (ac.ac.envs, ac.input_len, 7 * 7);
        let (mut done, mut chosen_kept, mut same, mut pairs) = (Vec::new(), true, 0, 0);
        while done.len() < episodes as usize {
            ac.collect().unwrap();
            let ro = &ac.rollout;
            for c in 0..ro.valid.len() {
                if ro.valid[c] && ro.labels[c] != NO_LABEL {
                    chosen_kept &= ro.actions[c] == ro.labels[c];
                }
                // the same lane's next step, in the same episode
                let next = c + n;
                if ro.valid[c] && next < ro.valid.len() && ro.valid[next] && !ro.reset[next] {
                    let last = &ro.x[next * ni + view..next * ni + view + NA];
                    pairs += 1;
                    same += usize::from(last[ro.actions[c] as usize] == 1.0);
                }
            }
            ac.update().unwrap();
            let next = done.len() as u32;
            done.extend(ac.take_finished(next));
        }
        let wins = done.iter().filter(|e| e.success).count();
        assert!(pairs > 500, "{pairs} pairs of steps");
        (
            wins as f64 / done.len() as f64,
            chosen_kept,
            same as f64 / pairs as f64,
        )
    }

    /// `action_noise` is the environment's: the policy term keeps the move
    /// chosen, the memory gets the move made. With 1, every move is random:
    /// the teacher that chooses every move (behaviour cloning) finds the
    /// target on few episodes, every stored action is still its label, and
    /// the next step's memory shows that move only when the random one
    /// happened to be it (a quarter of the steps). With 0.1 the teacher,
    /// told each move made, still finds the target on almost every episode
    /// (measured: success 1.00 with 0 and 0.1, 0.14 with 1; memory agreeing
    /// with the stored action on 1.00, 0.93 and 0.25 of the steps).
    #[test]
    fn action_noise_replaces_the_moves_made_not_the_moves_chosen() {
        let check = |noise: f32,
                     success: std::ops::RangeInclusive<f64>,
                     agree: std::ops::RangeInclusive<f64>| {
            let (wins, kept, same) = cloning_under_noise(noise, 120);
            eprintln!("action_noise {noise}: success {wins:.3}, memory agrees {same:.3}");
            assert!(
                kept,
                "noise {noise}: a stored action is not the teacher's label"
            );
            assert!(success.contains(&wins), "noise {noise}: success {wins}");
            assert!(
                agree.contains(&same),
                "noise {noise}: memory agrees on {same}"
            );
        };
        check(0.0, 1.0..=1.0, 1.0..=1.0);
        // 0.1 of the moves random, a quarter of those the chosen one anyway
        check(0.1, 0.9..=1.0, 0.88..=0.97);
        check(1.0, 0.0..=0.5, 0.2..=0.3);
    }

    /// A config without `action_noise` reads as 0 and is written without it
    /// (every stored config.json reads as before); 0.1 round-trips.
    #[test]
    fn action_noise_is_left_out_of_json_when_zero() {
        let c = crate::preset("a2c-gru").unwrap();
        let json = serde_json::to_string(&c).unwrap();
        assert!(!json.contains("action_noise"), "{json}");
        assert_eq!(serde_json::from_str::<Config>(&json).unwrap(), c);
        let mut c = c;
        c.actor_critic.as_mut().unwrap().action_noise = 0.1;
        let json = serde_json::to_string(&c).unwrap();
        assert!(json.contains("\"action_noise\":0.1"), "{json}");
        assert_eq!(serde_json::from_str::<Config>(&json).unwrap(), c);
    }

    /// The share of imitated cells of 8 fresh rollouts (not learned from)
    /// whose argmax is the teacher's label.
    fn agreement(ac: &mut ActorCritic) -> f64 {
        let (mut hit, mut all) = (0, 0);
        for _ in 0..8 {
            ac.collect().unwrap();
            let ro = &ac.rollout;
            for (c, &b) in ro.labels.iter().enumerate() {
                if b != NO_LABEL {
                    all += 1;
                    let o = &ro.acted[c * NO..c * NO + NA];
                    hit += usize::from(crate::argmax(o) == b as usize);
                }
            }
        }
        assert!(all > 100, "{all} labelled cells");
        hit as f64 / all as f64
    }

    /// Behaviour cloning learns the teacher: after 400 episodes of it on
    /// one-corner worlds, the greedy action agrees with the teacher's on
    /// most steps of new episodes, far above the untrained network's
    /// (measured: 0.18 untrained and 0.77 after; the floor is 0.6).
    #[test]
    fn cloning_the_teacher_makes_the_greedy_action_agree_with_it() {
        let worlds = one_corner_worlds(8);
        let mut config = imitating(crate::Mixing::Teacher, 400);
        // more episodes imitated than run, so that the check's rollout is too
        imitation_of(&mut config).episodes = 1000;
        config.optimizer.lr = 3e-3;
        let before = agreement(&mut ActorCritic::new(&config, &worlds, 5).unwrap());
        let (_, mut ac) = run_all(&config, &worlds);
        let after = agreement(&mut ac);
        eprintln!("agreement {before:.3} -> {after:.3}");
        assert!(before < 0.4, "{before}");
        assert!(after > 0.6, "{after}");
    }

    /// Under DAgger's linear mixing, the teacher acts on all of the first
    /// episode's steps and on about half of those halfway; the share is
    /// 1 - e / episodes.
    #[test]
    fn linear_mixing_hands_the_moves_over_to_the_agent() {
        use crate::Mixing::{Linear, Teacher};
        assert_eq!(Linear.teacher_share(0, 100), 1.0);
        assert_eq!(Linear.teacher_share(50, 100), 0.5);
        assert_eq!(Linear.teacher_share(100, 100), 0.0);
        assert_eq!(Teacher.teacher_share(99, 100), 1.0);
        assert_eq!(Teacher.teacher_share(100, 100), 0.0);
        let worlds = one_corner_worlds(4);
        let (eps, _) = run_all(&imitating(Linear, 40), &worlds);
        // the first episodes are (almost all) the teacher's, so they succeed
        assert!(eps[..4].iter().all(|e| e.success), "{:?}", &eps[..4]);
        let late = eps[30..].iter().filter(|e| e.success).count();
        assert!(late < 10, "{late} of the last 10 succeeded");
    }

    /// With `coef_after`, the teacher goes on labelling after the imitated
    /// episodes, but the agent makes every move and the labels are
    /// auxiliary (not imitated).
    #[test]
    fn after_the_imitated_episodes_the_teacher_only_labels() {
        let worlds = one_corner_worlds(4);
        let mut config = imitating(crate::Mixing::Teacher, 24);
        let i = imitation_of(&mut config);
        i.episodes = 8;
        i.coef_after = 0.5;
        let (eps, mut ac) = run_all(&config, &worlds);
        assert!(eps[..8].iter().all(|e| e.success), "{:?}", &eps[..8]);
        ac.collect().unwrap();
        let ro = &ac.rollout;
        assert!(ro.labels.iter().all(|&b| b != NO_LABEL));
        assert!(ro.imitated.iter().all(|&m| !m));
        let moved_otherwise = (0..ro.labels.len())
            .filter(|&c| ro.labels[c] != ro.actions[c])
            .count();
        assert!(moved_otherwise * 4 > ro.labels.len(), "{moved_otherwise}");
    }

    #[test]
    fn imitation_is_left_out_of_json_when_off_and_checked_when_on() {
        let c = crate::preset("a2c-gru").unwrap();
        let json = serde_json::to_string(&c).unwrap();
        assert!(!json.contains("imitation"), "{json}");
        let c = imitating(crate::Mixing::Linear, 30);
        let json = serde_json::to_string(&c).unwrap();
        assert!(
            json.contains(
                r#""imitation":{"teacher":"frontier","episodes":30,"coef":1.0,"mixing":"linear"}"#
            ),
            "{json}"
        );
        let back: Config = serde_json::from_str(&json).unwrap();
        assert_eq!(back, c);
        // a value warm-up is written when asked, and read back
        let mut w = c.clone();
        imitation_of(&mut w).value_warmup = 2400;
        let wj = serde_json::to_string(&w).unwrap();
        assert!(
            wj.contains(r#""mixing":"linear","value_warmup":2400}"#),
            "{wj}"
        );
        assert_eq!(serde_json::from_str::<Config>(&wj).unwrap(), w);
        // a teacher other than frontier is refused when read, by name
        let e = serde_json::from_str::<Config>(&json.replace("\"frontier\"", "\"oracle\""))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown variant `oracle`, expected `frontier` or `frontier-sweep`"),
            "{e}"
        );
        let check = |f: &dyn Fn(&mut crate::ImitationConfig), needle: &str| {
            let mut c = imitating(crate::Mixing::Linear, 30);
            f(imitation_of(&mut c));
            let e = c.validate().unwrap_err().to_string();
            assert!(e.contains(needle), "{e}");
        };
        check(&|i| i.episodes = 0, "imitation.episodes");
        check(&|i| i.coef = 0.0, "imitation.coef");
        check(&|i| i.coef = f32::INFINITY, "imitation.coef");
        check(&|i| i.coef_after = -0.1, "imitation.coef_after");
        check(&|i| i.coef_after = f32::NAN, "imitation.coef_after");
        let mut c = imitating(crate::Mixing::Linear, 30);
        imitation_of(&mut c).coef_after = 0.25;
        let json = serde_json::to_string(&c).unwrap();
        assert!(
            json.contains(r#""mixing":"linear","coef_after":0.25}"#),
            "{json}"
        );
    }

    /// A config without the field reads as `constant` and is written without
    /// it (so that every stored config.json reads as before); `linear` round-trips.
    #[test]
    fn the_schedule_is_left_out_of_json_when_constant() {
        let c = crate::preset("a2c-gru").unwrap();
        let json = serde_json::to_string(&c).unwrap();
        assert!(!json.contains("lr_schedule"), "{json}");
        let back: Config = serde_json::from_str(&json).unwrap();
        assert_eq!(back, c);
        let mut c = c;
        c.actor_critic.as_mut().unwrap().lr_schedule = crate::LrSchedule::Linear;
        let json = serde_json::to_string(&c).unwrap();
        assert!(json.contains("\"lr_schedule\":\"linear\""), "{json}");
        let back: Config = serde_json::from_str(&json).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn update_clips_the_global_norm() {
        let mut g = vec![3.0f32, 4.0];
        assert_eq!(clip_global_norm(&mut g, 10.0), 5.0);
        assert_eq!(g, [3.0, 4.0]);
        assert_eq!(clip_global_norm(&mut g, 1.0), 5.0);
        assert!((g[0] - 0.6).abs() < 1e-7 && (g[1] - 0.8).abs() < 1e-7);
        let mut g = vec![30.0f32, 40.0];
        assert_eq!(clip_global_norm(&mut g, 0.0), 50.0);
        assert_eq!(g, [30.0, 40.0]);
    }

    #[test]
    fn configs_without_the_recurrent_core_or_with_bad_values_are_refused() {
        let check = |f: &dyn Fn(&mut Config), needle: &str| {
            let mut c = small();
            f(&mut c);
            let e = c.validate().unwrap_err().to_string();
            assert!(e.contains(needle), "{e}");
        };
        check(&|c| c.network.recurrent = None, "needs network.recurrent");
        check(
            &|c| c.actor_critic.as_mut().unwrap().envs = 0,
            "actor_critic.envs",
        );
        check(
            &|c| c.actor_critic.as_mut().unwrap().rollout = 5000,
            "actor_critic.rollout",
        );
        check(
            &|c| c.actor_critic.as_mut().unwrap().gamma = 1.5,
            "actor_critic.gamma",
        );
        check(
            &|c| c.actor_critic.as_mut().unwrap().gae_lambda = -0.1,
            "gae_lambda",
        );
        check(
            &|c| c.actor_critic.as_mut().unwrap().entropy_coef = f32::NAN,
            "entropy_coef",
        );
        check(
            &|c| c.actor_critic.as_mut().unwrap().max_grad_norm = -1.0,
            "max_grad_norm",
        );
        check(
            &|c| c.actor_critic.as_mut().unwrap().action_noise = 1.5,
            "actor_critic.action_noise must be in [0, 1]",
        );
        check(
            &|c| c.actor_critic.as_mut().unwrap().action_noise = f32::NAN,
            "actor_critic.action_noise",
        );
        let with_ppo = |p: crate::PpoConfig, needle: &str| {
            check(
                &|c| c.actor_critic.as_mut().unwrap().ppo = Some(p.clone()),
                needle,
            )
        };
        let ok = crate::PpoConfig {
            minibatches: 3,
            ..crate::PpoConfig::default()
        };
        let mut c = small();
        c.actor_critic.as_mut().unwrap().ppo = Some(ok.clone());
        assert!(c.validate().is_ok());
        with_ppo(
            crate::PpoConfig {
                epochs: 0,
                ..ok.clone()
            },
            "ppo.epochs",
        );
        with_ppo(
            crate::PpoConfig {
                minibatches: 4,
                ..ok.clone()
            },
            "ppo.minibatches",
        );
        with_ppo(
            crate::PpoConfig {
                minibatches: 0,
                ..ok.clone()
            },
            "ppo.minibatches",
        );
        with_ppo(
            crate::PpoConfig {
                clip: 1.0,
                ..ok.clone()
            },
            "ppo.clip",
        );
        // the DQN learners refuse an actor-critic config's network
        assert!(crate::DrqnAgent::new(&small(), 0).is_err());
    }
}
