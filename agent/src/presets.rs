//! Named configurations after the report's experiments.
//!
//! * `best`: average:4 history, proportional replay 0.5, L2 1e-4 (IV-A); the same
//!   as `Config::default()`.
//! * Table I, {replay, prop} x {no history, average:4} x {no L2, L2 1e-4}:
//!   `replay`, `replay-l2`, `replay-ah`, `replay-ah-l2`, `prop`, `prop-l2`,
//!   `prop-ah`, `prop-ah-l2` (`replay` = uniform replay, `prop` = proportional 0.5,
//!   `ah` = average:4, `l2` = 1e-4; `prop-ah-l2` equals `best`).
//! * Table II, all with proportional 0.5 and L2 1e-4: `history-none`,
//!   `history-last-4`, `history-last-32`, `history-average-4`,
//!   `history-average-32`, `history-sum`.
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
//!   MLP's 250 at one learning step per environment step).
//! * `best-l2-norm`, `replay-l2-norm`: `best` and `replay-l2` with the penalty
//!   taken as the norm `l2 * ||w||` rather than its square (the report's words
//!   read literally; see [`crate::L2Form`]).
//! * Memory against aliasing (beyond the report): `visit-trace`, `best` plus the
//!   visit trace channel of [`crate::Config::visit_trace`].
//! * `conv`: `best` with a convolutional front-end over the view (V-D (1)): one
//!   layer of 8 filters 3x3, stride 1, valid padding, ReLU ([`ConvLayer::DEFAULT`]);
//!   its 5x5x8 = 200 features and the 16 history features feed the 64-neuron
//!   hidden layer.

use crate::config::{Config, ConvLayer, History, ReplayKind};
use crate::Error;

/// Every preset name, in a fixed order.
pub const PRESETS: [&str; 26] = [
    "best",
    "replay",
    "replay-l2",
    "replay-ah",
    "replay-ah-l2",
    "prop",
    "prop-l2",
    "prop-ah",
    "prop-ah-l2",
    "history-none",
    "history-last-4",
    "history-last-32",
    "history-average-4",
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
    "conv",
    "drqn",
];

/// All preset names accepted by [`preset`], in a fixed order.
pub fn preset_names() -> &'static [&'static str] {
    &PRESETS
}

/// The preset called `name`, or [`Error::UnknownPreset`] listing the known names.
pub fn preset(name: &str) -> Result<Config, Error> {
    let best = Config::default();
    let table1 = |uniform: bool, ah: bool, l2: bool| {
        let mut c = Config::default();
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
        ..Config::default()
    };
    let c = match name {
        "best" | "prop-ah-l2" | "history-average-4" => best,
        "replay" => table1(true, false, false),
        "replay-l2" => table1(true, false, true),
        "replay-ah" => table1(true, true, false),
        "replay-ah-l2" => table1(true, true, true),
        "prop" => table1(false, false, false),
        "prop-l2" => table1(false, false, true),
        "prop-ah" => table1(false, true, false),
        "history-none" => history(History::None),
        "history-last-4" => history(History::Last(4)),
        "history-last-32" => history(History::Last(32)),
        "history-average-32" => history(History::Average(32)),
        "history-sum" => history(History::Sum),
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
            c.dqn.learn_every = 4;
            c.dqn.target_update = 100;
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
    fn presets_follow_the_tables() {
        assert_eq!(preset("best").unwrap(), Config::default());
        assert_eq!(preset("prop-ah-l2").unwrap(), preset("best").unwrap());
        let r = preset("replay-ah").unwrap();
        assert_eq!(r.replay.kind, ReplayKind::Uniform);
        assert_eq!(r.history, History::Average(4));
        assert_eq!(r.loss.l2, 0.0);
        let p = preset("prop-l2").unwrap();
        assert_eq!(p.replay.kind, ReplayKind::Proportional);
        assert_eq!(p.history, History::None);
        assert_eq!(p.loss.l2, 1e-4);
        assert_eq!(preset("history-last-32").unwrap().input_len(), 49 + 128);
        assert_eq!(preset("best").unwrap().input_len(), 65);
        assert_eq!(
            preset("large").unwrap().layer_sizes(),
            vec![65, 128, 128, 4]
        );
        // view, average:4, trace
        assert_eq!(preset("visit-trace").unwrap().input_len(), 49 + 16 + 49);
        let c = preset("conv").unwrap();
        assert_eq!(c.input_len(), 65);
        assert_eq!(c.layer_sizes(), vec![200 + 16, 64, 4]);
        assert_eq!(c.front_end().features(), 200);
        let mut b = c.clone();
        b.network.conv.clear();
        assert_eq!(b, preset("best").unwrap());
        // today's JSON has no conv field; the conv preset's does
        assert!(!preset("best").unwrap().to_json().contains("conv"));
        assert!(c.to_json().contains("\"conv\""));
    }

    #[test]
    fn unknown_preset_lists_the_known_names() {
        let e = preset("bset").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("bset") && msg.contains("best") && msg.contains("shaping-c"));
        assert!(matches!(e, Error::UnknownPreset { .. }));
    }
}
