//! The random streams of a run (III-A's five stochastic processes).
//!
//! One `u64` seed fixes a training run: every process draws from its own ChaCha8
//! stream, `ChaCha8Rng::seed_from_u64(seed)` with `set_stream(k)`, so a change in
//! how often one process draws never shifts another.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Stream of the choice of world (when training on several) and start position.
pub const START: u64 = 1;
/// Stream of the network's weight initialisation.
pub const INIT: u64 = 2;
/// Stream of the epsilon-greedy draws (explore or not), one per step; for the
/// actor-critic, its [`crate::ActorCriticConfig::action_noise`] draws (one a
/// step, then the random move when it explores).
pub const EPSILON: u64 = 3;
/// Stream of the random action when exploring.
pub const ACTION: u64 = 4;
/// Stream of the minibatch composition (for [`crate::DrqnAgent`]: the stored
/// transition each replayed window's training part starts at).
pub const MINIBATCH: u64 = 5;
/// Stream of the imitation's mixing draws (does the teacher act on this
/// step?), one per step of an imitated episode under
/// [`crate::Mixing::Linear`].
pub const TEACHER: u64 = 6;
/// The teacher of lane `l` of an imitating actor-critic draws its ties from
/// stream `TEACHER_TIES + l` of the run's seed.
pub const TEACHER_TIES: u64 = 1 << 33;
/// Evaluation: start `i` of a test set draws from stream `EVAL + i` of the
/// evaluation seed (both the epsilon draw and the random action).
pub const EVAL: u64 = 1 << 32;

/// The ChaCha8 stream `stream` of `seed`.
pub fn stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}
