//! [`Agent`]: the DQN learner. It sees observations, rewards and its own actions,
//! never the world: [`crate::train`] owns the loop between task and agent.
//!
//! # The algorithm, as this file runs it (III, Table IV)
//! Each step of an episode ([`Policy`] for [`Agent`]):
//! 1. **Act** (`act`): the input is the 7 x 7 view followed by the action
//!    history ([`ActionHistory`], II-B; then the visit trace and the seen map,
//!    if on); with probability epsilon (drawn from
//!    stream [`rng::EPSILON`]) a uniform action (stream [`rng::ACTION`]), else
//!    the first action of highest `Q(s, a)` of the online network.
//! 2. **Store** (`observe`): the transition `(s, a, r, s')` goes into the
//!    [`Replay`] (uniform, or proportional: rewarding and other episodes in
//!    separate sections, III-A), views (and seen maps) as u8 codes; with `dqn.n_step > 1` the
//!    n-step return is stored instead. Under `history_storage: code` the
//!    history stored for `s` is the one after the action, and a terminal `s'`
//!    is stored as zeros, as the authors' code did.
//! 3. **Learn** (`learn`, every `dqn.learn_every` steps once learning has
//!    started), in this order:
//!    * a minibatch of `dqn.batch_size` rows (stream [`rng::MINIBATCH`]);
//!    * targets `y = r + gamma * max_a' Q_target(s', a')` where `s'` bootstraps
//!      (with Double DQN the online network picks `a'`), `y = r` otherwise;
//!    * the loss on `d = Q(s, a) - y` (MSE or Huber, [`td_loss`]), its gradient
//!      at the outputs divided by the rows drawn, back through the network
//!      ([`QNetwork::backward`]);
//!    * plus the L2 penalty's gradient on the weights ([`add_l2_gradient`]);
//!    * one RMSProp update ([`RmsProp::step`]);
//!    * every `dqn.target_update` learning steps, the target network becomes a
//!      copy of the online one.
//!
//!    Every value is checked against `divergence_q` on the way (a diverged run
//!    stops with [`Error::Diverged`]).
//!
//! The arithmetic of the network and the optimiser is in [`crate::kernels`];
//! nothing here depends on which instruction set runs it.

use crate::config::{Config, HistoryStorage, L2Form, LossKind, ReplayKind};
use crate::history::ActionHistory;
use crate::net::{QNetwork, Workspace};
use crate::network::Network;
use crate::optim::RmsProp;
use crate::policy::{learner_counts, EpisodeEnd, LearnStats, Learner, Policy, Steps};
use crate::replay::{Batch, ObsCodec, Replay, Transition};
use crate::rng;
use crate::Error;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use worldgen::task::Action;

/// The per-sample TD loss and its derivative with respect to `Q(s, a)`, for the
/// TD error `d = Q(s, a) - y`: MSE `d^2` (derivative `2d`), Huber `d^2 / 2` for
/// `|d| <= delta`, else `delta * (|d| - delta / 2)` (derivative `clamp(d, -delta,
/// delta)`).
pub fn td_loss(kind: LossKind, delta: f32, d: f32) -> (f32, f32) {
    match kind {
        LossKind::Mse => (d * d, 2.0 * d),
        LossKind::Huber => {
            if d.abs() <= delta {
                (0.5 * d * d, d)
            } else {
                (delta * (d.abs() - 0.5 * delta), delta * d.signum())
            }
        }
    }
}

/// A DQN agent (II-A to II-D): online and target [`QNetwork`], RMSProp, replay,
/// action history and epsilon-greedy acting.
///
/// Protocol per episode: [`Agent::begin_episode`] with the first observation, then
/// [`Agent::step`] with each non-final reward and observation, then
/// [`Agent::end_episode`] with the last. Every call after the first stores one
/// transition and, once `dqn.learning_starts` environment steps (or stored
/// transitions, see [`crate::StartCount`]) are reached, runs a learning step on
/// every `dqn.learn_every`-th.
#[derive(Clone, Debug)]
pub struct Agent {
    config: Config,
    obs_len: usize,
    online: QNetwork,
    target: QNetwork,
    optimizer: RmsProp,
    replay: Replay,
    history: ActionHistory,
    eps_rng: ChaCha8Rng,
    action_rng: ChaCha8Rng,
    batch_rng: ChaCha8Rng,
    epsilon: f32,
    in_episode: bool,
    last_action: usize,
    /// Seen-map inputs ([`Config::seen_map_len`]; 0 without a seen map).
    map_len: usize,
    /// The codes of `s`: its view, then its seen map.
    cur_obs: Vec<u8>,
    cur_hist: Vec<f32>,
    /// The codes of `s'`, as `cur_obs`.
    next_obs: Vec<u8>,
    /// The memory stored for `s'` (the history's, or zeros for a terminal `s'`
    /// under [`HistoryStorage::Code`]).
    next_hist: Vec<f32>,
    input: Vec<f32>,
    steps: Steps,
    ws_act: Workspace,
    ws_online: Workspace,
    ws_target: Workspace,
    ws_next: Workspace,
    batch: Batch,
    grads: crate::kernels::Floats,
    /// [`QNetwork::weight_ranges`] of the online network (the L2 term's
    /// parameters), made once: the shape never changes.
    weight_ranges: Vec<std::ops::Range<usize>>,
    d_out: crate::kernels::Floats,
    targets: Vec<f32>,
    stats: LearnStats,
    /// The last transitions of the episode not yet in the replay (n-step returns).
    pending: NStep,
}

/// The up to `n` most recent transitions of an episode whose n-step return is
/// not complete yet, in a ring: views, histories, actions and rewards of `s_t`.
#[derive(Clone, Debug)]
struct NStep {
    n: usize,
    obs_len: usize,
    hist_len: usize,
    obs: Vec<u8>,
    hist: Vec<f32>,
    actions: Vec<u8>,
    rewards: Vec<f32>,
    /// Ring index of the oldest entry.
    head: usize,
    len: usize,
}

impl NStep {
    fn new(n: usize, obs_len: usize, hist_len: usize) -> NStep {
        NStep {
            n,
            obs_len,
            hist_len,
            obs: vec![0; n * obs_len],
            hist: vec![0.0; n * hist_len],
            actions: vec![0; n],
            rewards: vec![0.0; n],
            head: 0,
            len: 0,
        }
    }

    fn push(&mut self, obs: &[u8], hist: &[f32], action: u8, reward: f32) {
        assert!(self.len < self.n);
        let i = (self.head + self.len) % self.n;
        self.obs[i * self.obs_len..(i + 1) * self.obs_len].copy_from_slice(obs);
        self.hist[i * self.hist_len..(i + 1) * self.hist_len].copy_from_slice(hist);
        self.actions[i] = action;
        self.rewards[i] = reward;
        self.len += 1;
    }

    /// The discounted sum of the rewards from the oldest entry on, oldest first
    /// (`r_t + gamma r_(t+1) + ...`, summed from the newest back, a fixed order).
    fn oldest_return(&self, gamma: f32) -> f32 {
        let mut g = 0.0f32;
        for k in (0..self.len).rev() {
            g = self.rewards[(self.head + k) % self.n] + gamma * g;
        }
        g
    }

    /// Moves the oldest entry into the replay with return `ret` and next state
    /// (`next_obs`, `next_hist`) and the given end flags.
    fn emit(
        &mut self,
        replay: &mut Replay,
        ret: f32,
        next: (&[u8], &[f32]),
        terminated: bool,
        truncated: bool,
    ) {
        let i = self.head;
        replay.push(&Transition {
            obs: &self.obs[i * self.obs_len..(i + 1) * self.obs_len],
            hist: &self.hist[i * self.hist_len..(i + 1) * self.hist_len],
            action: self.actions[i],
            reward: ret,
            next_obs: next.0,
            next_hist: next.1,
            terminated,
            truncated,
        });
        self.head = (self.head + 1) % self.n;
        self.len -= 1;
    }
}

impl Agent {
    /// A fresh agent for `config` (validated here), its streams from `seed`.
    pub fn new(config: &Config, seed: u64) -> Result<Agent, Error> {
        config.validate()?;
        let sizes = config.layer_sizes();
        let online = QNetwork::with_front_end(
            &config.front_end(),
            &sizes,
            &mut rng::stream(seed, rng::INIT),
        );
        Agent::with_network(config, seed, online)
    }

    /// An agent starting from `network` (its sizes must match `config`), for
    /// example to continue from a checkpoint's weights (optimiser and replay start
    /// empty).
    pub fn with_network(config: &Config, seed: u64, network: QNetwork) -> Result<Agent, Error> {
        config.validate()?;
        let sizes = config.layer_sizes();
        if network.sizes() != sizes {
            return Err(Error::ShapeMismatch {
                expected: sizes,
                found: network.sizes().to_vec(),
            });
        }
        if *network.front_end() != config.front_end() {
            return Err(Error::FrontEndMismatch {
                expected: format!("{:?}", config.front_end()),
                found: format!("{:?}", network.front_end()),
            });
        }
        let obs_len = config.observation_len();
        let hist_len = config.memory_len();
        let map_len = config.seen_map_len();
        let b = config.dqn.batch_size;
        Ok(Agent {
            optimizer: RmsProp::new(&config.optimizer, network.params().len()),
            replay: Replay::with_seen_map(&config.replay, obs_len, hist_len, map_len),
            history: ActionHistory::for_config(config),
            eps_rng: rng::stream(seed, rng::EPSILON),
            action_rng: rng::stream(seed, rng::ACTION),
            batch_rng: rng::stream(seed, rng::MINIBATCH),
            epsilon: 1.0,
            in_episode: false,
            last_action: 0,
            map_len,
            cur_obs: vec![0; obs_len + map_len],
            cur_hist: vec![0.0; hist_len],
            next_obs: vec![0; obs_len + map_len],
            next_hist: vec![0.0; hist_len],
            input: vec![0.0; obs_len + hist_len + map_len],
            steps: Steps::default(),
            ws_act: Workspace::new(&sizes, 1),
            ws_online: Workspace::new(&sizes, b),
            ws_target: Workspace::new(&sizes, b),
            ws_next: Workspace::new(&sizes, b),
            batch: Batch::default(),
            grads: crate::kernels::Floats::zeros(network.params().len()),
            weight_ranges: network.weight_ranges(),
            d_out: crate::kernels::Floats::zeros(b * Action::COUNT),
            targets: vec![0.0; b],
            stats: LearnStats::default(),
            pending: NStep::new(config.dqn.n_step as usize, obs_len + map_len, hist_len),
            target: network.clone(),
            online: network,
            config: config.clone(),
            obs_len,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The online network.
    pub fn network(&self) -> &QNetwork {
        &self.online
    }

    /// The replay memory.
    pub fn replay(&self) -> &Replay {
        &self.replay
    }

    fn observe(&mut self, reward: f32, obs: &[f32], end: Option<EpisodeEnd>) -> Result<(), Error> {
        if !self.in_episode {
            return Err(Error::Protocol("step or end_episode outside an episode"));
        }
        encode(
            self.replay.codec_mut(),
            obs,
            self.obs_len,
            &mut self.next_obs,
        )?;
        self.history.see(obs);
        self.encode_seen_map(false);
        let end_ = end.unwrap_or(EpisodeEnd {
            terminated: false,
            truncated: false,
            reached_target: false,
        });
        let hl = self.next_hist.len();
        self.next_hist
            .copy_from_slice(&self.history.features()[..hl]);
        let code = self.config.history_storage == HistoryStorage::Code;
        let hf = self.config.history.features();
        if code {
            // the code stores the history after the action for s as well
            self.cur_hist[..hf].copy_from_slice(&self.next_hist[..hf]);
            if end_.terminated {
                // a terminal s' is stored as zeros, view and history (the
                // trace and the seen map are kept, as under `true`)
                self.next_obs[..self.obs_len].fill(0);
                self.next_hist[..hf].fill(0.0);
            }
        }
        if self.pending.n == 1 {
            self.replay.push(&Transition {
                obs: &self.cur_obs,
                hist: &self.cur_hist,
                action: self.last_action as u8,
                reward,
                next_obs: &self.next_obs,
                next_hist: &self.next_hist,
                terminated: end_.terminated,
                truncated: end_.truncated,
            });
        } else {
            let gamma = self.config.dqn.gamma;
            let p = &mut self.pending;
            p.push(
                &self.cur_obs,
                &self.cur_hist,
                self.last_action as u8,
                reward,
            );
            let next = (&self.next_obs[..], &self.next_hist[..]);
            if end.is_some() {
                // the episode ended: every pending transition's return stops here
                while p.len > 0 {
                    let g = p.oldest_return(gamma);
                    p.emit(&mut self.replay, g, next, end_.terminated, end_.truncated);
                }
            } else if p.len == p.n {
                let g = p.oldest_return(gamma);
                p.emit(&mut self.replay, g, next, false, false);
            }
        }
        if let Some(e) = end {
            if code
                && self.config.replay.kind == ReplayKind::Proportional
                && self.config.history.in_place()
            {
                // every transition of the episode points at the final history
                self.replay
                    .set_pending_history(&self.history.features()[..hf]);
            }
            self.replay.end_episode(e.reached_target);
        }
        self.steps.env += 1;
        let d = &self.config.dqn;
        if d.learning_due(self.steps.env, self.replay.len()) {
            self.learn()?;
        }
        Ok(())
    }

    /// Chooses an action for the current state (view `obs` + current history) and
    /// records it in the history.
    fn act(&mut self, obs: &[f32]) -> Result<Action, Error> {
        let explore = self.eps_rng.random::<f32>() < self.epsilon;
        let a = if explore {
            self.action_rng.random_range(0..Action::COUNT)
        } else {
            let (ol, hl) = (self.obs_len, self.cur_hist.len());
            self.input[..ol].copy_from_slice(obs);
            self.input[ol..ol + hl].copy_from_slice(&self.cur_hist);
            // the seen map: the history's own, current for this state
            self.input[ol + hl..].copy_from_slice(&self.history.features()[hl..]);
            let mut q = [0.0f32; Action::COUNT];
            self.online.q_values(&self.input, &mut self.ws_act, &mut q);
            self.check_q(&q)?;
            argmax(&q)
        };
        self.last_action = a;
        let action = Action::from_index(a);
        self.history.push(action);
        Ok(action)
    }

    /// Codes the seen map of the current state (the history's, after its last
    /// [`ActionHistory::see`]) into the map part of `cur_obs` (`current`) or
    /// `next_obs`. Its values are views' values (met by the codec already) and
    /// 0 or 1, so coding cannot fail.
    fn encode_seen_map(&mut self, current: bool) {
        if self.map_len == 0 {
            return;
        }
        let hl = self.cur_hist.len();
        let out = if current {
            &mut self.cur_obs
        } else {
            &mut self.next_obs
        };
        self.replay
            .codec_mut()
            .encode(&self.history.features()[hl..], &mut out[self.obs_len..])
            .expect("seen-map values are view values, 0 or 1");
    }

    /// Updates the |Q| statistic; errors on a non-finite or too large value.
    fn check_q(&mut self, q: &[f32]) -> Result<(), Error> {
        let m = self.steps.check(q, self.config.divergence_q, "q")?;
        self.stats.q(m);
        Ok(())
    }

    /// One learning step on a minibatch from the replay: TD targets from the target
    /// network, loss gradient, L2 gradient, RMSProp update, and the target copy
    /// every `dqn.target_update` steps. Returns the mean TD loss, or `None` when
    /// the replay is still empty. Public for benchmarks; [`Agent::step`] calls it
    /// on schedule.
    pub fn learn(&mut self) -> Result<Option<f32>, Error> {
        let d = &self.config.dqn;
        let double = d.double_dqn;
        // an n-step transition that bootstraps is exactly n steps long
        let gamma = if d.n_step == 1 {
            d.gamma
        } else {
            d.gamma.powi(d.n_step as i32)
        };
        // the rows drawn: batch_size, or fewer with replay.shrink_batches
        let b = self.replay.sample(
            d.batch_size,
            &mut self.batch_rng,
            &mut self.batch,
            d.truncation,
        );
        if b == 0 {
            return Ok(None);
        }
        let bound = self.config.divergence_q;
        let na = Action::COUNT;
        let batch = &self.batch;
        // targets y = r + gamma * V(s') where bootstrapping
        let q_next = self.target.forward(&batch.x_next, b, &mut self.ws_target);
        self.steps.check(q_next, bound, "target")?;
        let q_next_online = if double {
            Some(self.online.forward(&batch.x_next, b, &mut self.ws_next))
        } else {
            None
        };
        for s in 0..b {
            self.targets[s] = if batch.bootstrap[s] {
                let qs = &q_next[s * na..(s + 1) * na];
                let v = match q_next_online {
                    Some(qo) => qs[argmax(&qo[s * na..(s + 1) * na])],
                    None => qs.iter().copied().fold(f32::NEG_INFINITY, f32::max),
                };
                batch.rewards[s] + gamma * v
            } else {
                batch.rewards[s]
            };
        }
        // loss and its gradient with respect to the outputs
        let q = self.online.forward(&batch.x, b, &mut self.ws_online);
        let m = self.steps.check(q, bound, "q")?;
        let l = &self.config.loss;
        let d_out = &mut self.d_out[..b * na];
        d_out.fill(0.0);
        // the mean over the rows actually drawn
        let inv_b = 1.0 / b as f32;
        let mut loss = 0.0f32;
        let mut td_abs = 0.0f32;
        for s in 0..b {
            let a = batch.actions[s];
            let d = q[s * na + a] - self.targets[s];
            let (ls, g) = td_loss(l.kind, l.huber_delta, d);
            loss += ls;
            td_abs += d.abs();
            d_out[s * na + a] = g * inv_b;
        }
        let loss = loss * inv_b;
        self.stats.q(m);
        if !loss.is_finite() {
            return Err(self.steps.diverged(loss, "loss"));
        }
        self.online.backward(
            &self.batch.x,
            b,
            &self.d_out[..b * na],
            &mut self.ws_online,
            &mut self.grads,
        );
        // the L2 term's gradient is added in the update's pass (the same
        // bits as `add_l2_gradient` and then `step`)
        let ranges = &self.weight_ranges;
        let l = &self.config.loss;
        let scale = l2_scale(self.online.params(), ranges, l.l2, l.l2_form);
        let params = self.online.params_mut();
        self.optimizer
            .step_decayed(params, &self.grads, ranges, scale);
        if self
            .steps
            .count_learning_step(self.config.dqn.target_update)
        {
            self.target.copy_from(&self.online);
        }
        self.stats.learned(loss, td_abs * inv_b);
        Ok(Some(loss))
    }

    /// Kind of replay in use.
    pub fn replay_kind(&self) -> ReplayKind {
        self.config.replay.kind
    }
}

/// The report's agent as an actor: epsilon-greedy on its Q-values, storing every
/// transition and learning on schedule inside `step` and `end_episode`.
impl Policy for Agent {
    /// Resets the action history, returns the first action (exploring with the
    /// probability last set by [`Learner::set_epsilon`], 1 before any).
    fn begin_episode(&mut self, obs: &[f32]) -> Result<Action, Error> {
        self.history.reset();
        encode(
            self.replay.codec_mut(),
            obs,
            self.obs_len,
            &mut self.cur_obs,
        )?;
        self.history.see(obs);
        self.encode_seen_map(true);
        let hl = self.cur_hist.len();
        self.cur_hist
            .copy_from_slice(&self.history.features()[..hl]);
        self.in_episode = true;
        self.act(obs)
    }

    /// Stores the transition, maybe learns, returns the next action.
    fn step(&mut self, reward: f32, obs: &[f32]) -> Result<Action, Error> {
        self.observe(reward, obs, None)?;
        std::mem::swap(&mut self.cur_obs, &mut self.next_obs);
        let hl = self.cur_hist.len();
        self.cur_hist
            .copy_from_slice(&self.history.features()[..hl]);
        self.act(obs)
    }

    /// Stores the last transition, files the episode in the replay, maybe learns.
    fn end_episode(&mut self, reward: f32, obs: &[f32], end: EpisodeEnd) -> Result<(), Error> {
        self.observe(reward, obs, Some(end))?;
        self.in_episode = false;
        Ok(())
    }
}

impl Learner for Agent {
    learner_counts!();

    fn snapshot(&self) -> Network {
        Network::Mlp(self.online.clone())
    }
}

/// Adds the gradient of the L2 penalty over the weights of every layer (conv
/// kernels and MLP matrices, [`QNetwork::weight_ranges`]; biases excluded) to
/// `grads`: `2 * l2 * w` for `l2 * sum(w^2)`, `l2 * w / ||w||` for
/// `l2 * ||w||`, each added with one fused multiply-add.
pub fn add_l2_gradient(net: &QNetwork, grads: &mut [f32], l2: f32, form: L2Form) {
    // conv kernels, then the MLP's matrices
    add_l2_over(net.params(), &net.weight_ranges(), grads, l2, form);
}

/// The L2 gradient of both network kinds: `2 * l2 * w` (squared norm) or
/// `l2 * w / ||w||` (norm) for the weights in `ranges` of `params`; the norm is
/// summed in f64 over the ranges in order, as the networks' `weight_square_sum`.
pub(crate) fn add_l2_over(
    params: &[f32],
    ranges: &[std::ops::Range<usize>],
    grads: &mut [f32],
    l2: f32,
    form: L2Form,
) {
    let Some(scale) = l2_scale(params, ranges, l2, form) else {
        return;
    };
    crate::kernels::with_simd!(|simd| {
        for r in ranges {
            crate::kernels::axpy_in(simd, &mut grads[r.clone()], scale, &params[r.clone()]);
        }
    });
}

/// The factor `c` of the L2 gradient `c * w` ([`add_l2_over`]), or `None`
/// without L2.
pub(crate) fn l2_scale(
    params: &[f32],
    ranges: &[std::ops::Range<usize>],
    l2: f32,
    form: L2Form,
) -> Option<f32> {
    if l2 <= 0.0 {
        return None;
    }
    Some(match form {
        L2Form::SquaredNorm => 2.0 * l2,
        L2Form::Norm => {
            let square_sum: f64 = ranges
                .iter()
                .flat_map(|r| params[r.clone()].iter())
                .map(|&w| w as f64 * w as f64)
                .sum();
            let norm = square_sum.sqrt() as f32;
            if norm > 0.0 {
                l2 / norm
            } else {
                0.0
            }
        }
    })
}

/// Index of the largest value; the first on ties.
pub fn argmax(q: &[f32]) -> usize {
    let mut best = 0;
    for (i, &v) in q.iter().enumerate().skip(1) {
        if v > q[best] {
            best = i;
        }
    }
    best
}

/// Encodes a view as replay codes of `codec` (see [`ObsCodec`]), checking its
/// length.
pub(crate) fn encode(
    codec: &mut ObsCodec,
    obs: &[f32],
    want: usize,
    out: &mut [u8],
) -> Result<(), Error> {
    if obs.len() != want {
        return Err(Error::ObservationLength {
            want,
            got: obs.len(),
        });
    }
    codec.encode(obs, &mut out[..want])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::Policy;
    use crate::Truncation;

    /// The transitions an agent with `n_step` stores for one 5-step episode with
    /// rewards 0, 0, 0, 0, 1 ending at the target, as (return, bootstraps, index
    /// of the next state), sorted. State `t`'s view has one path pixel, at `t`.
    fn stored(n_step: u32) -> Vec<(f32, bool, usize)> {
        let mut c = Config {
            history: crate::History::None,
            ..Config::default()
        };
        c.replay.kind = ReplayKind::Uniform;
        c.dqn.n_step = n_step;
        c.dqn.gamma = 0.5;
        c.dqn.learning_starts = 1_000_000;
        let view = |t: usize| {
            let mut v = vec![0.0f32; 49];
            v[t] = 0.5;
            v
        };
        let mut agent = Agent::new(&c, 1).unwrap();
        agent.begin_episode(&view(0)).unwrap();
        for t in 1..5 {
            agent.step(0.0, &view(t)).unwrap();
        }
        let end = EpisodeEnd {
            terminated: true,
            truncated: false,
            reached_target: true,
        };
        agent.end_episode(1.0, &view(5), end).unwrap();
        assert_eq!(agent.replay().len(), 5);
        let mut batch = Batch::default();
        let mut r = rng::stream(1, 9);
        assert_eq!(
            agent
                .replay
                .sample(200, &mut r, &mut batch, crate::Truncation::Terminal),
            200
        );
        let mut seen: Vec<(f32, bool, usize)> = (0..200)
            .map(|i| {
                let next = &batch.x_next[i * 49..(i + 1) * 49];
                let t = next.iter().position(|&v| v == 0.5).unwrap();
                (batch.rewards[i], batch.bootstrap[i], t)
            })
            .collect();
        seen.sort_by(|a, b| a.partial_cmp(b).unwrap());
        seen.dedup();
        seen
    }

    /// The learning steps an agent has run after each call of two 6-step
    /// episodes (the first ends at the target) with `learning_starts` 8.
    fn learn_steps_per_call(kind: ReplayKind, count: crate::StartCount) -> Vec<u64> {
        let mut c = Config::default();
        c.replay.kind = kind;
        c.replay.shrink_batches = true;
        c.dqn.learning_starts = 8;
        c.dqn.learning_starts_count = count;
        let view = |t: usize| {
            let mut v = vec![0.0f32; 49];
            v[t] = 0.5;
            v
        };
        let mut agent = Agent::new(&c, 5).unwrap();
        let mut seen = Vec::new();
        for reached in [true, false] {
            agent.begin_episode(&view(0)).unwrap();
            for t in 1..6 {
                agent.step(0.0, &view(t)).unwrap();
                seen.push(agent.learn_steps());
            }
            let end = EpisodeEnd {
                terminated: reached,
                truncated: !reached,
                reached_target: reached,
            };
            agent
                .end_episode(reached as u8 as f32, &view(6), end)
                .unwrap();
            seen.push(agent.learn_steps());
        }
        seen
    }

    #[test]
    fn learning_starts_counts_env_steps_or_filed_transitions() {
        use crate::StartCount::{EnvSteps, Stored};
        // counting environment steps: the 8th step learns (6 transitions are
        // filed by then), then every step
        let by_steps = vec![0, 0, 0, 0, 0, 0, 0, 1, 2, 3, 4, 5];
        assert_eq!(
            learn_steps_per_call(ReplayKind::Proportional, EnvSteps),
            by_steps
        );
        // the code's rule with proportional replay: 6 transitions are filed when
        // the first episode ends, 12 when the second does, so only the last
        // call learns
        assert_eq!(
            learn_steps_per_call(ReplayKind::Proportional, Stored),
            vec![0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1]
        );
        assert_eq!(learn_steps_per_call(ReplayKind::Uniform, Stored), by_steps);
    }

    /// One 4-step episode (epsilon 1, so the agent's own random actions),
    /// ended at the target (`terminated`) or by the step limit; returns the
    /// histories after 0..=4 actions (by [`ActionHistory`] itself) and, per
    /// stored transition t (found by its view: state t has a path pixel at t),
    /// the stored (view of s', history of s, history of s').
    #[allow(clippy::type_complexity)]
    fn stored_histories(
        history: crate::History,
        kind: ReplayKind,
        storage: HistoryStorage,
        terminated: bool,
    ) -> (Vec<Vec<f32>>, Vec<(Vec<f32>, Vec<f32>, Vec<f32>)>) {
        let mut c = Config {
            history,
            history_storage: storage,
            ..Config::default()
        };
        c.replay.kind = kind;
        c.dqn.learning_starts = 1_000_000;
        let view = |t: usize| {
            let mut v = vec![0.0f32; 49];
            v[t] = 0.5;
            v
        };
        let mut agent = Agent::new(&c, 3).unwrap();
        let mut actions = vec![agent.begin_episode(&view(0)).unwrap()];
        for t in 1..4 {
            actions.push(agent.step(0.0, &view(t)).unwrap());
        }
        let end = EpisodeEnd {
            terminated,
            truncated: !terminated,
            reached_target: terminated,
        };
        agent
            .end_episode(terminated as u8 as f32, &view(4), end)
            .unwrap();
        let mut h = ActionHistory::new(history);
        let mut hs = vec![h.features().to_vec()];
        for &a in &actions {
            h.push(a);
            hs.push(h.features().to_vec());
        }
        let n = 49 + history.features();
        let mut batch = Batch::default();
        let mut seen = vec![None; 4];
        let mut r = rng::stream(1, 9);
        assert_eq!(
            agent
                .replay
                .sample(400, &mut r, &mut batch, Truncation::Terminal),
            400
        );
        for i in 0..400 {
            let x = &batch.x[i * n..(i + 1) * n];
            let xn = &batch.x_next[i * n..(i + 1) * n];
            let t = x[..49].iter().position(|&v| v == 0.5).unwrap();
            assert_eq!(batch.actions[i], actions[t].index());
            let rec = (xn[..49].to_vec(), x[49..].to_vec(), xn[49..].to_vec());
            match &seen[t] {
                None => seen[t] = Some(rec),
                Some(old) => assert_eq!(old, &rec),
            }
        }
        (hs, seen.into_iter().map(|r| r.unwrap()).collect())
    }

    #[test]
    fn stored_histories_follow_the_storage_rule() {
        use crate::History::{Average, Last};
        use crate::HistoryStorage::{Code, True};
        use ReplayKind::{Proportional, Uniform};
        let zeros = vec![0.0f32; 16];
        for history in [Average(4), Last(4)] {
            for kind in [Uniform, Proportional] {
                for terminated in [true, false] {
                    let case = format!("{history} {kind:?} terminated {terminated}");
                    // true: s before the action, s' after it; the views as given
                    let (h, st) = stored_histories(history, kind, True, terminated);
                    for (t, (next_view, hs, hn)) in st.iter().enumerate() {
                        assert_eq!(hs, &h[t], "{case} t {t}");
                        assert_eq!(hn, &h[t + 1], "{case} t {t}");
                        assert_eq!(next_view[t + 1], 0.5, "{case} t {t}");
                    }
                    assert_ne!(h[1], h[4], "{case}: the test needs changing histories");
                    // code
                    let (h, st) = stored_histories(history, kind, Code, terminated);
                    for (t, (next_view, hs, hn)) in st.iter().enumerate() {
                        // proportional + an in-place history: the final history;
                        // otherwise the history after the action, for s and s'
                        let want = if kind == Proportional && history.in_place() {
                            &h[4]
                        } else {
                            &h[t + 1]
                        };
                        assert_eq!(hs, want, "{case} t {t}");
                        if t == 3 && terminated {
                            // a terminal s': zeros, view and history
                            assert_eq!(hn, &zeros, "{case}");
                            assert!(next_view.iter().all(|&v| v == 0.0), "{case}");
                        } else {
                            assert_eq!(hn, want, "{case} t {t}");
                            assert_eq!(next_view[t + 1], 0.5, "{case} t {t}");
                        }
                    }
                }
            }
        }
    }

    /// The view of state `t`: one path pixel (0.5) at `t`, so that the view
    /// tells the state, a target pixel (1) at `t + 1` and the code's path level
    /// (150/255) at `2 t`, so that the map holds more than the default codes.
    fn seen_map_view(t: usize) -> Vec<f32> {
        let mut v = vec![0.0f32; 49];
        v[(2 * t) % 49] = 150.0 / 255.0;
        v[(t + 1) % 49] = 1.0;
        v[t] = 0.5;
        v
    }

    #[test]
    fn stored_seen_maps_decode_to_the_maps_the_agent_acted_on() {
        for kind in [ReplayKind::Uniform, ReplayKind::Proportional] {
            let mut c = crate::preset("seen-map").unwrap();
            c.replay.kind = kind;
            // full batches from the one section filled
            c.replay.shrink_batches = false;
            c.dqn.learning_starts = 1_000_000;
            let steps = 30;
            let mut agent = Agent::new(&c, 4).unwrap();
            assert_eq!(agent.network().sizes(), &[49 + 16 + 675, 64, 4]);
            assert_eq!(agent.network().input_len(), c.input_len());
            let mut actions = vec![agent.begin_episode(&seen_map_view(0)).unwrap()];
            for t in 1..steps {
                actions.push(agent.step(0.0, &seen_map_view(t)).unwrap());
            }
            let end = EpisodeEnd {
                terminated: false,
                truncated: true,
                reached_target: false,
            };
            agent.end_episode(0.0, &seen_map_view(steps), end).unwrap();
            assert_eq!(agent.replay().len(), steps);
            // 2 x (49 + 675) codes, 2 x 16 + 1 floats and a byte per
            // transition, 1581 bytes, in 25 cache lines of 64
            assert_eq!(agent.replay().stored_bytes(), steps * 1600);
            // the same views and actions through a memory of its own
            let mut h = ActionHistory::for_config(&c);
            h.see(&seen_map_view(0));
            let mut features = vec![h.features().to_vec()];
            for (t, &a) in actions.iter().enumerate() {
                h.push(a);
                h.see(&seen_map_view(t + 1));
                features.push(h.features().to_vec());
            }
            let bits = |x: &[f32]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_ne!(features[1][16..], features[steps][16..]);
            let n = c.input_len();
            let mut batch = Batch::default();
            let mut r = rng::stream(1, 9);
            let mut drawn = std::collections::BTreeSet::new();
            for _ in 0..20 {
                assert_eq!(
                    agent
                        .replay
                        .sample(32, &mut r, &mut batch, Truncation::Bootstrap),
                    32
                );
                for i in 0..32 {
                    let x = &batch.x[i * n..(i + 1) * n];
                    let xn = &batch.x_next[i * n..(i + 1) * n];
                    let t = x[..49].iter().position(|&v| v == 0.5).unwrap();
                    assert_eq!(bits(&x[..49]), bits(&seen_map_view(t)), "{kind:?} t {t}");
                    // the seen map after the history, s and s', bit for bit
                    assert_eq!(bits(&x[65..]), bits(&features[t][16..]), "{kind:?} t {t}");
                    assert_eq!(
                        bits(&xn[65..]),
                        bits(&features[t + 1][16..]),
                        "{kind:?} t {t}"
                    );
                    drawn.insert(t);
                }
            }
            assert!(drawn.len() > steps / 2, "{kind:?}: {drawn:?}");
        }
    }

    #[test]
    fn n_step_transitions_carry_discounted_returns_and_bootstrap_n_steps_ahead() {
        // one step: each transition its own reward, the last one terminal
        assert_eq!(
            stored(1),
            [
                (0.0, true, 1),
                (0.0, true, 2),
                (0.0, true, 3),
                (0.0, true, 4),
                (1.0, false, 5)
            ]
        );
        // three steps, gamma 0.5: s0 and s1 bootstrap from s3 and s4; s2, s3 and
        // s4 reach the end within 3 steps: 0.25, 0.5 and 1, no bootstrap
        assert_eq!(
            stored(3),
            [
                (0.0, true, 3),
                (0.0, true, 4),
                (0.25, false, 5),
                (0.5, false, 5),
                (1.0, false, 5)
            ]
        );
        // more steps than the episode: every return runs to the end
        assert_eq!(
            stored(8),
            [
                (0.0625, false, 5),
                (0.125, false, 5),
                (0.25, false, 5),
                (0.5, false, 5),
                (1.0, false, 5)
            ]
        );
    }

    #[test]
    fn td_loss_derivatives_match_finite_differences() {
        for kind in [LossKind::Mse, LossKind::Huber] {
            for d in [-3.0f32, -1.2, -0.4, 0.0, 0.3, 0.9, 2.5] {
                let h = 1e-3;
                let (_, g) = td_loss(kind, 1.0, d);
                let num = (td_loss(kind, 1.0, d + h).0 - td_loss(kind, 1.0, d - h).0) / (2.0 * h);
                assert!((num - g).abs() < 1e-2, "{kind:?} at {d}: {num} vs {g}");
            }
        }
        assert_eq!(td_loss(LossKind::Huber, 1.0, 5.0), (4.5, 1.0));
        assert_eq!(td_loss(LossKind::Mse, 1.0, 3.0), (9.0, 6.0));
    }

    #[test]
    fn l2_and_td_gradient_of_a_learning_step_match_finite_differences() {
        // total loss of one step as a function of the parameters, in f64, against
        // the gradient the agent applies (recovered from a plain SGD-like check:
        // we compute the same gradient through the public pieces)
        let mut cfg = Config {
            history: crate::History::None,
            ..Config::default()
        };
        cfg.env.view = 3;
        cfg.network.hidden = vec![5];
        cfg.loss.l2 = 0.01;
        let net = QNetwork::new(&cfg.layer_sizes(), &mut rng::stream(1, 2));
        let x: Vec<f32> = (0..2 * 9).map(|i| ((i * 7) % 5) as f32 * 0.25).collect();
        let (actions, y) = ([1usize, 3], [0.7f32, -0.2]);
        let loss_at = |n: &QNetwork| -> f64 {
            let mut ws = Workspace::new(n.sizes(), 2);
            let q = n.forward(&x, 2, &mut ws);
            let mut s = 0.0f64;
            for b in 0..2 {
                let d = (q[b * 4 + actions[b]] - y[b]) as f64;
                s += d * d / 2.0;
            }
            s + 0.01 * n.weight_square_sum()
        };
        let mut ws = Workspace::new(net.sizes(), 2);
        let q = net.forward(&x, 2, &mut ws).to_vec();
        let mut d_out = vec![0.0; 8];
        for b in 0..2 {
            d_out[b * 4 + actions[b]] =
                td_loss(LossKind::Mse, 1.0, q[b * 4 + actions[b]] - y[b]).1 / 2.0;
        }
        let mut g = vec![0.0; net.params().len()];
        net.backward(&x, 2, &d_out, &mut ws, &mut g);
        for l in 0..net.layers() {
            let off = net.layer_offset(l);
            let n = net.sizes()[l] * net.sizes()[l + 1];
            for (gk, &w) in g[off..off + n].iter_mut().zip(&net.params()[off..off + n]) {
                *gk += 2.0 * 0.01 * w;
            }
        }
        for (k, &gk) in g.iter().enumerate() {
            let h = 1e-3f32;
            let mut up = net.clone();
            up.params_mut()[k] += h;
            let mut down = net.clone();
            down.params_mut()[k] -= h;
            let num = (loss_at(&up) - loss_at(&down)) / (2.0 * h as f64);
            assert!(
                (num - gk as f64).abs() < 2e-3 * (1.0 + num.abs()),
                "param {k}: {num} vs {}",
                gk
            );
        }
    }

    #[test]
    fn both_l2_forms_match_finite_differences_of_their_penalty() {
        let plain = QNetwork::new(&[6, 5, 4], &mut rng::stream(3, 2));
        let front = crate::FrontEnd::new(
            4,
            &[
                crate::ConvLayer {
                    filters: 2,
                    kernel: 2,
                },
                crate::ConvLayer {
                    filters: 3,
                    kernel: 2,
                },
            ],
        )
        .unwrap();
        let mut conv = QNetwork::with_front_end(&front, &[12 + 2, 5, 4], &mut rng::stream(3, 2));
        // non-zero biases: the penalty must leave them alone
        for v in conv.params_mut().iter_mut() {
            if *v == 0.0 {
                *v = 0.3;
            }
        }
        for net in [plain, conv] {
            both_l2_forms_on(&net);
        }
    }

    fn both_l2_forms_on(net: &QNetwork) {
        let weights: Vec<usize> = net.weight_ranges().into_iter().flatten().collect();
        for form in [L2Form::SquaredNorm, L2Form::Norm] {
            let mut g = vec![0.0f32; net.params().len()];
            add_l2_gradient(net, &mut g, 0.01, form);
            for (k, &gk) in g.iter().enumerate() {
                assert_eq!(gk != 0.0, weights.contains(&k), "{form:?} param {k}");
            }
        }
        for form in [L2Form::SquaredNorm, L2Form::Norm] {
            let penalty = |n: &QNetwork| -> f64 {
                let s = n.weight_square_sum();
                0.01 * if form == L2Form::Norm { s.sqrt() } else { s }
            };
            let mut g = vec![0.0f32; net.params().len()];
            add_l2_gradient(net, &mut g, 0.01, form);
            for (k, &gk) in g.iter().enumerate() {
                let h = 1e-3f32;
                let mut up = net.clone();
                up.params_mut()[k] += h;
                let mut down = net.clone();
                down.params_mut()[k] -= h;
                let num = (penalty(&up) - penalty(&down)) / (2.0 * h as f64);
                assert!(
                    (num - gk as f64).abs() < 1e-4,
                    "{form:?} param {k}: {num} vs {gk}"
                );
            }
        }
    }

    #[test]
    fn observations_must_fit_the_view_and_be_codable() {
        let mut c = ObsCodec::default();
        let mut out = [0u8; 3];
        encode(&mut c, &[0.0, 0.5, 1.0], 3, &mut out).unwrap();
        assert_eq!(out, [0, 1, 2]);
        assert!(matches!(
            encode(&mut c, &[0.0; 2], 3, &mut out),
            Err(Error::ObservationLength { .. })
        ));
        // any other value gets the next code, and decodes bit for bit
        let p = 150.0f32 / 255.0;
        encode(&mut c, &[0.0, p, 1.0], 3, &mut out).unwrap();
        assert_eq!(out, [0, 3, 2]);
        assert_eq!(c.table()[3].to_bits(), p.to_bits());
        assert!(matches!(
            encode(&mut c, &[0.0, f32::NAN, 1.0], 3, &mut out),
            Err(Error::ObservationValue(_))
        ));
    }

    #[test]
    fn argmax_takes_the_first_of_ties() {
        assert_eq!(argmax(&[1.0, 3.0, 3.0, 0.0]), 1);
        assert_eq!(argmax(&[0.0; 4]), 0);
    }
}
