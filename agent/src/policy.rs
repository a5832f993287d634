//! [`Policy`]: what every actor in the task is to the code that runs it, and
//! [`run_episode`], the one loop between a policy and the task.
//!
//! A policy sees only observations and rewards (never the world, except the
//! oracle, which is given it on purpose) and answers with actions. A
//! [`Learner`] is a policy that also stores what it saw and learns from it
//! inside [`Policy::step`] and [`Policy::end_episode`]; the runner
//! ([`crate::train`]) needs a little more of it (its network, its counts).
//!
//! Implemented by the DQN [`crate::Agent`], the recurrent [`crate::DrqnAgent`],
//! a trained network acting on its own ([`crate::NetworkPolicy`]) and the
//! scripted reference policies ([`crate::scripted`]). Training
//! ([`crate::train`]), evaluation ([`crate::Evaluator::run_policy`]) and the
//! benches all play episodes with [`run_episode`]; the batched evaluation of a
//! network ([`crate::Evaluator::run`]) is the same loop run for every start in
//! lockstep, and is tested to give the same episodes bit for bit.

use crate::error::Divergence;
use crate::network::Network;
use crate::Error;
use worldgen::task::{Action, Env, Outcome};

/// An actor in the task: it is told the start of an episode, the reward and
/// observation after each of its actions, and the end.
///
/// The call order of one episode is `begin_episode`, then `step` after every
/// action that did not end the episode, then `end_episode` once.
pub trait Policy {
    /// Starts an episode from its first observation; returns the first action.
    fn begin_episode(&mut self, obs: &[f32]) -> Result<Action, Error>;

    /// The reward of the last action and the observation after it, in an
    /// episode that goes on; returns the next action.
    fn step(&mut self, reward: f32, obs: &[f32]) -> Result<Action, Error>;

    /// The reward and observation of the episode's last step and how it ended.
    /// A learner files the episode and may learn here; the default does nothing.
    fn end_episode(&mut self, reward: f32, obs: &[f32], end: EpisodeEnd) -> Result<(), Error> {
        let _ = (reward, obs, end);
        Ok(())
    }

    /// The Q-values (Up, Down, Left, Right) of the state the last action was
    /// chosen in, for a policy that has them (Fig. 5b); `None` otherwise.
    fn last_q_values(&self) -> Option<[f32; 4]> {
        None
    }
}

/// A policy that learns, as the runner drives it.
pub trait Learner: Policy {
    /// The exploration probability from the next episode on.
    fn set_epsilon(&mut self, epsilon: f32);
    /// A copy of the online network (what a checkpoint holds).
    fn snapshot(&self) -> Network;
    /// The learning statistics since the last call (one episode's, when called
    /// after each episode), then starts over.
    fn take_episode_stats(&mut self) -> AgentEpisodeStats;
    /// Environment steps seen so far.
    fn env_steps(&self) -> u64;
    /// Learning steps done so far.
    fn learn_steps(&self) -> u64;
}

/// How an episode ended, as the loop tells the policy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EpisodeEnd {
    /// The last state is terminal (target reached or map left): no bootstrap.
    pub terminated: bool,
    /// The episode was cut by the step limit.
    pub truncated: bool,
    /// The episode reached the target: proportional replay files its transitions
    /// in the rewarding section.
    pub reached_target: bool,
}

/// Per-episode learning statistics, taken with [`Learner::take_episode_stats`].
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct AgentEpisodeStats {
    /// Learning steps in the episode.
    pub learn_steps: u32,
    /// Mean TD loss (without the L2 term) over those steps; `None` without any.
    pub loss_mean: Option<f32>,
    /// Mean absolute TD error `|Q(s, a) - y|` over the samples of those steps;
    /// `None` without any.
    pub td_abs_mean: Option<f32>,
    /// Largest |Q| the online network produced (greedy action choices and learning
    /// batches); `None` if it ran on nothing.
    pub max_abs_q: Option<f32>,
}

/// A learner's step counts, which also date a divergence.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Steps {
    /// Environment steps seen (transitions).
    pub(crate) env: u64,
    /// Learning steps done.
    pub(crate) learn: u64,
}

impl Steps {
    /// The error of a run diverged now on `value` (`what`: `q`, `target` or `loss`).
    pub(crate) fn diverged(&self, value: f32, what: &str) -> Error {
        Error::Diverged(Divergence {
            env_step: self.env,
            learn_step: self.learn,
            value,
            what: what.to_string(),
        })
    }

    /// Counts a learning step; true when the target network is due for its
    /// copy of the online one (every `target_update` learning steps).
    pub(crate) fn count_learning_step(&mut self, target_update: u32) -> bool {
        self.learn += 1;
        self.learn.is_multiple_of(u64::from(target_update))
    }

    /// The largest |v| of `values`, or the divergence error on the first value
    /// that is NaN or above `bound` in magnitude.
    pub(crate) fn check(&self, values: &[f32], bound: f32, what: &str) -> Result<f32, Error> {
        max_abs(values, bound).map_err(|v| self.diverged(v, what))
    }
}

/// The largest |v| of `q`, or the first value that is NaN or above `bound` in
/// magnitude. Blocks of 16 are checked with no branch per value (so that the
/// compiler vectorises them; the maximum is exact in any order), and the
/// values are walked one by one only to name the first bad one.
fn max_abs(q: &[f32], bound: f32) -> Result<f32, f32> {
    const W: usize = 16;
    let mut m = [0.0f32; W];
    let mut bad = false;
    let blocks = q.chunks_exact(W);
    let rest = blocks.remainder();
    for b in blocks {
        for k in 0..W {
            let a = b[k].abs();
            bad |= a.is_nan() | (a > bound);
            m[k] = if a > m[k] { a } else { m[k] };
        }
    }
    let mut top = m.iter().fold(0.0f32, |t, &a| t.max(a));
    for &v in rest {
        bad |= v.is_nan() | (v.abs() > bound);
        top = top.max(v.abs());
    }
    if bad {
        return Err(*q
            .iter()
            .find(|v| v.is_nan() || v.abs() > bound)
            .expect("a bad value was seen"));
    }
    Ok(top)
}

/// The [`Learner`] methods every learner has alike, over its fields `epsilon`
/// (f32), `steps` ([`Steps`]) and `stats` ([`LearnStats`]).
macro_rules! learner_counts {
    () => {
        fn set_epsilon(&mut self, epsilon: f32) {
            self.epsilon = epsilon;
        }

        fn take_episode_stats(&mut self) -> crate::policy::AgentEpisodeStats {
            self.stats.take()
        }

        fn env_steps(&self) -> u64 {
            self.steps.env
        }

        fn learn_steps(&self) -> u64 {
            self.steps.learn
        }
    };
}
pub(crate) use learner_counts;

/// What a learner gathers between two [`LearnStats::take`] calls.
#[derive(Clone, Debug, Default)]
pub(crate) struct LearnStats {
    loss: f64,
    td_abs: f64,
    learn: u32,
    q: Option<f32>,
}

impl LearnStats {
    /// A learning step with TD loss `loss` and mean absolute TD error
    /// `td_abs` was taken.
    pub(crate) fn learned(&mut self, loss: f32, td_abs: f32) {
        self.learn += 1;
        self.loss += loss as f64;
        self.td_abs += td_abs as f64;
    }

    /// The network produced a largest |Q| of `m`.
    pub(crate) fn q(&mut self, m: f32) {
        self.q = Some(self.q.map_or(m, |s| s.max(m)));
    }

    /// The statistics so far, then starts over.
    pub(crate) fn take(&mut self) -> AgentEpisodeStats {
        let s = AgentEpisodeStats {
            learn_steps: self.learn,
            loss_mean: (self.learn > 0).then(|| (self.loss / self.learn as f64) as f32),
            td_abs_mean: (self.learn > 0).then(|| (self.td_abs / self.learn as f64) as f32),
            max_abs_q: self.q,
        };
        *self = LearnStats::default();
        s
    }
}

/// What [`run_episode`] reports of every step, for a caller that keeps more
/// than the outcome (the evaluator keeps path, actions and Q-values).
pub trait StepRecord {
    /// The policy took `action`, chosen where its Q-values were `q` (if it has
    /// any); the agent is now at `position` (possibly one step off the map).
    fn record(&mut self, action: Action, q: Option<[f32; 4]>, position: glam::IVec2);
}

/// A [`StepRecord`] that keeps nothing (training).
impl StepRecord for () {
    fn record(&mut self, _: Action, _: Option<[f32; 4]>, _: glam::IVec2) {}
}

/// The end of one episode played by [`run_episode`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodeRun {
    /// How it ended.
    pub outcome: Outcome,
    /// Steps taken.
    pub steps: u32,
}

/// The episode loop: plays one episode of `policy` in `env` from `start`,
/// telling `record` every step and adding the rewards (shaping included) to
/// `ret_so_far`, which starts at 0.
///
/// On an error of the policy (a divergence, for a learner) the episode stops
/// there: the error is returned, and `ret_so_far` holds the return so far, so
/// that the runner can report the episode it stopped in.
pub fn run_episode(
    policy: &mut dyn Policy,
    env: &mut Env,
    start: glam::IVec2,
    record: &mut dyn StepRecord,
    ret_so_far: &mut f32,
) -> Result<EpisodeRun, Error> {
    *ret_so_far = 0.0;
    let obs = env.reset(start)?;
    let mut action = policy.begin_episode(obs)?;
    loop {
        let s = env.step(action);
        record.record(action, policy.last_q_values(), env.position());
        *ret_so_far += s.reward;
        if s.done() {
            policy.end_episode(
                s.reward,
                env.observation(),
                EpisodeEnd {
                    terminated: s.terminated,
                    truncated: s.truncated,
                    reached_target: s.outcome == Outcome::Target,
                },
            )?;
            return Ok(EpisodeRun {
                outcome: s.outcome,
                steps: env.steps(),
            });
        }
        action = policy.step(s.reward, env.observation())?;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn max_abs_refuses_nan_and_values_past_the_bound() {
        let check = |q: &[f32], want: Result<f32, f32>| {
            let got = max_abs(q, 10.0);
            match (got, want) {
                (Err(g), Err(w)) if g.is_nan() && w.is_nan() => {}
                _ => assert_eq!(got, want, "{q:?}"),
            }
        };
        check(&[1.0, -3.0, 2.0], Ok(3.0));
        check(&[10.0, -10.0], Ok(10.0));
        check(&[1.0, -10.5, 20.0], Err(-10.5));
        check(&[f32::NAN, 1.0], Err(f32::NAN));
        check(&[], Ok(0.0));
        // across the blocks of 16 and the rest: the largest, wherever it is,
        // and the first bad value, not the largest bad one
        for len in [15usize, 16, 17, 32, 33, 128, 131] {
            for at in [0, len / 2, len - 1] {
                let mut q: Vec<f32> = (0..len).map(|i| (i % 7) as f32 - 3.0).collect();
                q[at] = -9.5;
                check(&q, Ok(9.5));
                q[at] = 11.0;
                if at + 1 < len {
                    q[len - 1] = f32::NAN;
                }
                check(&q, Err(11.0));
                let mut q: Vec<f32> = (0..len).map(|i| (i % 7) as f32 - 3.0).collect();
                q[at] = f32::NEG_INFINITY;
                check(&q, Err(f32::NEG_INFINITY));
            }
        }
    }
}
