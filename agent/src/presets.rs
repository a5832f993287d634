//! Named configurations after the report's experiments.
//!
//! Three base agents:
//!
//! * `best`: the report's best agent (IV-A: average:4 history, proportional
//!   replay 0.5, L2 1e-4) *as the authors' code ran it* (commit 50135a6;
//!   `original-code.md` of the shared references): every rule where the code
//!   differs from the report's text at the code's value. Against
//!   `Config::default()`: `optimizer.lr` 0.001 (Table IV says 0.0001),
//!   `optimizer.eps_inside_sqrt` true (Lasagne's `sqrt(v + eps)`),
//!   `history_storage` `code`, `replay.shrink_batches` true,
//!   `dqn.learning_starts_count` `stored` (learning waits for 1000 transitions
//!   filed in the replay, so with proportional replay for the end of the episode
//!   that crosses 1000), `dqn.truncation` `bootstrap` (the step limit's last transition keeps its next
//!   state), `env.out_of_bounds` `code-box`, `env.start_rule` `code-box` and
//!   `env.observation` `image-max`. Everything else already is the code's value:
//!   one hidden layer of 64 ReLU, MSE, L2 1e-4 on the squared weights (biases
//!   excluded), rho 0.9, eps 1e-6, gamma 0.95, batch 32, 100 000 transitions,
//!   learning from step 1000 on every step, target copy every 250 learning steps,
//!   epsilon 1 to 0.1 over the first half (500) of 1000 episodes, 500 steps, a
//!   7-pixel view. What `bench-suite run --agent best` trains.
//! * `text`: the report's text read literally (Table IV, II and III):
//!   `Config::default()`.
//! * `clean`: `best` with textbook replay semantics, the one to build on: the
//!   code's optimiser (lr 0.001, eps inside the square root) and episode rules
//!   (out-of-bounds box, start box, observation scale, truncation bootstrap),
//!   but `history_storage` `true`, `replay.shrink_batches` false and
//!   `dqn.learning_starts_count` `env-steps` (the three rules tied to the code's
//!   filing of whole episodes).
//!
//! The report's table presets below are variants of the code-faithful `best`
//! ([`preset`]); [`preset_on`] with [`Base::Text`] builds them on `text`
//! instead (`preset_on("best", Base::Text)` is `text`).
//!
//! * Table I, {replay, prop} x {no history, average:4} x {no L2, L2 1e-4}:
//!   `replay`, `replay-l2`, `replay-ah`, `replay-ah-l2`, `prop`, `prop-l2`,
//!   `prop-ah`, `prop-ah-l2` (`replay` = uniform replay, `prop` = proportional 0.5,
//!   `ah` = average:4, `l2` = 1e-4; `prop-ah-l2` is an alias of `best`).
//! * Table II, all with proportional 0.5 and L2 1e-4: `history-none`,
//!   `history-last-4`, `history-last-32`, `history-average-4` (an alias of
//!   `best`), `history-average-32`, `history-sum` (on the code's base the code's
//!   `Sum`, [`History::NormedSum`]; on the text's, [`History::Sum`]).
//! * Variants of `best` that V-C reports as no better: `double-dqn`, `huber`
//!   (error clipping, delta 1).
//! * Reward shaping of IV-D on top of `best` (the report gives no magnitudes; these
//!   are ours, each small next to the target reward of 1): `shaping-a` (+0.01 per
//!   step that ends on the path), `shaping-b` (+0.002 times the sum of the view's
//!   intensities per step, about +0.007 on a straight path), `shaping-c` (-1 on
//!   leaving the map or running out of steps).
//! * `large`: `best` with two hidden layers of 128 ReLU ("more hidden layers and
//!   neurons", IV-D).
//! * `drqn`: `best` (average:4 history, proportional replay 0.5, L2 1e-4) with the
//!   recurrent network (one GRU layer of 64 units, windows of 8 burn-in + 16
//!   training steps; see [`crate::RecurrentConfig`] and [`crate::DrqnAgent`]), a
//!   learning step every 4 environment steps (each replays 32 windows of 24 steps,
//!   about 16 times the transitions of an MLP step of 32) and the target network
//!   refreshed every 100 learning steps (400 environment steps, close to the
//!   MLP's 250 at one learning step per environment step). The recurrent learner
//!   is not in the code and implements neither `history_storage` `code` nor
//!   `replay.shrink_batches`, so on the code's base it has `clean`'s `true`, full
//!   batches and learning from environment step 1000.
//! * `a2c-gru`: the synchronous advantage actor-critic with a GRU core
//!   (beyond the report, after its A3C proposal, VI-B; [`crate::ActorCritic`],
//!   [`crate::ActorCriticConfig`]'s defaults: 16 environments, rollouts of 16
//!   steps, gamma 0.99, GAE lambda 0.95, value weight 0.5, entropy weight 0.01,
//!   gradient norm clipped to 0.5). `best`'s inputs (view, average:4 history)
//!   and episode rules, one GRU layer of 64 units with a head of 4 logits and
//!   a value, and A2C's usual optimiser instead of the DQN's: RMSProp lr 7e-4,
//!   rho 0.99, eps 1e-5 after the square root, no L2 (the baselines' and
//!   Stable-Baselines3's defaults). `dqn`, `replay` and `epsilon` do not apply.
//! * `ppo-gru`: `a2c-gru` with PPO's update ([`crate::PpoConfig`]'s defaults:
//!   4 epochs of 4 minibatches of lanes, clip 0.1, advantages normalised per
//!   minibatch) on 8 environments x rollouts of 128 steps and lr 2.5e-4:
//!   CleanRL's recurrent PPO (`ppo_atari_lstm.py`) settings, except that the
//!   optimiser stays RMSProp (rho 0.99, eps 1e-5) where CleanRL uses Adam, and
//!   the value loss is not clipped.
//! * `best-l2-norm`, `replay-l2-norm`: `best` and `replay-l2` with the penalty
//!   taken as the norm `l2 * ||w||` rather than its square (the report's words
//!   read literally; see [`crate::L2Form`]).
//! * Memory against aliasing (beyond the report): `visit-trace`, `best` plus the
//!   visit trace channel of [`crate::Config::visit_trace`]; `seen-map`, `best`
//!   plus a 15 x 15 seen map with all three channels (pixels, seen, visits:
//!   675 inputs after the history; [`crate::Config::seen_map`], no visit trace).
//! * `conv`: `best` with a convolutional front-end over the view (V-D (1)): one
//!   layer of 8 filters 3x3, stride 1, valid padding, ReLU ([`ConvLayer::DEFAULT`]);
//!   its 5x5x8 = 200 features and the 16 history features feed the 64-neuron
//!   hidden layer.

use crate::config::{Config, History, HistoryStorage, ReplayKind, StartCount, Truncation};
use crate::net::ConvLayer;
use crate::Error;
use worldgen::task::{ObservationScale, OutOfBounds, StartRule};

/// Every preset name, in a fixed order: one name per configuration (the
/// names the report's tables give a configuration again are [`ALIASES`]).
pub const PRESETS: [&str; 28] = [
    "best",
    "text",
    "clean",
    "replay",
    "replay-l2",
    "replay-ah",
    "replay-ah-l2",
    "prop",
    "prop-l2",
    "prop-ah",
    "history-last-4",
    "history-last-32",
    "history-average-32",
    "history-sum",
    "double-dqn",
    "huber",
    "shaping-a",
    "shaping-b",
    "shaping-c",
    "large",
    "best-l2-norm",
    "replay-l2-norm",
    "visit-trace",
    "seen-map",
    "conv",
    "drqn",
    "a2c-gru",
    "ppo-gru",
];

/// Names under which a report's table lists a configuration that another
/// preset already is: `(alias, preset)`. [`preset`] accepts them.
pub const ALIASES: [(&str, &str); 3] = [
    // Table I's proportional replay + average:4 + L2 is the best agent
    ("prop-ah-l2", "best"),
    // Table II's average:4 row is the best agent
    ("history-average-4", "best"),
    // Table II's no-history row is Table I's proportional replay + L2
    ("history-none", "prop-l2"),
];

/// Every preset name, in a fixed order ([`PRESETS`]; aliases not included).
pub fn preset_names() -> &'static [&'static str] {
    &PRESETS
}

/// The preset an alias stands for ([`ALIASES`]), or `name` itself.
pub fn resolve_alias(name: &str) -> &str {
    ALIASES
        .iter()
        .find(|(alias, _)| *alias == name)
        .map_or(name, |(_, preset)| preset)
}

/// What the report's table presets are variants of (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Base {
    /// The code-faithful `best` (what [`preset`] uses).
    Code,
    /// The text-literal `text` (`Config::default()`).
    Text,
}

/// The code-faithful `best`: `Config::default()` with every rule where the
/// authors' code differs from the report's text at the code's value.
fn code_best() -> Config {
    let mut c = clean();
    c.history_storage = HistoryStorage::Code;
    c.replay.shrink_batches = true;
    c.dqn.learning_starts_count = StartCount::Stored;
    c
}

/// `clean`: the code's optimiser and episode rules, textbook history storage and
/// full batches.
fn clean() -> Config {
    let mut c = Config::default();
    c.optimizer.lr = 1e-3;
    c.optimizer.eps_inside_sqrt = true;
    c.dqn.truncation = Truncation::Bootstrap;
    c.env.out_of_bounds = OutOfBounds::CodeBox;
    c.env.start_rule = StartRule::CodeBox;
    c.env.observation = ObservationScale::ImageMax;
    c
}

/// The preset called `name` (table presets on the code-faithful `best`), or
/// [`Error::UnknownPreset`] listing the known names. The same as
/// `preset_on(name, Base::Code)`.
pub fn preset(name: &str) -> Result<Config, Error> {
    preset_on(name, Base::Code)
}

/// The preset called `name` with the report's table presets built on `base`:
/// [`Base::Code`] (the code-faithful `best`, as [`preset`]) or [`Base::Text`]
/// (`text`, so `preset_on("best", Base::Text)` is `text`). `text` and `clean`
/// are the same on either base.
pub fn preset_on(name: &str, base: Base) -> Result<Config, Error> {
    let base_config = || match base {
        Base::Code => code_best(),
        Base::Text => Config::default(),
    };
    let best = base_config();
    let table1 = |uniform: bool, ah: bool, l2: bool| {
        let mut c = base_config();
        if uniform {
            c.replay.kind = ReplayKind::Uniform;
        }
        c.history = if ah {
            History::Average(4)
        } else {
            History::None
        };
        c.loss.l2 = if l2 { 1e-4 } else { 0.0 };
        c
    };
    let history = |h: History| Config {
        history: h,
        ..base_config()
    };
    let c = match resolve_alias(name) {
        "text" => Config::default(),
        "clean" => clean(),
        "best" => best,
        "replay" => table1(true, false, false),
        "replay-l2" => table1(true, false, true),
        "replay-ah" => table1(true, true, false),
        "replay-ah-l2" => table1(true, true, true),
        "prop" => table1(false, false, false),
        "prop-l2" => table1(false, false, true),
        "prop-ah" => table1(false, true, false),
        "history-last-4" => history(History::Last(4)),
        "history-last-32" => history(History::Last(32)),
        "history-average-32" => history(History::Average(32)),
        "history-sum" => history(match base {
            Base::Code => History::NormedSum,
            Base::Text => History::Sum,
        }),
        "best-l2-norm" => {
            let mut c = best;
            c.loss.l2_form = crate::config::L2Form::Norm;
            c
        }
        "replay-l2-norm" => {
            let mut c = table1(true, false, true);
            c.loss.l2_form = crate::config::L2Form::Norm;
            c
        }
        "visit-trace" => Config {
            visit_trace: true,
            ..best
        },
        "seen-map" => Config {
            seen_map: Some(crate::config::SeenMapConfig::default()),
            ..best
        },
        "double-dqn" => {
            let mut c = best;
            c.dqn.double_dqn = true;
            c
        }
        "huber" => {
            let mut c = best;
            c.loss.kind = crate::config::LossKind::Huber;
            c.loss.huber_delta = 1.0;
            c
        }
        "shaping-a" => {
            let mut c = best;
            c.env.shaping.on_path = 0.01;
            c
        }
        "shaping-b" => {
            let mut c = best;
            c.env.shaping.view_sum = 0.002;
            c
        }
        "shaping-c" => {
            let mut c = best;
            c.env.shaping.failure = -1.0;
            c
        }
        "drqn" => {
            let mut c = best;
            c.network.recurrent = Some(crate::config::RecurrentConfig::default());
            // not implemented by the recurrent learner (see the module doc)
            c.history_storage = HistoryStorage::True;
            c.replay.shrink_batches = false;
            c.dqn.learning_starts_count = StartCount::EnvSteps;
            c.dqn.learn_every = 4;
            c.dqn.target_update = 100;
            c
        }
        "a2c-gru" => {
            let mut c = best;
            c.network.recurrent = Some(crate::config::RecurrentConfig::default());
            c.actor_critic = Some(crate::config::ActorCriticConfig::default());
            // replay rules the recurrent network refuses (unused by A2C)
            c.history_storage = HistoryStorage::True;
            c.replay.shrink_batches = false;
            // A2C's usual optimiser (Mnih et al. 2016; OpenAI baselines and
            // Stable-Baselines3 defaults): RMSProp lr 7e-4, decay 0.99, eps
            // 1e-5 added after the square root, no weight penalty
            c.optimizer.lr = 7e-4;
            c.optimizer.rho = 0.99;
            c.optimizer.eps = 1e-5;
            c.optimizer.eps_inside_sqrt = false;
            c.loss.l2 = 0.0;
            c
        }
        "ppo-gru" => {
            let mut c = preset_on("a2c-gru", base)?;
            // CleanRL's recurrent PPO (ppo_atari_lstm.py) defaults, but for
            // the optimiser, RMSProp in place of its Adam (eps 1e-5)
            let ac = c.actor_critic.as_mut().expect("a2c-gru sets it");
            ac.envs = 8;
            ac.rollout = 128;
            ac.ppo = Some(crate::config::PpoConfig::default());
            c.optimizer.lr = 2.5e-4;
            c
        }
        "large" => {
            let mut c = best;
            c.network.hidden = vec![128, 128];
            c
        }
        "conv" => {
            let mut c = best;
            c.network.conv = vec![ConvLayer::DEFAULT];
            c
        }
        _ => {
            return Err(Error::UnknownPreset {
                name: name.to_string(),
                known: preset_names().join(", "),
            })
        }
    };
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_is_valid_and_round_trips_through_json() {
        for &name in preset_names() {
            let c = preset(name).unwrap();
            c.validate().unwrap();
            assert_eq!(Config::from_json(&c.to_json()).unwrap(), c, "{name}");
        }
    }

    #[test]
    fn no_two_presets_are_the_same_config_on_either_base() {
        for base in [Base::Code, Base::Text] {
            let configs: Vec<(&str, Config)> = preset_names()
                .iter()
                .map(|&n| (n, preset_on(n, base).unwrap()))
                .collect();
            for (i, (a, ca)) in configs.iter().enumerate() {
                for (b, cb) in &configs[i + 1..] {
                    // on the text's base the table presets' base is `text` itself
                    let text_twins = base == Base::Text && [*a, *b] == ["best", "text"];
                    assert!(
                        text_twins || ca != cb,
                        "{a} and {b} are one config on {base:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn an_alias_is_its_preset_on_either_base() {
        for (alias, name) in ALIASES {
            assert!(!PRESETS.contains(&alias), "{alias} is listed as a preset");
            for base in [Base::Code, Base::Text] {
                assert_eq!(
                    preset_on(alias, base).unwrap(),
                    preset_on(name, base).unwrap()
                );
            }
        }
    }

    #[test]
    fn presets_follow_the_tables() {
        for base in [Base::Code, Base::Text] {
            let p = |name: &str| preset_on(name, base).unwrap();
            let best = p("best");
            assert_eq!(p("prop-ah-l2"), best);
            assert_eq!(p("history-average-4"), best);
            let r = p("replay-ah");
            assert_eq!(r.replay.kind, ReplayKind::Uniform);
            assert_eq!(r.history, History::Average(4));
            assert_eq!(r.loss.l2, 0.0);
            let q = p("prop-l2");
            assert_eq!(q.replay.kind, ReplayKind::Proportional);
            assert_eq!(q.history, History::None);
            assert_eq!(q.loss.l2, 1e-4);
            // every table preset keeps its base's rules
            for name in ["replay", "prop", "history-last-4", "huber", "large", "conv"] {
                let c = p(name);
                assert_eq!(c.optimizer, best.optimizer, "{name}");
                assert_eq!(c.env.observation, best.env.observation, "{name}");
                assert_eq!(c.history_storage, best.history_storage, "{name}");
            }
            assert_eq!(p("history-last-32").input_len(), 49 + 128);
            assert_eq!(best.input_len(), 65);
            assert_eq!(p("large").layer_sizes(), vec![65, 128, 128, 4]);
            // view, average:4, trace
            assert_eq!(p("visit-trace").input_len(), 49 + 16 + 49);
            // view, average:4, 15 x 15 x (pixels, seen, visits)
            let m = p("seen-map");
            assert_eq!(m.input_len(), 49 + 16 + 3 * 225);
            assert_eq!(m.layer_sizes(), vec![49 + 16 + 675, 64, 4]);
            assert!(!m.visit_trace);
            let mut b = m.clone();
            b.seen_map = None;
            assert_eq!(b, best);
            // the seen map is left out of JSON without one
            assert!(!best.to_json().contains("seen_map"));
            assert!(m.to_json().contains("\"seen_map\""));
            let c = p("conv");
            assert_eq!(c.input_len(), 65);
            assert_eq!(c.layer_sizes(), vec![200 + 16, 64, 4]);
            assert_eq!(c.front_end().features(), 200);
            let mut b = c.clone();
            b.network.conv.clear();
            assert_eq!(b, best);
            // today's JSON has no conv field; the conv preset's does
            assert!(!best.to_json().contains("conv"));
            assert!(c.to_json().contains("\"conv\""));
            assert_eq!(p("text"), Config::default());
            assert_eq!(p("clean"), clean());
        }
        assert_eq!(preset_on("best", Base::Text).unwrap(), Config::default());
        assert_eq!(
            preset("best").unwrap(),
            preset_on("best", Base::Code).unwrap()
        );
        assert_eq!(preset("text").unwrap(), Config::default());
        assert_eq!(preset("history-sum").unwrap().history, History::NormedSum);
        assert_eq!(
            preset_on("history-sum", Base::Text).unwrap().history,
            History::Sum
        );
    }

    #[test]
    fn best_is_the_code_and_clean_differs_only_in_replay_semantics() {
        let best = preset("best").unwrap();
        let mut want = Config::default();
        want.optimizer.lr = 1e-3;
        want.optimizer.eps_inside_sqrt = true;
        want.history_storage = HistoryStorage::Code;
        want.replay.shrink_batches = true;
        want.dqn.learning_starts_count = StartCount::Stored;
        want.dqn.truncation = Truncation::Bootstrap;
        want.env.out_of_bounds = OutOfBounds::CodeBox;
        want.env.start_rule = StartRule::CodeBox;
        want.env.observation = ObservationScale::ImageMax;
        assert_eq!(best, want);
        // the values shared with the text (and the code)
        assert_eq!(best.history, History::Average(4));
        assert_eq!(
            (best.replay.kind, best.replay.portion),
            (ReplayKind::Proportional, 0.5)
        );
        assert_eq!((best.loss.l2, best.dqn.batch_size), (1e-4, 32));
        assert_eq!(
            (best.dqn.target_update, best.dqn.learning_starts),
            (250, 1000)
        );
        assert_eq!((best.epsilon.start, best.epsilon.end), (1.0, 0.1));
        assert_eq!(best.epsilon.at(500, best.episodes), 0.1);
        let mut clean = preset("clean").unwrap();
        assert_eq!(clean.history_storage, HistoryStorage::True);
        assert!(!clean.replay.shrink_batches);
        assert_eq!(clean.dqn.learning_starts_count, StartCount::EnvSteps);
        clean.history_storage = HistoryStorage::Code;
        clean.replay.shrink_batches = true;
        clean.dqn.learning_starts_count = StartCount::Stored;
        assert_eq!(clean, best);
        // the recurrent preset has what its learner implements
        let d = preset("drqn").unwrap();
        assert_eq!(d.history_storage, HistoryStorage::True);
        assert!(!d.replay.shrink_batches);
        assert_eq!(d.dqn.learning_starts_count, StartCount::EnvSteps);
        assert_eq!(d.optimizer, best.optimizer);
    }

    #[test]
    fn unknown_preset_lists_the_known_names() {
        let e = preset("bset").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("bset") && msg.contains("best") && msg.contains("shaping-c"));
        assert!(matches!(e, Error::UnknownPreset { .. }));
    }
}
