//! [`Evaluator`]: scoring a policy on a [`TestSet`] (III-C), with the data of
//! Fig. 5 (path and Q-values along it): a trained network ([`Evaluator::run`],
//! every start advancing together, one batched forward pass per step), any
//! [`Policy`] ([`Evaluator::run_policy`], one start after another through
//! [`run_episode`]) or a scripted reference ([`Evaluator::run_scripted`]).
//!
//! One random-stream rule for all of them: start `i` draws from stream
//! [`rng::EVAL`]` + i` of the evaluation seed. A network acts through
//! [`NetworkPolicy`] (epsilon-greedy on its Q-values, its action history, a
//! recurrent network's hidden state carried through the episode and zero at its
//! start); [`Evaluator::run`] is [`Evaluator::run_policy`] with that policy, run
//! for all starts in lockstep, and gives the same episodes bit for bit (tested).

use crate::dqn::argmax;
use crate::gru::GruWorkspace;
use crate::history::ActionHistory;
use crate::net::Workspace;
use crate::network::Network;
use crate::policy::{run_episode, Policy, StepRecord};
use crate::rng;
use crate::scripted::{Scripted, ScriptedFactory};
use crate::{Config, Error};
use glam::IVec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use worldgen::task::{Action, Env, Outcome};
use worldgen::{TestSet, World};

/// One start of a test set, run once.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalEpisode {
    /// Index of the world in the set.
    pub world: usize,
    /// Start `(x, y)`, in pixels.
    pub start: (i32, i32),
    /// Shortest distance from the start to the target, in moves.
    pub distance: u32,
    /// The agent reached the target.
    pub success: bool,
    /// How the episode ended.
    pub outcome: Outcome,
    /// Steps taken.
    pub steps: u32,
    /// Positions `(x, y)`: the start, then the position after every step (the last
    /// may be one step off the map); `steps + 1` entries.
    pub path: Vec<(i32, i32)>,
    /// Actions taken, one per step.
    pub actions: Vec<Action>,
    /// Q-values (Up, Down, Left, Right) of the state before every step; `steps`
    /// entries.
    pub q_values: Vec<[f32; 4]>,
}

/// The result of running every start of a test set once.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Name of the test set.
    pub set: String,
    /// Exploration probability used.
    pub epsilon: f32,
    /// Evaluation seed.
    pub seed: u64,
    /// Share of starts that reached the target, in [0, 1].
    pub success_rate: f64,
    /// Mean steps per start.
    pub mean_steps: f64,
    /// One entry per start, in the set's order.
    pub episodes: Vec<EvalEpisode>,
}

/// A test set bound to its worlds and the task rules of a config, ready to score
/// networks repeatedly.
#[derive(Clone, Debug)]
pub struct Evaluator {
    set: TestSet,
    worlds: Vec<World>,
    envs: Vec<Env>,
    history: ActionHistory,
    config: Config,
}

impl Evaluator {
    /// Checks that `worlds` are the set's worlds (count and sha256, in order), that
    /// the set's view is the config's and that every start lies on a given world.
    pub fn new(set: &TestSet, worlds: &[World], config: &Config) -> Result<Evaluator, Error> {
        config.validate()?;
        let mismatch = |reason: String| Error::WorldMismatch {
            set: set.name.clone(),
            reason,
        };
        if worlds.len() != set.worlds.len() {
            return Err(mismatch(format!(
                "{} worlds given, the set has {}",
                worlds.len(),
                set.worlds.len()
            )));
        }
        for (i, (w, r)) in worlds.iter().zip(&set.worlds).enumerate() {
            if w.sha256() != r.sha256 {
                return Err(mismatch(format!("world {i} does not match its sha256")));
            }
        }
        if set.view != config.env.view {
            return Err(mismatch(format!(
                "the set is for view {}, the config uses {}",
                set.view, config.env.view
            )));
        }
        if let Some(s) = set.starts.iter().find(|s| s.world >= worlds.len()) {
            return Err(mismatch(format!("a start names world {}", s.world)));
        }
        let envs = worlds
            .iter()
            .map(|w| Env::new(w, config.env))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Evaluator {
            set: set.clone(),
            worlds: worlds.to_vec(),
            envs,
            history: ActionHistory::for_config(config),
            config: config.clone(),
        })
    }

    /// Runs every start once with `network`, exploring with probability `epsilon`
    /// (0 = greedy), without learning. Start `i` draws from stream
    /// [`rng::EVAL`]` + i` of `seed`, so each start's episode is independent of
    /// the others. The network must be of the config's kind and sizes
    /// ([`Network::check`]).
    ///
    /// All starts advance together: each step, the starts still running form
    /// one batch and one forward pass values them all. A network's batch rows
    /// equal its single-input results bit for bit, so the outcome is the same as
    /// running the starts one by one.
    pub fn run(&mut self, network: &Network, epsilon: f32, seed: u64) -> Result<Evaluation, Error> {
        network.check(&self.config)?;
        let mut lanes = Vec::with_capacity(self.set.starts.len());
        for (i, st) in self.set.starts.iter().enumerate() {
            let mut env = self.envs[st.world].clone();
            env.reset(st.point())?;
            let mut history = self.history.clone();
            history.reset();
            history.see(env.observation());
            lanes.push(Lane {
                env,
                history,
                rng: start_stream(seed, i),
                episode: EvalEpisode::begin(st),
            });
        }
        let units = network.sizes()[1];
        let mut states = vec![0.0f32; lanes.len() * units];
        let mut running: Vec<usize> = (0..lanes.len()).collect();
        let (mut input, mut h0, mut q) = (Vec::new(), Vec::new(), Vec::new());
        let mut ws = Workspace::new(network.sizes(), 1);
        let mut gws = GruWorkspace::new();
        while !running.is_empty() {
            let batch = running.len();
            input.clear();
            for &i in &running {
                input.extend_from_slice(lanes[i].env.observation());
                input.extend_from_slice(lanes[i].history.features());
            }
            q.clear();
            match network {
                Network::Mlp(n) => q.extend_from_slice(n.forward(&input, batch, &mut ws)),
                Network::Recurrent(n) => {
                    h0.clear();
                    for &i in &running {
                        h0.extend_from_slice(&states[i * units..(i + 1) * units]);
                    }
                    q.extend_from_slice(n.forward_seq(&input, 1, batch, Some(&h0), &[], &mut gws));
                    let next = gws.state(1, batch, units);
                    for (row, &i) in running.iter().enumerate() {
                        states[i * units..(i + 1) * units]
                            .copy_from_slice(&next[row * units..(row + 1) * units]);
                    }
                }
            }
            // the first 4 outputs are the action preferences (Q-values, or an
            // actor-critic's logits, after which comes its value)
            let no = *network.sizes().last().expect("sizes are never empty");
            for (row, &i) in running.iter().enumerate() {
                let qs: [f32; 4] = q[row * no..row * no + 4].try_into().expect("4 Q-values");
                lanes[i].step(qs, epsilon);
            }
            running.retain(|&i| lanes[i].episode.outcome == Outcome::Running);
        }
        let episodes = lanes.into_iter().map(|l| l.episode).collect();
        Ok(Evaluation::new(&self.set.name, epsilon, seed, episodes))
    }

    /// Runs every start once with the policy `make` builds for it, one start
    /// after another, through the episode loop [`run_episode`]. Start `i` is
    /// given stream [`rng::EVAL`]` + i` of `seed` to draw from. `epsilon` is
    /// only recorded in the result: the exploration the policies use (0 for the
    /// scripted ones).
    pub fn run_policy<'w>(
        &'w self,
        epsilon: f32,
        seed: u64,
        make: &mut dyn FnMut(PolicyStart<'w>) -> Box<dyn Policy + 'w>,
    ) -> Result<Evaluation, Error> {
        let mut episodes = Vec::with_capacity(self.set.starts.len());
        for (i, st) in self.set.starts.iter().enumerate() {
            let mut policy = make(PolicyStart {
                index: i,
                world_index: st.world,
                world: &self.worlds[st.world],
                start: st.point(),
                rng: start_stream(seed, i),
            });
            let mut episode = EvalEpisode::begin(st);
            let mut env = self.envs[st.world].clone();
            let mut ret = 0.0;
            let run = run_episode(&mut *policy, &mut env, st.point(), &mut episode, &mut ret)?;
            episode.finish(run.outcome, run.steps);
            episodes.push(episode);
        }
        Ok(Evaluation::new(&self.set.name, epsilon, seed, episodes))
    }

    /// Runs every start once with the scripted reference policy `kind`, as
    /// [`Evaluator::run_policy`] does (epsilon recorded as 0).
    pub fn run_scripted(&self, kind: Scripted, seed: u64) -> Result<Evaluation, Error> {
        let factory = ScriptedFactory::new(kind, &self.worlds, self.config.env.view);
        self.run_policy(0.0, seed, &mut |p: PolicyStart<'_>| {
            factory.make(p.world, p.world_index, p.start, p.rng)
        })
    }
}

/// What [`Evaluator::run_policy`] tells the maker of a start's policy.
#[derive(Debug)]
pub struct PolicyStart<'w> {
    /// Index of the start in the set.
    pub index: usize,
    /// Index of its world in the set.
    pub world_index: usize,
    /// Its world (for the oracle; a policy that sees only observations ignores it).
    pub world: &'w World,
    /// The start position.
    pub start: IVec2,
    /// The start's random stream: [`rng::EVAL`]` + index` of the evaluation seed.
    pub rng: ChaCha8Rng,
}

/// The random stream of start `i` of a set under evaluation seed `seed`.
fn start_stream(seed: u64, i: usize) -> ChaCha8Rng {
    rng::stream(seed, rng::EVAL + i as u64)
}

impl Evaluation {
    /// The evaluation of `episodes` (one per start of set `set`).
    fn new(set: &str, epsilon: f32, seed: u64, episodes: Vec<EvalEpisode>) -> Evaluation {
        let k = episodes.len().max(1) as f64;
        Evaluation {
            set: set.to_string(),
            epsilon,
            seed,
            success_rate: episodes.iter().filter(|e| e.success).count() as f64 / k,
            mean_steps: episodes.iter().map(|e| e.steps as f64).sum::<f64>() / k,
            episodes,
        }
    }
}

impl EvalEpisode {
    /// The record of start `st` before its first step.
    fn begin(st: &worldgen::testset::Start) -> EvalEpisode {
        EvalEpisode {
            world: st.world,
            start: (st.x, st.y),
            distance: st.distance,
            success: false,
            outcome: Outcome::Running,
            steps: 0,
            path: vec![(st.x, st.y)],
            actions: Vec::new(),
            q_values: Vec::new(),
        }
    }

    /// The episode ended with `outcome` after `steps` steps.
    fn finish(&mut self, outcome: Outcome, steps: u32) {
        self.outcome = outcome;
        self.success = outcome == Outcome::Target;
        self.steps = steps;
    }
}

/// The record of an evaluated episode: every step's action, Q-values (a
/// policy without any records none) and position.
impl StepRecord for EvalEpisode {
    fn record(&mut self, action: Action, q: Option<[f32; 4]>, position: IVec2) {
        self.path.push((position.x, position.y));
        self.actions.push(action);
        if let Some(q) = q {
            self.q_values.push(q);
        }
    }
}

/// A trained network acting in the task without learning: epsilon-greedy on
/// its Q-values (the explore draw, then the random action when exploring, both
/// from its stream), with the config's action history (and visit trace and
/// seen map, if on) and, for a recurrent
/// network, the hidden state carried through the episode from zero.
#[derive(Clone, Debug)]
pub struct NetworkPolicy<'n> {
    network: &'n Network,
    epsilon: f32,
    rng: ChaCha8Rng,
    history: ActionHistory,
    input: Vec<f32>,
    state: Vec<f32>,
    q: [f32; 4],
    ws: Workspace,
    gws: GruWorkspace,
}

impl<'n> NetworkPolicy<'n> {
    /// `network` (built for `config`, [`Network::check`]) exploring with
    /// probability `epsilon`, drawing from `rng`.
    pub fn new(
        network: &'n Network,
        config: &Config,
        epsilon: f32,
        rng: ChaCha8Rng,
    ) -> Result<NetworkPolicy<'n>, Error> {
        network.check(config)?;
        Ok(NetworkPolicy {
            network,
            epsilon,
            rng,
            history: ActionHistory::for_config(config),
            input: Vec::new(),
            state: vec![0.0; network.sizes()[1]],
            q: [0.0; 4],
            ws: Workspace::new(network.sizes(), 1),
            gws: GruWorkspace::new(),
        })
    }

    /// The network input the last action was chosen on: the observation,
    /// then the memory features (history, visit trace) as they stood before
    /// that action (empty before the first action). A relevance map explains
    /// this input ([`crate::relevance`]).
    pub fn last_input(&self) -> &[f32] {
        &self.input
    }

    fn act(&mut self, obs: &[f32]) -> Action {
        self.history.see(obs);
        self.input.clear();
        self.input.extend_from_slice(obs);
        self.input.extend_from_slice(self.history.features());
        let q = match self.network {
            Network::Mlp(n) => n.forward(&self.input, 1, &mut self.ws),
            Network::Recurrent(n) => {
                let q = n.forward_seq(&self.input, 1, 1, Some(&self.state), &[], &mut self.gws);
                self.q.copy_from_slice(&q[..4]);
                let units = self.state.len();
                self.state.copy_from_slice(self.gws.state(1, 1, units));
                &self.q[..]
            }
        };
        let q: [f32; 4] = q[..4].try_into().expect("4 Q-values");
        self.q = q;
        let action = epsilon_greedy(&mut self.rng, &q, self.epsilon);
        self.history.push(action);
        action
    }
}

impl Policy for NetworkPolicy<'_> {
    fn begin_episode(&mut self, obs: &[f32]) -> Result<Action, Error> {
        self.history.reset();
        self.state.fill(0.0);
        Ok(self.act(obs))
    }
    fn step(&mut self, _reward: f32, obs: &[f32]) -> Result<Action, Error> {
        Ok(self.act(obs))
    }
    fn last_q_values(&self) -> Option<[f32; 4]> {
        Some(self.q)
    }
}

/// The evaluated policies' action rule: explore with probability `epsilon` (a
/// uniform draw from `rng`, then a uniform action from it), else the first
/// action of highest Q.
fn epsilon_greedy(rng: &mut ChaCha8Rng, q: &[f32; 4], epsilon: f32) -> Action {
    let explore = rng.random::<f32>() < epsilon;
    Action::from_index(if explore {
        rng.random_range(0..Action::COUNT)
    } else {
        argmax(q)
    })
}

/// One start's episode within a batched [`Evaluator::run`].
struct Lane {
    env: Env,
    history: ActionHistory,
    rng: rand_chacha::ChaCha8Rng,
    episode: EvalEpisode,
}

impl Lane {
    /// Acts on the Q-values `q` of the current state (epsilon-greedy from the
    /// lane's own stream) and records the step.
    fn step(&mut self, q: [f32; 4], epsilon: f32) {
        let action = epsilon_greedy(&mut self.rng, &q, epsilon);
        self.history.push(action);
        let s = self.env.step(action);
        self.history.see(self.env.observation());
        self.episode.record(action, Some(q), self.env.position());
        if s.done() {
            self.episode.finish(s.outcome, self.env.steps());
        }
    }
}

/// Scores `network` (built for `config`) on `set`, whose worlds are given in the
/// order of `set.worlds`, with exploration `epsilon` (use `config.eval_epsilon`
/// for the report's 0.1, 0 for greedy) and evaluation seed `seed`.
pub fn evaluate(
    network: &Network,
    config: &Config,
    set: &TestSet,
    worlds: &[World],
    epsilon: f32,
    seed: u64,
) -> Result<Evaluation, Error> {
    Evaluator::new(set, worlds, config)?.run(network, epsilon, seed)
}
