//! [`DrqnAgent`]: the recurrent learner (after Hausknecht & Stone's DRQN), used
//! in place of [`crate::Agent`] when [`crate::NetworkConfig::recurrent`] is set.
//!
//! It follows the same protocol as the MLP agent (it sees observations, rewards
//! and its own actions only) and the same config: epsilon-greedy acting, TD
//! targets from a target network refreshed every `dqn.target_update` learning
//! steps, `loss.kind`, the L2 penalty on the weights, RMSProp, a learning step
//! every `dqn.learn_every` environment steps from `dqn.learning_starts` on
//! (environment steps or stored transitions, [`crate::StartCount`]), and
//! divergence detection. What differs:
//!
//! * Acting: a [`GruNetwork`] step per environment step, the hidden state carried
//!   through the episode and zero at its start. The network runs on every step,
//!   exploring or not, so that its state follows the whole episode (and its
//!   Q-values enter the divergence check and the |Q| statistic on every step).
//! * Replay ([`EpisodeReplay`]): whole episodes, stored when they end (views as
//!   `u8` codes of an [`crate::ObsCodec`] as in [`crate::Replay`], history features, actions, rewards, the
//!   last transition's terminal / truncation flags). `replay.capacity` counts
//!   transitions; the oldest episodes are dropped to stay within it (always
//!   keeping the newest). Proportional replay keeps II-C's two sections of
//!   `capacity / 2` transitions (episodes that reached the target, the rest) and
//!   takes `round(portion * batch_size)` windows from the rewarding one.
//! * Learning: `dqn.batch_size` windows of `burn_in + train_len` steps. Each
//!   window's training part starts at a stored transition drawn uniformly from
//!   its section (stream [`crate::rng::MINIBATCH`]); the burn-in covers the steps
//!   before it (none before the episode's start, where the state is zero, as when
//!   acting) and steps past the episode's end are padding, masked out of the loss.
//!   The online network runs the window from a zero state; gradients flow through
//!   the training part only (the burn-in's final state is a constant). The target
//!   network runs the same window one step further, giving
//!   `y = r + gamma * max_a Q_target(s', a)` (Double DQN: the online network picks
//!   `a`), `y = r` on terminal steps and, with `truncation: terminal`, on truncated
//!   ones. The loss is the mean over the window steps that hold a transition.

use crate::config::{Config, L2Form, ReplayKind, Truncation};
use crate::dqn::{argmax, encode, td_loss};
use crate::gru::{GruNetwork, GruWorkspace};
use crate::history::ActionHistory;
use crate::network::Network;
use crate::optim::RmsProp;
use crate::policy::{learner_counts, EpisodeEnd, LearnStats, Learner, Policy, Steps};
use crate::rng;
use crate::Error;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;
use worldgen::task::Action;

const NA: usize = Action::COUNT;

/// One stored episode of `len` transitions: `len + 1` observations and history
/// states (the last after the final step), `len` actions and rewards.
#[derive(Clone, Debug, Default)]
struct Episode {
    /// Index of its first transition in its section's count of all transitions
    /// ever stored.
    first: u64,
    len: usize,
    obs: Vec<u8>,
    hist: Vec<f32>,
    actions: Vec<u8>,
    rewards: Vec<f32>,
    terminated: bool,
    truncated: bool,
}

/// Episodes in arrival order, at most `cap` transitions (but at least the newest
/// episode).
#[derive(Clone, Debug)]
struct Section {
    episodes: VecDeque<Episode>,
    total: usize,
    next_first: u64,
    cap: usize,
}

impl Section {
    fn new(cap: usize) -> Section {
        Section {
            episodes: VecDeque::new(),
            total: 0,
            next_first: 0,
            cap,
        }
    }

    fn push(&mut self, mut ep: Episode) {
        ep.first = self.next_first;
        self.next_first += ep.len as u64;
        self.total += ep.len;
        self.episodes.push_back(ep);
        while self.total > self.cap && self.episodes.len() > 1 {
            let old = self.episodes.pop_front().expect("not empty");
            self.total -= old.len;
        }
    }

    /// A transition drawn uniformly: its episode and step.
    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> (&Episode, usize) {
        let u = rng.random_range(0..self.total) as u64;
        let global = self.episodes[0].first + u;
        let i = self
            .episodes
            .partition_point(|e| e.first + e.len as u64 <= global);
        let e = &self.episodes[i];
        (e, (global - e.first) as usize)
    }
}

/// Episodic replay of the recurrent learner (see the module doc).
#[derive(Clone, Debug)]
pub struct EpisodeReplay {
    kind: ReplayKind,
    portion: f32,
    obs_len: usize,
    hist_len: usize,
    /// The uniform section, or the proportional non-rewarding one.
    other: Section,
    rewarding: Section,
    pending: Episode,
    /// The values behind the view codes.
    codec: crate::ObsCodec,
}

impl EpisodeReplay {
    fn new(config: &crate::ReplayConfig, obs_len: usize, hist_len: usize) -> EpisodeReplay {
        let (other, rewarding) = match config.kind {
            ReplayKind::Uniform => (config.capacity, 1),
            ReplayKind::Proportional => (config.capacity / 2, config.capacity / 2),
        };
        EpisodeReplay {
            kind: config.kind,
            portion: config.portion,
            obs_len,
            hist_len,
            other: Section::new(other.max(1)),
            rewarding: Section::new(rewarding.max(1)),
            pending: Episode::default(),
            codec: crate::ObsCodec::default(),
        }
    }

    fn begin(&mut self, obs: &[u8], hist: &[f32]) {
        let p = &mut self.pending;
        p.len = 0;
        p.obs.clear();
        p.hist.clear();
        p.actions.clear();
        p.rewards.clear();
        p.obs.extend_from_slice(obs);
        p.hist.extend_from_slice(hist);
    }

    fn push(&mut self, action: u8, reward: f32, next_obs: &[u8], next_hist: &[f32]) {
        let p = &mut self.pending;
        p.len += 1;
        p.actions.push(action);
        p.rewards.push(reward);
        p.obs.extend_from_slice(next_obs);
        p.hist.extend_from_slice(next_hist);
    }

    fn end(&mut self, end: EpisodeEnd) {
        let mut ep = std::mem::take(&mut self.pending);
        ep.terminated = end.terminated;
        ep.truncated = end.truncated;
        if self.kind == ReplayKind::Proportional && end.reached_target {
            self.rewarding.push(ep);
        } else {
            self.other.push(ep);
        }
    }

    /// Stored transitions: `(rewarding, other)`; for uniform replay everything
    /// counts as `other`.
    pub fn lens(&self) -> (usize, usize) {
        (self.rewarding.total, self.other.total)
    }

    /// Stored episodes: `(rewarding, other)`.
    pub fn episodes(&self) -> (usize, usize) {
        (self.rewarding.episodes.len(), self.other.episodes.len())
    }
}

/// A minibatch of windows, time-major (`(window + 1) x batch` rows): the inputs,
/// where the state resets (an episode's first step), and per training step the
/// action, reward, whether a transition is there and whether it bootstraps.
#[derive(Clone, Debug, Default)]
struct SeqBatch {
    x: Vec<f32>,
    reset: Vec<bool>,
    actions: Vec<usize>,
    rewards: Vec<f32>,
    valid: Vec<bool>,
    bootstrap: Vec<bool>,
}

/// The DRQN learner: online and target [`GruNetwork`], RMSProp, episodic replay,
/// action history and epsilon-greedy acting with a carried hidden state. Same
/// protocol as [`crate::Agent`]: [`DrqnAgent::begin_episode`], then
/// [`DrqnAgent::step`] per non-final step, then [`DrqnAgent::end_episode`].
#[derive(Clone, Debug)]
pub struct DrqnAgent {
    config: Config,
    obs_len: usize,
    burn_in: usize,
    train_len: usize,
    online: GruNetwork,
    target: GruNetwork,
    optimizer: RmsProp,
    replay: EpisodeReplay,
    history: ActionHistory,
    eps_rng: ChaCha8Rng,
    action_rng: ChaCha8Rng,
    batch_rng: ChaCha8Rng,
    epsilon: f32,
    in_episode: bool,
    last_action: usize,
    state: Vec<f32>,
    levels: Vec<u8>,
    input: Vec<f32>,
    steps: Steps,
    ws_act: GruWorkspace,
    ws_online: GruWorkspace,
    ws_target: GruWorkspace,
    batch: SeqBatch,
    grads: crate::kernels::Floats,
    d_q: Vec<f32>,
    targets: Vec<f32>,
    stats: LearnStats,
}

impl DrqnAgent {
    /// A fresh learner for `config` (validated here; `network.recurrent` must be
    /// set), its streams from `seed`.
    pub fn new(config: &Config, seed: u64) -> Result<DrqnAgent, Error> {
        config.validate()?;
        let r = recurrent(config)?;
        let online = GruNetwork::new(
            config.input_len(),
            r.units,
            &mut rng::stream(seed, rng::INIT),
        );
        DrqnAgent::with_network(config, seed, online)
    }

    /// A learner starting from `network` (its sizes must match `config`).
    pub fn with_network(
        config: &Config,
        seed: u64,
        network: GruNetwork,
    ) -> Result<DrqnAgent, Error> {
        config.validate()?;
        let r = recurrent(config)?.clone();
        let sizes = config.network_sizes();
        if network.sizes() != sizes {
            return Err(Error::ShapeMismatch {
                expected: sizes,
                found: network.sizes().to_vec(),
            });
        }
        let obs_len = config.observation_len();
        let hist_len = config.memory_len();
        Ok(DrqnAgent {
            optimizer: RmsProp::new(&config.optimizer, network.params().len()),
            replay: EpisodeReplay::new(&config.replay, obs_len, hist_len),
            history: ActionHistory::for_config(config),
            eps_rng: rng::stream(seed, rng::EPSILON),
            action_rng: rng::stream(seed, rng::ACTION),
            batch_rng: rng::stream(seed, rng::MINIBATCH),
            epsilon: 1.0,
            in_episode: false,
            last_action: 0,
            state: vec![0.0; r.units],
            levels: vec![0; obs_len],
            input: vec![0.0; obs_len + hist_len],
            steps: Steps::default(),
            ws_act: GruWorkspace::new(),
            ws_online: GruWorkspace::new(),
            ws_target: GruWorkspace::new(),
            batch: SeqBatch::default(),
            grads: crate::kernels::Floats::zeros(network.params().len()),
            d_q: Vec::new(),
            targets: Vec::new(),
            stats: LearnStats::default(),
            target: network.clone(),
            online: network,
            config: config.clone(),
            obs_len,
            burn_in: r.burn_in,
            train_len: r.train_len,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The online network.
    pub fn network(&self) -> &GruNetwork {
        &self.online
    }

    /// The episodic replay.
    pub fn replay(&self) -> &EpisodeReplay {
        &self.replay
    }

    fn observe(&mut self, reward: f32, obs: &[f32], end: Option<EpisodeEnd>) -> Result<(), Error> {
        if !self.in_episode {
            return Err(Error::Protocol("step or end_episode outside an episode"));
        }
        encode(&mut self.replay.codec, obs, self.obs_len, &mut self.levels)?;
        self.replay.push(
            self.last_action as u8,
            reward,
            &self.levels,
            self.history.features(),
        );
        if let Some(e) = end {
            self.replay.end(e);
        }
        self.steps.env += 1;
        let d = &self.config.dqn;
        let (rewarding, other) = self.replay.lens();
        if d.learning_due(self.steps.env, rewarding + other) {
            self.learn()?;
        }
        Ok(())
    }

    /// Steps the network on the current state (view `obs` + history), chooses an
    /// action and records it in the history.
    fn act(&mut self, obs: &[f32]) -> Result<Action, Error> {
        self.input[..self.obs_len].copy_from_slice(obs);
        self.input[self.obs_len..].copy_from_slice(self.history.features());
        let mut q = [0.0f32; NA];
        self.online
            .step(&self.input, &mut self.state, &mut q, &mut self.ws_act);
        self.check_q(&q)?;
        let explore = self.eps_rng.random::<f32>() < self.epsilon;
        let a = if explore {
            self.action_rng.random_range(0..NA)
        } else {
            argmax(&q)
        };
        self.last_action = a;
        let action = Action::from_index(a);
        self.history.push(action);
        Ok(action)
    }

    /// Updates the |Q| statistic; errors on a non-finite or too large value.
    fn check_q(&mut self, q: &[f32]) -> Result<(), Error> {
        let m = self.steps.check(q, self.config.divergence_q, "q")?;
        self.stats.q(m);
        Ok(())
    }

    /// Fills `self.batch` with `batch_size` windows; false when the replay is empty.
    fn sample(&mut self) -> bool {
        let (nr, no) = self.replay.lens();
        if nr + no == 0 {
            return false;
        }
        let b = self.config.dqn.batch_size;
        let (burn, len) = (self.burn_in, self.burn_in + self.train_len);
        let (ol, hl) = (self.replay.obs_len, self.replay.hist_len);
        let n = ol + hl;
        let rows = (len + 1) * b;
        let sb = &mut self.batch;
        sb.x.clear();
        sb.x.resize(rows * n, 0.0);
        sb.reset.clear();
        sb.reset.resize(rows, false);
        let cells = self.train_len * b;
        sb.actions.clear();
        sb.actions.resize(cells, 0);
        sb.rewards.clear();
        sb.rewards.resize(cells, 0.0);
        sb.valid.clear();
        sb.valid.resize(cells, false);
        sb.bootstrap.clear();
        sb.bootstrap.resize(cells, false);
        let from_rewarding = if nr == 0 {
            0
        } else if no == 0 {
            b
        } else {
            ((self.replay.portion * b as f32).round() as usize).min(b)
        };
        let truncation = self.config.dqn.truncation;
        for s in 0..b {
            let section = if s < from_rewarding {
                &self.replay.rewarding
            } else {
                &self.replay.other
            };
            let (ep, t0) = section.draw(&mut self.batch_rng);
            // window position p holds episode step t0 + p - burn
            for p in 0..=len {
                let Some(k) = (t0 + p).checked_sub(burn) else {
                    continue;
                };
                if k > ep.len {
                    break;
                }
                let row = p * b + s;
                sb.reset[row] = k == 0;
                let x = &mut sb.x[row * n..(row + 1) * n];
                let table = self.replay.codec.table();
                for (v, &l) in x[..ol].iter_mut().zip(&ep.obs[k * ol..(k + 1) * ol]) {
                    *v = table[l as usize];
                }
                x[ol..].copy_from_slice(&ep.hist[k * hl..(k + 1) * hl]);
                if p >= burn && p < len && k < ep.len {
                    let c = (p - burn) * b + s;
                    sb.valid[c] = true;
                    sb.actions[c] = ep.actions[k] as usize;
                    sb.rewards[c] = ep.rewards[k];
                    let last = k + 1 == ep.len;
                    let stop = last
                        && (ep.terminated || (ep.truncated && truncation == Truncation::Terminal));
                    sb.bootstrap[c] = !stop;
                }
            }
        }
        true
    }

    /// One learning step on a minibatch of windows (see the module doc). Returns
    /// the mean TD loss over the window steps holding a transition, or `None`
    /// when the replay is still empty. Public for benchmarks; the protocol calls
    /// it on schedule.
    pub fn learn(&mut self) -> Result<Option<f32>, Error> {
        if !self.sample() {
            return Ok(None);
        }
        let d = &self.config.dqn;
        let (b, gamma, double) = (d.batch_size, d.gamma, d.double_dqn);
        let (burn, len) = (self.burn_in, self.burn_in + self.train_len);
        let bound = self.config.divergence_q;
        let n = self.config.input_len();
        let sb = &self.batch;
        // the target network over the whole window and one step further
        let q_next =
            self.target
                .forward_seq(&sb.x, len + 1, b, None, &sb.reset, &mut self.ws_target);
        self.steps.check(q_next, bound, "target")?;
        // the online network (one step further for Double DQN's choice of a')
        let steps = if double { len + 1 } else { len };
        let q = self.online.forward_seq(
            &sb.x[..steps * b * n],
            steps,
            b,
            None,
            &sb.reset[..steps * b],
            &mut self.ws_online,
        );
        let m = self.steps.check(q, bound, "q")?;
        let cells = self.train_len * b;
        self.targets.clear();
        self.targets.resize(cells, 0.0);
        let mut count = 0usize;
        for c in 0..cells {
            if !sb.valid[c] {
                continue;
            }
            count += 1;
            let next = (c + (burn + 1) * b) * NA;
            self.targets[c] = if sb.bootstrap[c] {
                let qs = &q_next[next..next + NA];
                let v = if double {
                    qs[argmax(&q[next..next + NA])]
                } else {
                    qs.iter().copied().fold(f32::NEG_INFINITY, f32::max)
                };
                sb.rewards[c] + gamma * v
            } else {
                sb.rewards[c]
            };
        }
        let l = &self.config.loss;
        self.d_q.clear();
        self.d_q.resize(len * b * NA, 0.0);
        let inv = 1.0 / count as f32;
        let mut loss = 0.0f32;
        let mut td_abs = 0.0f32;
        for c in 0..cells {
            if !sb.valid[c] {
                continue;
            }
            let at = (c + burn * b) * NA + sb.actions[c];
            let d = q[at] - self.targets[c];
            let (ls, g) = td_loss(l.kind, l.huber_delta, d);
            loss += ls;
            td_abs += d.abs();
            self.d_q[at] = g * inv;
        }
        let loss = loss * inv;
        self.stats.q(m);
        if !loss.is_finite() {
            return Err(self.steps.diverged(loss, "loss"));
        }
        self.online.backward_seq(
            &sb.x[..len * b * n],
            len,
            b,
            &sb.reset[..len * b],
            burn,
            &self.d_q,
            &mut self.ws_online,
            &mut self.grads,
        );
        // the L2 term's gradient is added in the update's pass (the same
        // bits as `add_l2_gradient_gru` and then `step`)
        let ranges = self.online.weight_ranges();
        let l = &self.config.loss;
        let scale = crate::dqn::l2_scale(self.online.params(), &ranges, l.l2, l.l2_form);
        let params = self.online.params_mut();
        self.optimizer
            .step_decayed(params, &self.grads, &ranges, scale);
        if self
            .steps
            .count_learning_step(self.config.dqn.target_update)
        {
            self.target.copy_from(&self.online);
        }
        self.stats.learned(loss, td_abs * inv);
        Ok(Some(loss))
    }
}

/// The recurrent agent as an actor: its hidden state carried through the
/// episode, epsilon-greedy on its Q-values, learning on schedule.
impl Policy for DrqnAgent {
    /// Resets the action history and the hidden state, returns the first action
    /// (exploring with the probability last set by [`Learner::set_epsilon`]).
    fn begin_episode(&mut self, obs: &[f32]) -> Result<Action, Error> {
        self.history.reset();
        self.state.fill(0.0);
        encode(&mut self.replay.codec, obs, self.obs_len, &mut self.levels)?;
        self.replay.begin(&self.levels, self.history.features());
        self.in_episode = true;
        self.act(obs)
    }

    /// Stores the transition, maybe learns, returns the next action.
    fn step(&mut self, reward: f32, obs: &[f32]) -> Result<Action, Error> {
        self.observe(reward, obs, None)?;
        self.act(obs)
    }

    /// Files the episode in the replay, maybe learns.
    fn end_episode(&mut self, reward: f32, obs: &[f32], end: EpisodeEnd) -> Result<(), Error> {
        self.observe(reward, obs, Some(end))?;
        self.in_episode = false;
        Ok(())
    }
}

impl Learner for DrqnAgent {
    learner_counts!();

    fn snapshot(&self) -> Network {
        Network::Recurrent(self.online.clone())
    }
}

fn recurrent(config: &Config) -> Result<&crate::RecurrentConfig, Error> {
    config
        .network
        .recurrent
        .as_ref()
        .ok_or_else(|| Error::Config("network.recurrent must be set for DrqnAgent".into()))
}

/// Adds the L2 penalty's gradient over the GRU's weights (`W`, `U`, `V`; biases
/// excluded) to `grads`, as [`crate::add_l2_gradient`] does for the MLP.
pub fn add_l2_gradient_gru(net: &GruNetwork, grads: &mut [f32], l2: f32, form: L2Form) {
    crate::dqn::add_l2_over(net.params(), &net.weight_ranges(), grads, l2, form);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ReplayConfig;
    use rand::SeedableRng;

    fn episode(r: &mut EpisodeReplay, len: usize, tag: u8, rewarding: bool) {
        r.begin(&[tag], &[]);
        for k in 0..len {
            r.push((k % 4) as u8, tag as f32, &[tag], &[]);
        }
        r.end(EpisodeEnd {
            terminated: true,
            truncated: false,
            reached_target: rewarding,
        });
    }

    #[test]
    fn replay_drops_the_oldest_episodes_per_section() {
        let cfg = ReplayConfig {
            kind: ReplayKind::Proportional,
            capacity: 20,
            portion: 0.5,
            shrink_batches: false,
        };
        let mut r = EpisodeReplay::new(&cfg, 1, 0);
        episode(&mut r, 4, 1, true);
        episode(&mut r, 6, 2, false);
        episode(&mut r, 4, 3, false);
        assert_eq!(r.lens(), (4, 10));
        assert_eq!(r.episodes(), (1, 2));
        // one more transition than the section's 10 drops the oldest episode
        episode(&mut r, 1, 7, false);
        assert_eq!(r.lens(), (4, 5));
        // only the newest stays, even though it alone is too long
        episode(&mut r, 30, 4, false);
        assert_eq!(r.lens(), (4, 30));
        episode(&mut r, 3, 5, false);
        assert_eq!(r.lens(), (4, 3));
        // draws are uniform over transitions and find their episode and step
        episode(&mut r, 7, 6, false);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut seen = std::collections::BTreeSet::new();
        for _ in 0..2000 {
            let (e, k) = r.other.draw(&mut rng);
            assert!(k < e.len);
            seen.insert((e.obs[0], k));
        }
        assert_eq!(seen.len(), 10);
    }

    #[test]
    fn l2_gradient_matches_finite_differences_and_skips_biases() {
        let mut net = GruNetwork::new(4, 3, &mut rng::stream(1, 2));
        for (i, p) in net.params_mut().iter_mut().enumerate() {
            *p += 0.01 * (i % 5) as f32;
        }
        for form in [L2Form::SquaredNorm, L2Form::Norm] {
            let pen = |n: &GruNetwork| {
                let s = n.weight_square_sum();
                0.01 * if form == L2Form::Norm { s.sqrt() } else { s }
            };
            let mut g = vec![0.0f32; net.params().len()];
            add_l2_gradient_gru(&net, &mut g, 0.01, form);
            for (k, &gk) in g.iter().enumerate() {
                let h = 1e-3f32;
                let mut up = net.clone();
                up.params_mut()[k] += h;
                let mut down = net.clone();
                down.params_mut()[k] -= h;
                let num = (pen(&up) - pen(&down)) / (2.0 * h as f64);
                assert!((num - gk as f64).abs() < 1e-4, "{form:?} {k}");
            }
        }
    }
}
