//! [`train`]: the runner that owns the loop between the task
//! ([`worldgen::task::Env`] and [`worldgen::task::StartSampler`]) and the
//! learner ([`Agent`], or [`crate::DrqnAgent`] when the config's network is
//! recurrent), as Dopamine's `Runner` does; with `actor_critic` it drives
//! the A2C learner's vector of environments ([`crate::ActorCritic`]) instead.

use crate::a2c::ActorCritic;
use crate::checkpoint::Checkpoint;
use crate::dqn::Agent;
use crate::drqn::DrqnAgent;
use crate::episodes::{pick_world, EpisodeStats, Pool, Worlds};
use crate::error::Divergence;
use crate::eval::{Evaluation, Evaluator};
use crate::policy::{run_episode, Learner};
use crate::rng;
use crate::{Config, Error, Network};
use worldgen::task::Outcome;
use worldgen::{TestSet, World};

/// What [`train`] reports to its callback.
#[derive(Debug)]
pub enum Event<'a> {
    /// After every episode.
    Episode(&'a EpisodeStats),
    /// After every `checkpoint_every` episodes: the network so far and, if `train`
    /// was given a test set, its evaluation (epsilon `config.eval_epsilon`, seed
    /// the run's seed, so every checkpoint of a run is scored on the same draws).
    Checkpoint {
        /// The checkpoint (episode = episodes completed).
        checkpoint: &'a Checkpoint,
        /// The evaluation on the test set, if one was given.
        evaluation: Option<&'a Evaluation>,
    },
}

/// A test set and its worlds (in the order of `set.worlds`), for evaluation at
/// checkpoints.
#[derive(Clone, Copy, Debug)]
pub struct EvalTarget<'a> {
    /// The set.
    pub set: &'a TestSet,
    /// Its worlds.
    pub worlds: &'a [World],
}

/// The outcome of a training run.
#[derive(Clone, Debug)]
pub struct TrainResult {
    /// The last network, with the config, seed and episodes completed.
    pub checkpoint: Checkpoint,
    /// Every episode's statistics, in order.
    pub episodes: Vec<EpisodeStats>,
    /// `Some` if the run was stopped early because Q-values diverged; the
    /// checkpoint then holds the network at that point.
    pub diverged: Option<Divergence>,
    /// Environment steps taken.
    pub env_steps: u64,
    /// Learning steps taken.
    pub learn_steps: u64,
}

impl TrainResult {
    /// True if the run was stopped as diverged.
    pub fn is_diverged(&self) -> bool {
        self.diverged.is_some()
    }
}

/// Trains a fresh agent for `config` on `worlds` with one seed.
///
/// Each episode takes a world by `config.world_order` (drawn uniformly, only when
/// there are several, or the next in order) and then draws a start by the start rule with expansive sampling over
/// `config.expansion_episodes` (counted in run episodes, the same schedule for
/// every world), both from the start stream of `seed` (see [`crate::rng`]). The
/// callback gets every [`Event`]; the agent writes no files. Divergence stops the
/// run and is flagged in the result, never an error.
pub fn train<F>(
    config: &Config,
    worlds: &[World],
    seed: u64,
    eval: Option<EvalTarget<'_>>,
    on_event: F,
) -> Result<TrainResult, Error>
where
    F: FnMut(Event<'_>),
{
    train_on(config, Worlds::Listed(worlds), seed, eval, on_event)
}

/// [`train`] on worlds listed in full or made one at a time ([`Worlds`]):
/// the same bits for the same worlds either way.
pub fn train_on<F>(
    config: &Config,
    worlds: Worlds<'_>,
    seed: u64,
    eval: Option<EvalTarget<'_>>,
    mut on_event: F,
) -> Result<TrainResult, Error>
where
    F: FnMut(Event<'_>),
{
    config.validate()?;
    if worlds.count() == 0 {
        return Err(Error::NoWorlds);
    }
    if config.actor_critic.is_some() {
        return train_actor_critic(config, worlds, seed, eval, on_event);
    }
    let mut pool = Pool::new(config, worlds)?;
    let mut checkpoints = Checkpoints::new(config, seed, eval)?;
    let mut agent = learner(config, seed)?;
    let mut start_rng = rng::stream(seed, rng::START);
    let mut episodes = Vec::with_capacity(config.episodes as usize);
    let mut diverged = None;
    for e in 0..config.episodes {
        let wi = pick_world(config.world_order, pool.count(), e, &mut start_rng);
        let (env, sampler) = pool.get(wi)?;
        let start = sampler.sample(e, &mut start_rng);
        let epsilon = config.epsilon.at(e, config.episodes);
        agent.set_epsilon(epsilon);
        let mut ret = 0.0f32;
        let run = run_episode(&mut *agent, env, start, &mut (), &mut ret);
        let outcome = match run {
            Ok(r) => r.outcome,
            Err(Error::Diverged(d)) => {
                diverged = Some(d);
                Outcome::Running
            }
            Err(other) => return Err(other),
        };
        let a = agent.take_episode_stats();
        let stats = EpisodeStats {
            episode: e,
            world: wi,
            start: (start.x, start.y),
            ret,
            steps: env.steps(),
            success: outcome == Outcome::Target,
            outcome,
            epsilon,
            learn_steps: a.learn_steps,
            loss_mean: a.loss_mean,
            td_abs_mean: a.td_abs_mean,
            max_abs_q: a.max_abs_q,
        };
        on_event(Event::Episode(&stats));
        episodes.push(stats);
        if diverged.is_some() {
            break;
        }
        let done = e + 1;
        if checkpoints.due(done) {
            checkpoints.report(agent.snapshot(), done, &mut on_event)?;
        }
    }
    Ok(TrainResult {
        checkpoint: checkpoints.make(agent.snapshot(), episodes.len() as u32),
        episodes,
        diverged,
        env_steps: agent.env_steps(),
        learn_steps: agent.learn_steps(),
    })
}

/// [`train`] for a config with `actor_critic`: the A2C learner's rollouts and
/// updates ([`ActorCritic`]) until episodes `0..episodes` have all ended, the
/// episodes reported in order with the checkpoints between them (the
/// learner's lanes go on with further episodes meanwhile; they are learned
/// from but not reported).
fn train_actor_critic<F>(
    config: &Config,
    worlds: Worlds<'_>,
    seed: u64,
    eval: Option<EvalTarget<'_>>,
    mut on_event: F,
) -> Result<TrainResult, Error>
where
    F: FnMut(Event<'_>),
{
    let mut checkpoints = Checkpoints::new(config, seed, eval)?;
    let mut learner = ActorCritic::on(config, worlds, seed)?;
    let mut episodes: Vec<EpisodeStats> = Vec::with_capacity(config.episodes as usize);
    let mut diverged = None;
    while (episodes.len() as u32) < config.episodes {
        let step = learner.collect();
        for stats in learner.take_finished(episodes.len() as u32) {
            on_event(Event::Episode(&stats));
            episodes.push(stats);
            let done = episodes.len() as u32;
            if step.is_ok() && checkpoints.due(done) {
                checkpoints.report(learner.snapshot(), done, &mut on_event)?;
            }
        }
        let step = step.and_then(|()| learner.update().map(|_| ()));
        match step {
            Ok(()) => {}
            Err(Error::Diverged(d)) => {
                diverged = Some(d);
                break;
            }
            Err(other) => return Err(other),
        }
    }
    Ok(TrainResult {
        checkpoint: checkpoints.make(learner.snapshot(), episodes.len() as u32),
        episodes,
        diverged,
        env_steps: learner.env_steps(),
        learn_steps: learner.updates(),
    })
}

/// The checkpoints of one run, for both runner loops: each is the network so
/// far with the config, seed and episodes completed, scored on the test set
/// if the run has one (epsilon `config.eval_epsilon`, the run's seed), and
/// reported to the callback as [`Event::Checkpoint`].
struct Checkpoints<'a> {
    config: &'a Config,
    seed: u64,
    evaluator: Option<Evaluator>,
}

impl<'a> Checkpoints<'a> {
    fn new(config: &'a Config, seed: u64, eval: Option<EvalTarget<'_>>) -> Result<Self, Error> {
        let evaluator = match eval {
            Some(t) => Some(Evaluator::new(t.set, t.worlds, config)?),
            None => None,
        };
        Ok(Checkpoints {
            config,
            seed,
            evaluator,
        })
    }

    /// True if a checkpoint falls after `done` episodes (every
    /// `checkpoint_every`; never with 0).
    fn due(&self, done: u32) -> bool {
        let every = self.config.checkpoint_every;
        every > 0 && done.is_multiple_of(every)
    }

    /// The checkpoint of `network` after `episode` episodes.
    fn make(&self, network: Network, episode: u32) -> Checkpoint {
        Checkpoint {
            config: self.config.clone(),
            seed: self.seed,
            episode,
            network,
        }
    }

    /// Makes, scores and reports the checkpoint after `done` episodes.
    fn report<F>(&mut self, network: Network, done: u32, on_event: &mut F) -> Result<(), Error>
    where
        F: FnMut(Event<'_>),
    {
        let c = self.make(network, done);
        let evaluation = self
            .evaluator
            .as_mut()
            .map(|ev| ev.run(&c.network, self.config.eval_epsilon, self.seed))
            .transpose()?;
        on_event(Event::Checkpoint {
            checkpoint: &c,
            evaluation: evaluation.as_ref(),
        });
        Ok(())
    }
}

/// The learner of a run: the MLP agent or the recurrent one, by the config.
fn learner(config: &Config, seed: u64) -> Result<Box<dyn Learner>, Error> {
    Ok(if config.network.recurrent.is_some() {
        Box::new(DrqnAgent::new(config, seed)?)
    } else {
        Box::new(Agent::new(config, seed)?)
    })
}
