//! [`evaluate`]: scoring a network on a [`TestSet`] (III-C), with the data of
//! Fig. 5 (path and Q-values along it). A recurrent network's hidden state is
//! carried through each test episode and zero at its start.

use crate::dqn::argmax;
use crate::gru::GruWorkspace;
use crate::history::ActionHistory;
use crate::net::Workspace;
use crate::network::Network;
use crate::rng;
use crate::{Config, Error};
use rand::Rng;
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
            lanes.push(Lane {
                env,
                history,
                rng: rng::stream(seed, rng::EVAL + i as u64),
                episode: EvalEpisode {
                    world: st.world,
                    start: (st.x, st.y),
                    distance: st.distance,
                    success: false,
                    outcome: Outcome::Running,
                    steps: 0,
                    path: vec![(st.x, st.y)],
                    actions: Vec::new(),
                    q_values: Vec::new(),
                },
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
            for (row, &i) in running.iter().enumerate() {
                let qs: [f32; 4] = q[row * 4..(row + 1) * 4].try_into().expect("4 Q-values");
                lanes[i].step(qs, epsilon);
            }
            running.retain(|&i| lanes[i].episode.outcome == Outcome::Running);
        }
        let episodes: Vec<EvalEpisode> = lanes.into_iter().map(|l| l.episode).collect();
        let k = episodes.len().max(1) as f64;
        Ok(Evaluation {
            set: self.set.name.clone(),
            epsilon,
            seed,
            success_rate: episodes.iter().filter(|e| e.success).count() as f64 / k,
            mean_steps: episodes.iter().map(|e| e.steps as f64).sum::<f64>() / k,
            episodes,
        })
    }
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
        let explore = self.rng.random::<f32>() < epsilon;
        let a = if explore {
            self.rng.random_range(0..Action::COUNT)
        } else {
            argmax(&q)
        };
        let action = Action::from_index(a);
        self.history.push(action);
        let s = self.env.step(action);
        let p = self.env.position();
        let ep = &mut self.episode;
        ep.path.push((p.x, p.y));
        ep.actions.push(action);
        ep.q_values.push(q);
        if s.done() {
            ep.outcome = s.outcome;
            ep.success = s.outcome == Outcome::Target;
            ep.steps = self.env.steps();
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
