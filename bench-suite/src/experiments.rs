//! The report's experiments as named sweeps, each writing its table beside the
//! report's numbers.
//!
//! Every experiment is an entry of [`EXPERIMENTS`]: its name, its line of
//! description, its arms (a preset on the table's base, an edit of its config,
//! the worlds it trains on, which decide the test sets it is scored on, and
//! what the report says about it) and the layout of its table. The code below
//! the table only builds the arms, runs them and formats the table.
//!
//! Every arm of every experiment has its own run folder under the experiment root
//! (default `results/experiments/ARM/`), named by the arm alone, so an arm that two
//! experiments share (for example `best`, which is Table I's "prop. replay + a.h.
//! with regularization", Table II's "average (granularity 4)", the 1e-4 point of
//! the regularization sweep and the 0.5 point of the portion sweep) is trained
//! once and resumed by the others.

use crate::args::{base_from_name, base_name, parse_seeds, set_episodes, SweepArgs};
use crate::arm::{read_run_config, Arm};
use crate::error::usage;
use crate::files::{write_file, write_json};
use crate::plots;
use crate::results::{iqm_ci, pm, SeedResult, Summary};
use crate::seed_files::read_seeds;
use crate::sets::default_sets;
use crate::sweep::execute;
use crate::tables::{
    check_complete, not_comparable, not_comparable_line, Recorded, RecordedCommand, Session,
    SummaryCache, TableFile,
};
use crate::train_worlds::TrainWorlds;
use agent::Base;
use anyhow::{bail, Context, Result};
use serde::Serialize;
use std::path::Path;
use worldgen::Kind;

/// One experiment of the report: a named list of arms and how its table sets
/// them beside the report's numbers.
pub struct Experiment {
    /// Its name, as `bench-suite experiment NAME` takes it.
    pub name: &'static str,
    /// What it is, in one line (`bench-suite list` and the table's caption).
    pub description: &'static str,
    /// Its arms.
    arms: Arms,
    /// Whether its presets can be built on either base (`--base code|text`);
    /// the ablation holds both bases itself.
    takes_base: bool,
    /// The table's columns.
    layout: Layout,
}

/// The arms of an experiment.
enum Arms {
    /// These arms, on the base `--base` names.
    Listed(&'static [ArmSpec]),
    /// Every [`Difference`] switched, one at a time, from both bases
    /// ([`ablation`]).
    Ablation,
}

/// The columns of an experiment's table.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Layout {
    /// Success on the first test set: mean ± std, IQM, steps, largest Q.
    Success,
    /// Table III: the share of agents reaching the target from both areas.
    BothAreas,
    /// The ablation: success and its change against the arm's base.
    Ablation,
}

/// One arm of an experiment: a preset, an edit of its config, the worlds it
/// trains on and what the report says about it.
#[derive(Clone, Copy)]
struct ArmSpec {
    /// Run folder name and row label (`@` becomes `-on-` in the folder's name).
    label: &'static str,
    /// The preset the config starts from, built on the table's base.
    preset: &'static str,
    /// Row text in the table.
    row: &'static str,
    /// How the config differs from the preset.
    edit: Edit,
    /// The worlds it trains on, and so its test sets ([`default_sets`]).
    worlds: Worlds,
    /// What the report says about it.
    report: ReportNumbers,
}

/// How an arm's config differs from its preset.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Edit {
    /// Not at all.
    None,
    /// The L2 factor set to this.
    L2(f32),
    /// The proportional replay portion set to this.
    Portion(f32),
    /// The L2 factor divided by the batch size: the same balance of TD
    /// gradient and penalty as a TD loss summed (not averaged, as II-A writes
    /// it) over the minibatch with the report's factor, up to RMSProp's
    /// epsilon.
    L2OverBatch,
}

/// The worlds an arm trains on; they decide its test sets (the four static
/// sets of Fig. 1, or the held-out set of the kind).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Worlds {
    /// Fig. 1's one world.
    Static,
    /// A new world of this kind every episode.
    Fresh(Kind),
}

impl Worlds {
    fn train(self) -> TrainWorlds {
        match self {
            Worlds::Static => TrainWorlds::Static,
            Worlds::Fresh(kind) => TrainWorlds::Fresh {
                kind,
                any_angle: false,
            },
        }
    }
}

/// What the report says about an arm.
#[derive(Clone, Copy, Debug, Serialize)]
#[serde(untagged)]
enum ReportNumbers {
    /// Mean ± std of success.
    Pm(f64, f64),
    /// A share of agents, in percent.
    Percent(f64),
    /// A mean success without a spread ("around 35%").
    About(f64),
    /// Only words.
    Text(&'static str),
}

impl ReportNumbers {
    fn show(&self) -> String {
        match self {
            ReportNumbers::Pm(m, s) => pm(*m, *s),
            ReportNumbers::Percent(p) => format!("{p:.0}%"),
            ReportNumbers::About(v) => format!("about {v:.2}"),
            ReportNumbers::Text(t) => t.to_string(),
        }
    }
    fn value(&self) -> Option<f64> {
        match self {
            ReportNumbers::Pm(m, _) | ReportNumbers::About(m) => Some(*m),
            ReportNumbers::Percent(p) => Some(p / 100.0),
            ReportNumbers::Text(_) => None,
        }
    }
}

use ReportNumbers::{About, Percent, Pm, Text};

/// The preset `preset` as the arm `label` of the table, on Fig. 1's world.
const fn preset(label: &'static str, row: &'static str, report: ReportNumbers) -> ArmSpec {
    ArmSpec {
        label,
        preset: label,
        row,
        edit: Edit::None,
        worlds: Worlds::Static,
        report,
    }
}

/// `best` with one edit of its config, as the arm `label`.
const fn best_with(
    label: &'static str,
    row: &'static str,
    edit: Edit,
    report: ReportNumbers,
) -> ArmSpec {
    ArmSpec {
        label,
        preset: "best",
        row,
        edit,
        worlds: Worlds::Static,
        report,
    }
}

/// The preset `preset` on fresh worlds of `kind`, as the arm `label`
/// (`PRESET@KIND`).
const fn fresh(
    label: &'static str,
    preset: &'static str,
    kind: Kind,
    row: &'static str,
    report: ReportNumbers,
) -> ArmSpec {
    ArmSpec {
        label,
        preset,
        row,
        edit: Edit::None,
        worlds: Worlds::Fresh(kind),
        report,
    }
}

/// The preset `preset` with its L2 factor divided by the batch size
/// ([`Edit::L2OverBatch`]), as the arm `PRESET-batch-sum`.
const fn batch_sum(
    label: &'static str,
    preset: &'static str,
    row: &'static str,
    report: ReportNumbers,
) -> ArmSpec {
    ArmSpec {
        label,
        preset,
        row,
        edit: Edit::L2OverBatch,
        worlds: Worlds::Static,
        report,
    }
}

/// Every table experiment, in the order `bench-suite list` shows them.
pub static EXPERIMENTS: [Experiment; 10] = [
    Experiment {
        name: "ablation",
        description: "every difference between the report's text and its code, one at a time: switched back from the code-faithful best, and switched on from the text-literal preset",
        arms: Arms::Ablation,
        takes_base: false,
        layout: Layout::Ablation,
    },
    Experiment {
        name: "table1",
        description: "{replay, prop. replay} x {no history, average:4} x {without, with L2} (Table I)",
        arms: Arms::Listed(&[
            preset("replay-ah", "replay + a.h., w/o regularization", Pm(0.03, 0.10)),
            preset("replay-ah-l2", "replay + a.h., with regularization", Pm(0.50, 0.12)),
            preset("replay", "replay, w/o regularization", Pm(0.46, 0.14)),
            preset("replay-l2", "replay, with regularization", Pm(0.63, 0.16)),
            preset("prop", "prop. replay, w/o regularization", Pm(0.38, 0.16)),
            preset("prop-l2", "prop. replay, with regularization", Pm(0.72, 0.17)),
            preset("prop-ah", "prop. replay + a.h., w/o regularization", Pm(0.67, 0.15)),
            preset("best", "prop. replay + a.h., with regularization (best)", Pm(0.91, 0.12)),
        ]),
        takes_base: true,
        layout: Layout::Success,
    },
    Experiment {
        name: "table2",
        description: "action-history variants with prop. replay and L2 (Table II)",
        arms: Arms::Listed(&[
            preset("prop-l2", "no a.h.", Pm(0.72, 0.17)),
            preset("history-last-4", "last 4 actions", Pm(0.37, 0.09)),
            preset("history-last-32", "last 32 actions", Pm(0.70, 0.26)),
            preset("best", "average (granularity 4)", Pm(0.89, 0.12)),
            preset("history-average-32", "average (granularity 32)", Pm(0.89, 0.14)),
            preset("history-sum", "normed sum", Pm(0.90, 0.14)),
        ]),
        takes_base: true,
        layout: Layout::Success,
    },
    Experiment {
        name: "table3",
        description: "share of agents reaching the target from both area 1 and area 2 (Table III)",
        arms: Arms::Listed(&[
            preset("replay-l2", "replay", Percent(20.0)),
            preset("replay-ah-l2", "replay + a.h.", Percent(60.0)),
            preset("prop-l2", "prop. replay", Percent(35.0)),
            preset("best", "prop. replay + a.h.", Percent(100.0)),
        ]),
        takes_base: true,
        layout: Layout::BothAreas,
    },
    Experiment {
        name: "regularization",
        description: "L2 factor 1e-2 .. 1e-6 on the best agent (IV-B)",
        arms: Arms::Listed(&[
            best_with("l2-1e-2", "L2 1e-2", Edit::L2(1e-2), Text("worse than 1e-4")),
            best_with("l2-1e-3", "L2 1e-3", Edit::L2(1e-3), Text("worse than 1e-4")),
            best_with("best", "L2 1e-4", Edit::L2(1e-4), Text("best of the five")),
            best_with("l2-1e-5", "L2 1e-5", Edit::L2(1e-5), Text("worse than 1e-4")),
            best_with("l2-1e-6", "L2 1e-6", Edit::L2(1e-6), Text("worse than 1e-4")),
        ]),
        takes_base: true,
        layout: Layout::Success,
    },
    Experiment {
        name: "portion",
        description: "proportional replay portion 0.25, 0.5, 0.75 (IV-B)",
        arms: Arms::Listed(&[
            best_with("portion-0.25", "portion 0.25", Edit::Portion(0.25), Text("same performance")),
            best_with("best", "portion 0.5", Edit::Portion(0.5), Text("same performance")),
            best_with(
                "portion-0.75",
                "portion 0.75",
                Edit::Portion(0.75),
                Text("same performance, more overestimated Q-values"),
            ),
        ]),
        takes_base: true,
        layout: Layout::Success,
    },
    Experiment {
        name: "randomized",
        description: "train and test on random one-corner, rotated and multi-corner worlds, held-out test seeds (IV-D)",
        arms: Arms::Listed(&[
            fresh(
                "best@one-corner",
                "best",
                Kind::OneCorner,
                "best, one-corner (a new world every episode)",
                About(0.35),
            ),
            fresh(
                "best@rotated",
                "best",
                Kind::Rotated,
                "best, rotated (a new world every episode)",
                Text("one-corner worlds: about 0.35"),
            ),
            fresh(
                "best@multi-corner",
                "best",
                Kind::MultiCorner,
                "best, multi-corner (a new world every episode)",
                About(0.20),
            ),
            fresh(
                "large@multi-corner",
                "large",
                Kind::MultiCorner,
                "large, multi-corner (a new world every episode)",
                About(0.20),
            ),
        ]),
        takes_base: true,
        layout: Layout::Success,
    },
    Experiment {
        name: "variants",
        description: "Double DQN, error clipping, larger network (static world) and reward shaping (a), (b), (c) (one-corner worlds) (IV-D, V-C)",
        arms: Arms::Listed(&[
            preset("best", "best (reference)", Pm(0.91, 0.12)),
            preset("double-dqn", "Double DQN", Text("no better than best (V-C)")),
            preset("huber", "error clipping (Huber)", Text("no better than best (V-C)")),
            preset("large", "2 x 128 hidden units", Text("no better (IV-D)")),
            fresh(
                "best@one-corner",
                "best",
                Kind::OneCorner,
                "best, no shaping, one-corner worlds",
                About(0.35),
            ),
            fresh(
                "shaping-a@one-corner",
                "shaping-a",
                Kind::OneCorner,
                "(a) bonus on the path, one-corner worlds",
                Text("no difference to no shaping (IV-D)"),
            ),
            fresh(
                "shaping-b@one-corner",
                "shaping-b",
                Kind::OneCorner,
                "(b) view sum x factor, one-corner worlds",
                Text("no difference to no shaping (IV-D)"),
            ),
            fresh(
                "shaping-c@one-corner",
                "shaping-c",
                Kind::OneCorner,
                "(c) penalty for leaving / time-out, one-corner worlds",
                Text("no difference to no shaping (IV-D)"),
            ),
        ]),
        takes_base: true,
        layout: Layout::Success,
    },
    Experiment {
        name: "l2-form",
        description: "the L2 penalty as the squared norm (weight decay) or as the norm itself (II-D read literally), with uniform and proportional replay",
        arms: Arms::Listed(&[
            preset("replay-l2", "replay, L2 1e-4 × sum(w²)", Pm(0.63, 0.16)),
            preset("replay-l2-norm", "replay, L2 1e-4 × ‖w‖", Pm(0.63, 0.16)),
            preset("best", "prop. replay + a.h., L2 1e-4 × sum(w²)", Pm(0.91, 0.12)),
            preset("best-l2-norm", "prop. replay + a.h., L2 1e-4 × ‖w‖", Pm(0.91, 0.12)),
        ]),
        takes_base: true,
        layout: Layout::Success,
    },
    Experiment {
        name: "table3-batch-sum",
        description: "Table III with the L2 factor divided by the batch size: the balance of a TD loss summed over the minibatch (not II-A's mean) with 1e-4",
        arms: Arms::Listed(&[
            batch_sum("replay-l2-batch-sum", "replay-l2", "replay", Percent(20.0)),
            batch_sum("replay-ah-l2-batch-sum", "replay-ah-l2", "replay + a.h.", Percent(60.0)),
            batch_sum("prop-l2-batch-sum", "prop-l2", "prop. replay", Percent(35.0)),
            batch_sum("best-batch-sum", "best", "prop. replay + a.h.", Percent(100.0)),
        ]),
        takes_base: true,
        layout: Layout::BothAreas,
    },
];

/// The experiment called `name`, if any.
pub fn find(name: &str) -> Option<&'static Experiment> {
    EXPERIMENTS.iter().find(|e| e.name == name)
}

/// An arm as built: its label and row, config, training worlds and what the
/// report says about it.
struct ArmDef {
    /// Run folder name and row label.
    label: String,
    /// Row text in the table.
    row: String,
    /// The agent config.
    config: agent::Config,
    /// Training worlds.
    train: TrainWorlds,
    /// What the report says.
    reference: ReportNumbers,
}

/// The config of `preset` on `base` with `edit` applied.
fn edited(preset: &str, edit: Edit, base: Base) -> Result<agent::Config> {
    let mut c = agent::preset_on(preset, base)?;
    match edit {
        Edit::None => {}
        Edit::L2(l2) => c.loss.l2 = l2,
        Edit::Portion(p) => c.replay.portion = p,
        Edit::L2OverBatch => c.loss.l2 /= c.dqn.batch_size as f32,
    }
    Ok(c)
}

impl ArmSpec {
    fn build(&self, base: Base) -> Result<ArmDef> {
        Ok(ArmDef {
            label: self.label.into(),
            row: self.row.into(),
            config: edited(self.preset, self.edit, base)?,
            train: self.worlds.train(),
            reference: self.report,
        })
    }
}

/// One difference between the report's text and the code that produced its
/// numbers (`../shared/reference/original-code.md`): a config field, by its JSON
/// path, with the text's value and the code's.
pub struct Difference {
    /// Short name, used in arm labels.
    pub name: &'static str,
    /// What it is, for the table.
    pub what: &'static str,
    /// The field's path in the config's JSON.
    pub path: &'static [&'static str],
    /// The value the report's text gives (or implies).
    pub text: serde_json::Value,
    /// The value the code ran with.
    pub code: serde_json::Value,
}

/// Every config difference the ablation switches, in the order. (The
/// target's shape is a property of the world, not of the config: the ablation's
/// target arms train on Fig. 1 with a line target, [`TrainWorlds::StaticTarget`].)
pub fn differences() -> Vec<Difference> {
    use serde_json::json;
    let d = |name, what, path, text, code| Difference {
        name,
        what,
        path,
        text,
        code,
    };
    vec![
        d(
            "lr",
            "RMSProp learning rate",
            &["optimizer", "lr"],
            json!(1e-4),
            json!(1e-3),
        ),
        d(
            "eps-inside",
            "RMSProp epsilon inside the square root",
            &["optimizer", "eps_inside_sqrt"],
            json!(false),
            json!(true),
        ),
        d(
            "history-storage",
            "history stored with each transition (text) or the code's in-place array",
            &["history_storage"],
            json!("true"),
            json!("code"),
        ),
        d(
            "start-rule",
            "training starts: expansive over the map (text) or the code's box [15, 54]^2",
            &["env", "start_rule"],
            json!("expansive"),
            json!("code-box"),
        ),
        d(
            "out-of-bounds",
            "out of bounds at the map's edge (text) or leaving the box [4, 66]^2",
            &["env", "out_of_bounds"],
            json!("map-edge"),
            json!("code-box"),
        ),
        d(
            "truncation",
            "the step limit ends like a terminal state (text) or bootstraps",
            &["dqn", "truncation"],
            json!("terminal"),
            json!("bootstrap"),
        ),
        d(
            "observation",
            "observation 0, 0.5, 1 (ours) or level / image maximum (0, 0.588, 1)",
            &["env", "observation"],
            json!("halves"),
            json!("image-max"),
        ),
        d(
            "shrink-batches",
            "proportional batches always 32 (text) or short while a half holds fewer than 16",
            &["replay", "shrink_batches"],
            json!(false),
            json!(true),
        ),
        d(
            "learning-starts",
            "learning from environment step 1000 (text) or once 1000 transitions are filed",
            &["dqn", "learning_starts_count"],
            json!("env-steps"),
            json!("stored"),
        ),
    ]
}

/// `config` with the field at `path` set to `value` (through its JSON, so every
/// value is checked as a config file's would be).
pub fn with_field(
    config: &agent::Config,
    path: &[&str],
    value: &serde_json::Value,
) -> Result<agent::Config> {
    let mut v = serde_json::to_value(config)?;
    let (last, parents) = path.split_last().expect("a non-empty path");
    let mut at = &mut v;
    for p in parents {
        at = at
            .get_mut(*p)
            .ok_or_else(|| anyhow::anyhow!("config has no field {}", path.join(".")))?;
    }
    let obj = at
        .as_object_mut()
        .ok_or_else(|| anyhow::anyhow!("config field {} is not in an object", path.join(".")))?;
    if !obj.contains_key(*last) {
        bail!("config has no field {}", path.join("."));
    }
    obj.insert((*last).to_string(), value.clone());
    let c: agent::Config = serde_json::from_value(v)?;
    c.validate()?;
    Ok(c)
}

/// The ablation's arms: the code-faithful `best` and each difference switched
/// back to the text, then the text-literal `text` and each difference switched
/// to the code; and the sum rule of the normed-sum history (which `best` does
/// not use), as a pair from each base.
fn ablation() -> Result<Vec<ArmDef>> {
    // (base label, row, config, arm prefix, whose value a switch sets)
    let bases = [
        (
            "best",
            "code-faithful best",
            agent::preset("best")?,
            "code",
            "text",
        ),
        (
            "text",
            "text-literal (Table IV and the text)",
            agent::preset("text")?,
            "text",
            "code",
        ),
    ];
    let mut v = Vec::new();
    for (label, row, config, side, switched_to) in bases {
        v.push(ArmDef {
            label: label.into(),
            row: row.into(),
            config: config.clone(),
            train: TrainWorlds::Static,
            reference: Pm(0.91, 0.12),
        });
        let switch = if side == "code" { "minus" } else { "plus" };
        for d in differences() {
            let value = if switched_to == "text" {
                &d.text
            } else {
                &d.code
            };
            v.push(ArmDef {
                label: format!("ablation-{side}-{switch}-{}", d.name),
                row: format!(
                    "{label}, {} as the {switched_to} ({}: {value})",
                    d.name, d.what
                ),
                config: with_field(&config, d.path, value)?,
                train: TrainWorlds::Static,
                reference: Text("best: 0.91 ± 0.12"),
            });
        }
        // Fig. 1 and the code draw a plus; a line of 3 path pixels is a
        // reading of the text's "target pixels"
        v.push(ArmDef {
            label: format!("ablation-{side}-target-line"),
            row: format!("{label} on Fig. 1 with a line target (3 path pixels; Fig. 1 and the code: a plus of 5)"),
            config: config.clone(),
            train: TrainWorlds::StaticTarget {
                target: worldgen::TargetShape::Line,
            },
            reference: Text("best: 0.91 ± 0.12"),
        });
        for (history, rule) in [("normed-sum", "code"), ("sum", "text")] {
            v.push(ArmDef {
                label: format!("ablation-{side}-history-{history}"),
                row: format!("{label} with the {history} history (the {rule}'s sum rule)"),
                config: with_field(&config, &["history"], &serde_json::json!(history))?,
                train: TrainWorlds::Static,
                reference: Text("normed sum: 0.90 ± 0.14"),
            });
        }
    }
    Ok(v)
}

/// The arms of experiment `name` with its presets built on `base`.
fn defs(name: &str, base: Base) -> Result<Vec<ArmDef>> {
    let Some(experiment) = find(name) else {
        usage!(
            "unknown experiment '{name}'; use one of: {}",
            EXPERIMENTS
                .iter()
                .map(|e| e.name)
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    if !experiment.takes_base && base == Base::Text {
        usage!("the {name} holds both bases; run it without --base")
    }
    let v = match experiment.arms {
        Arms::Listed(specs) => specs
            .iter()
            .map(|s| s.build(base))
            .collect::<Result<Vec<_>>>()?,
        Arms::Ablation => ablation()?,
    };
    Ok(match base {
        Base::Code => v,
        Base::Text => v.into_iter().map(on_text).collect(),
    })
}

/// An arm of a table built on the text-literal base: its folder and label say
/// so (`best` is the preset `text`, the ablation's text base; `x` is `text-x`;
/// `best@k` is `text@k`).
fn on_text(mut d: ArmDef) -> ArmDef {
    if let Some(rest) = d.row.strip_prefix("best") {
        d.row = format!("text{rest}");
    }
    d.label = match d.label.split_once('@') {
        Some(("best", world)) => format!("text@{world}"),
        _ if d.label == "best" => "text".into(),
        _ => format!("text-{}", d.label),
    };
    d
}

/// One row of a table and its JSON.
#[derive(Serialize)]
struct ExperimentRow {
    arm: String,
    row: String,
    train: String,
    test_set: String,
    reference: ReportNumbers,
    seeds: usize,
    diverged: usize,
    success_mean: f64,
    success_std: f64,
    success_iqm: f64,
    success_iqm_lo: f64,
    success_iqm_hi: f64,
    steps_mean: Option<f64>,
    final_max_q_mean: f64,
    /// Table III: share of agents with success >= 0.5 on both `above` and `below`.
    both_areas: Option<f64>,
    above_mean: Option<f64>,
    below_mean: Option<f64>,
}

/// Table III and its variants: the share of agents reaching both areas is the value.
fn is_table3(name: &str) -> bool {
    find(name).is_some_and(|e| e.layout == Layout::BothAreas)
}

/// Learning curves drawn in one figure at most (a legend of more leaves too
/// little room for the chart).
const CURVES_PER_FIGURE: usize = 8;

/// Success threshold on each of `above` and `below` for Table III's "learned to
/// reach the target from area 1 and 2".
pub const BOTH_AREAS_THRESHOLD: f64 = 0.5;

/// Runs experiment `name` with its arms under `root`, its table presets built
/// on `base` (the code-faithful `best`, or the text-literal `text`: then the
/// arms' folders and the table's files carry `text`).
pub fn run(name: &str, base: Base, root: &Path, sweep: &SweepArgs) -> Result<()> {
    let defs = defs(name, base)?;
    let arms = make_arms(&defs, root, sweep.episodes)?;
    let report = execute(
        &arms,
        &sweep.seeds.list,
        sweep.shard,
        sweep.threads,
        sweep.quiet,
    )?;
    let recorded = Recorded {
        command: RecordedCommand {
            experiment: name.to_string(),
            base: base_name(base).to_string(),
            seeds: sweep.seeds.text.clone(),
            episodes: sweep.episodes,
            kind: None,
            variants: Vec::new(),
        },
        session: Session {
            ran: report.ran,
            skipped: report.skipped,
            elapsed_s: report.elapsed_s,
            threads: sweep.threads.unwrap_or_else(rayon::current_num_threads),
        },
    };
    let md = write_table(name, base, root, &defs, &report.arms, &recorded)?;
    out!("{md}");
    Ok(())
}

/// The arms of `defs` under `root` (run folders made where missing).
fn make_arms(defs: &[ArmDef], root: &Path, episodes: Option<u32>) -> Result<Vec<Arm>> {
    let mut arms = Vec::new();
    for d in defs {
        let mut config = d.config.clone();
        set_episodes(&mut config, episodes)?;
        let sets = default_sets(&d.train)?;
        arms.push(Arm::new(
            d.label.clone(),
            config,
            d.train.clone(),
            sets,
            arm_dir(root, d),
        )?);
    }
    Ok(arms)
}

fn arm_dir(root: &Path, d: &ArmDef) -> std::path::PathBuf {
    root.join(d.label.replace('@', "-on-"))
}

/// Redraws the table the command `recorded` wrote under `root` from the
/// stored seeds, without training: every arm folder must exist and hold every
/// seed of the command. Summaries already made in this redraw are taken from
/// `cache` (arms shared between tables). Returns the table's Markdown.
pub fn redraw(root: &Path, recorded: &Recorded, cache: &mut SummaryCache) -> Result<String> {
    let c = &recorded.command;
    let base = parse_recorded_base(c)?;
    let defs = defs(&c.experiment, base)?;
    let seeds = parse_seeds(&c.seeds)?;
    for d in &defs {
        check_complete(&arm_dir(root, d), &seeds)?;
    }
    let arms = make_arms(&defs, root, c.episodes)?;
    let mut summaries = Vec::new();
    for arm in &arms {
        summaries.push((arm, cache.summary(arm)?));
    }
    write_table(&c.experiment, base, root, &defs, &summaries, recorded)
}

fn parse_recorded_base(c: &RecordedCommand) -> Result<Base> {
    match base_from_name(&c.base) {
        Some(b) => Ok(b),
        None => bail!(
            "table of {}: unknown base '{}' (code or text)",
            c.experiment,
            c.base
        ),
    }
}

/// The arms' run folders of the table the command `recorded` wrote under `root`.
pub fn folders(root: &Path, recorded: &Recorded) -> Result<Vec<std::path::PathBuf>> {
    let c = &recorded.command;
    let defs = defs(&c.experiment, parse_recorded_base(c)?)?;
    Ok(defs.iter().map(|d| arm_dir(root, d)).collect())
}

/// `--episodes` of experiment `name` on `base` as its first arm's folder `dir`
/// records it: `None` when the arm trained its preset's own number.
pub fn stored_episodes(name: &str, base: &str, dir: &Path) -> Result<Option<u32>> {
    let base = base_from_name(base).unwrap_or(Base::Code);
    let defs = defs(name, base)?;
    let rc = read_run_config(dir)?;
    let own = defs
        .first()
        .map_or(rc.config.episodes, |d| d.config.episodes);
    Ok((rc.config.episodes != own).then_some(rc.config.episodes))
}

/// Writes a table's files (`STEM.md`, `STEM.json`, `STEM-scores.csv`,
/// `STEM.png`, `STEM-curves*.png`) from its arms' summaries and returns its
/// Markdown.
fn write_table(
    name: &str,
    base: Base,
    root: &Path,
    defs: &[ArmDef],
    arms: &[(&Arm, Summary)],
    recorded: &Recorded,
) -> Result<String> {
    let session = &recorded.session;
    let threads = session.threads;
    let mut rows = Vec::new();
    for ((arm, summary), d) in arms.iter().zip(defs) {
        rows.push(make_row(arm, summary, d)?);
    }
    let (stem, on) = match base {
        Base::Code => (name.to_string(), ""),
        Base::Text => (
            format!("{name}-text"),
            " (built on the text-literal `text`, not the code-faithful `best`)",
        ),
    };
    let mut md = format!(
        "### {stem}\n\n{}{on}\n\n",
        find(name).map_or("", |e| e.description)
    );
    let seeds: Vec<usize> = rows.iter().map(|r| r.seeds).collect();
    let episodes: Vec<u32> = arms.iter().map(|(a, _)| a.config.episodes).collect();
    let not_comparable = not_comparable(&seeds, &episodes);
    md += &not_comparable_line(not_comparable.as_deref());
    md += &table(name, &rows);
    let summed: f64 = arms.iter().map(|(_, s)| s.wall_s).sum();
    md += &format!(
        "\nSeeds {}; {} runs trained now in {:.0} s elapsed on {threads} threads ({} already done and reused); run time summed over all {} runs of the table: {:.0} s.\n",
        recorded.command.seeds,
        session.ran,
        session.elapsed_s,
        session.skipped,
        rows.iter().map(|r| r.seeds).sum::<usize>(),
        summed
    );
    write_file(&root.join(format!("{stem}.md")), md.as_bytes())?;
    write_json(
        &root.join(format!("{stem}.json")),
        &TableFile {
            command: recorded.command.clone(),
            session: recorded.session.clone(),
            not_comparable,
            rows: &rows,
        },
    )?;
    write_file(
        &root.join(format!("{stem}-scores.csv")),
        &crate::tidy::experiment_scores(arms.iter().map(|(a, _)| {
            let folder = a.dir.file_name().map(|f| f.to_string_lossy().into_owned());
            (folder.unwrap_or_else(|| a.label.clone()), a.dir.as_path())
        }))?,
    )?;
    let bars: Vec<plots::Bar> = rows
        .iter()
        .map(|r| {
            let (value, reference) = if is_table3(name) {
                (r.both_areas.unwrap_or(0.0), r.reference.value())
            } else {
                (r.success_mean, r.reference.value())
            };
            plots::Bar {
                label: r.row.clone(),
                value,
                lo: if is_table3(name) {
                    value
                } else {
                    (r.success_mean - r.success_std).max(0.0)
                },
                hi: if is_table3(name) {
                    value
                } else {
                    (r.success_mean + r.success_std).min(1.0)
                },
                reference,
            }
        })
        .collect();
    let y = if is_table3(name) {
        "share of agents reaching the target from both areas"
    } else {
        "success: mean over seeds"
    };
    let seeds_n = rows.iter().map(|r| r.seeds).max().unwrap_or(0);
    let error_label =
        format!("± std over {seeds_n} seeds (population std, as the report; cut at 0 and 1)");
    // the title promises the report's markers only where the report gives a value
    let has_reference = bars.iter().any(|b| b.reference.is_some());
    let title = if has_reference {
        format!("{stem}: ours (bars) and the report (markers)")
    } else {
        format!("{stem}: ours (the report gives no values, only words)")
    };
    plots::bar_chart(&title, y, &error_label, &bars)?.save(&root.join(format!("{stem}.png")))?;
    // every arm's learning curve on its first test set, at most CURVES_PER_FIGURE
    // arms a figure (NAME-curves.png, NAME-curves-2.png, ...)
    let series: Vec<plots::Series> = arms
        .iter()
        .zip(&rows)
        .map(|((_, s), r)| plots::Series {
            label: if r.row.chars().count() > 48 {
                r.arm.clone()
            } else {
                r.row.clone()
            },
            points: s
                .curve
                .iter()
                .filter(|c| c.set == r.test_set)
                .map(|c| (f64::from(c.episode), c.success_mean))
                .collect(),
            ..Default::default()
        })
        .collect();
    for (k, part) in series.chunks(CURVES_PER_FIGURE).enumerate() {
        if part.iter().all(|s| s.points.is_empty()) {
            continue;
        }
        let file = if k == 0 {
            format!("{stem}-curves.png")
        } else {
            format!("{stem}-curves-{}.png", k + 1)
        };
        plots::multi_line(
            &format!("{stem}: success during training (mean over seeds)"),
            "episode",
            "success",
            part,
            false,
            Some((0.0, 1.0)),
        )?
        .save(&root.join(file))?;
    }
    Ok(md)
}

/// Table III's columns over the seeds of the run in `dir`: the share of agents
/// with at least [`BOTH_AREAS_THRESHOLD`] success on both `above` and `below`,
/// and the mean success on each. A seed without one of those sets is an error
/// (it used to count as 0).
fn both_areas(seeds: &[SeedResult], dir: &Path) -> Result<(f64, f64, f64)> {
    if seeds.is_empty() {
        bail!("{} holds no seed results", dir.display());
    }
    let (mut n, mut a, mut b) = (0, 0.0, 0.0);
    for r in seeds {
        let area = |name: &str| {
            r.final_scores.get(name).map(|x| x.success).with_context(|| {
                format!(
                    "seed {} of {} has no final score on the test set {name}, which the both-areas column (Table III) needs; rerun it into a new --out",
                    r.seed,
                    dir.display()
                )
            })
        };
        let (sa, sb) = (area("above")?, area("below")?);
        a += sa;
        b += sb;
        if sa >= BOTH_AREAS_THRESHOLD && sb >= BOTH_AREAS_THRESHOLD {
            n += 1;
        }
    }
    let k = seeds.len() as f64;
    Ok((n as f64 / k, a / k, b / k))
}

fn make_row(arm: &Arm, s: &Summary, d: &ArmDef) -> Result<ExperimentRow> {
    let set_name = arm
        .sets
        .first()
        .map_or(String::new(), |s| s.set.name.clone());
    let t = s.sets.get(&set_name);
    let (both, above, below) = if arm.train.is_static() {
        let (both, above, below) = both_areas(&read_seeds(&arm.dir)?, &arm.dir)?;
        (Some(both), Some(above), Some(below))
    } else {
        (None, None, None)
    };
    Ok(ExperimentRow {
        arm: d.label.clone(),
        row: d.row.clone(),
        train: d.train.describe(),
        test_set: set_name,
        reference: d.reference,
        seeds: s.seeds.len(),
        diverged: s.diverged.len(),
        success_mean: t.map_or(f64::NAN, |t| t.success_mean),
        success_std: t.map_or(f64::NAN, |t| t.success_std),
        success_iqm: t.map_or(f64::NAN, |t| t.success_iqm),
        success_iqm_lo: t.map_or(f64::NAN, |t| t.success_iqm_lo),
        success_iqm_hi: t.map_or(f64::NAN, |t| t.success_iqm_hi),
        steps_mean: t.and_then(|t| t.steps_mean),
        final_max_q_mean: s.final_max_q_mean,
        both_areas: both,
        above_mean: above,
        below_mean: below,
    })
}

fn table(name: &str, rows: &[ExperimentRow]) -> String {
    let mut s = String::new();
    if is_table3(name) {
        s += &format!("| agent type | report | ours: agents with success >= {BOTH_AREAS_THRESHOLD} on both `above` and `below` | ours: mean success above / below | diverged |\n|---|---|---|---|---|\n");
        for r in rows {
            s += &format!(
                "| {} | {} | {:.0}% of {} | {:.2} / {:.2} | {} |\n",
                r.row,
                r.reference.show(),
                r.both_areas.unwrap_or(0.0) * 100.0,
                r.seeds,
                r.above_mean.unwrap_or(f64::NAN),
                r.below_mean.unwrap_or(f64::NAN),
                r.diverged
            );
        }
        return s;
    }
    if find(name).is_some_and(|e| e.layout == Layout::Ablation) {
        s += &format!("| configuration | report | `standard`: mean ± std | IQM [95% CI] | change against its base | agents with success >= {BOTH_AREAS_THRESHOLD} on both areas (Table III: 100%) | diverged |\n|---|---|---|---|---|---|---|\n");
        let mut base = f64::NAN;
        for r in rows {
            if r.arm == "best" || r.arm == "text" {
                base = r.success_mean;
            }
            let change = if r.arm == "best" || r.arm == "text" {
                "(base)".to_string()
            } else {
                format!("{:+.2}", r.success_mean - base)
            };
            s += &format!(
                "| {} | {} | {} | {} | {} | {:.0}% | {}/{} |\n",
                r.row,
                r.reference.show(),
                pm(r.success_mean, r.success_std),
                iqm_ci(r.success_iqm, r.success_iqm_lo, r.success_iqm_hi),
                change,
                r.both_areas.unwrap_or(f64::NAN) * 100.0,
                r.diverged,
                r.seeds
            );
        }
        return s;
    }
    s += "| configuration | test set | report | ours: mean ± std | ours: IQM [95% CI] | steps | final max abs Q | diverged |\n|---|---|---|---|---|---|---|---|\n";
    for r in rows {
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {:.2} | {}/{} |\n",
            r.row,
            r.test_set,
            r.reference.show(),
            pm(r.success_mean, r.success_std),
            iqm_ci(r.success_iqm, r.success_iqm_lo, r.success_iqm_hi),
            r.steps_mean.map_or("-".into(), |v| format!("{v:.1}")),
            r.final_max_q_mean,
            r.diverged,
            r.seeds
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seed with only `above` used to count as 0 on `below` in Table III.
    #[test]
    fn table3_refuses_a_seed_without_an_area_set() {
        use crate::results::{tests::seed, SetScore};
        let with = |r: &mut SeedResult, set: &str, success: f64| {
            let sc = SetScore {
                success,
                steps_success: None,
                steps_all: 10.0,
                starts: 10,
            };
            r.final_scores.insert(set.to_string(), sc);
        };
        let dir = Path::new("runs/x");
        let (mut a, mut b) = (seed(0, 0.5, None), seed(1, 0.5, None));
        with(&mut a, "above", 1.0);
        with(&mut a, "below", 0.9);
        with(&mut b, "above", 0.2);
        with(&mut b, "below", 1.0);
        let (both, above, below) = both_areas(&[a.clone(), b.clone()], dir).unwrap();
        assert_eq!((both, above, below), (0.5, 0.6, 0.95));
        b.final_scores.remove("below");
        let e = format!("{:#}", both_areas(&[a, b], dir).unwrap_err());
        assert!(
            e.contains("seed 1 of runs/x has no final score on the test set below"),
            "{e}"
        );
        assert!(both_areas(&[], dir).is_err());
    }

    /// Every (experiment, base) pair the command accepts.
    fn every_def() -> Vec<(&'static str, Base, Vec<ArmDef>)> {
        let mut v = Vec::new();
        for name in EXPERIMENTS.iter().map(|e| e.name) {
            for base in [Base::Code, Base::Text] {
                if name == "ablation" && base == Base::Text {
                    continue;
                }
                v.push((name, base, defs(name, base).unwrap()));
            }
        }
        v
    }

    #[test]
    fn every_experiment_has_arms_and_an_unknown_one_is_refused() {
        for (name, base, d) in every_def() {
            assert!(!d.is_empty(), "{name}");
            let mut labels: Vec<_> = d.iter().map(|a| &a.label).collect();
            labels.sort();
            labels.dedup();
            assert_eq!(
                labels.len(),
                d.len(),
                "{name} {base:?} has two arms with one folder"
            );
        }
        assert!(defs("table9", Base::Code).is_err());
        assert!(defs("ablation", Base::Text).is_err());
    }

    #[test]
    fn shared_arms_have_identical_configs() {
        // `best` appears in several experiments; its folder is shared, so the
        // config must be the same everywhere; so must `text`'s, the base of
        // the tables on the text (and of the ablation's text side)
        let best = agent::preset("best").unwrap();
        let text = agent::preset("text").unwrap();
        for (name, _, d) in every_def() {
            for a in d {
                let want = match a.label.as_str() {
                    "best" => &best,
                    "text" => &text,
                    _ => continue,
                };
                assert_eq!(&a.config, want, "{name}");
                assert_eq!(a.train, TrainWorlds::Static);
            }
        }
        assert_eq!(edited("best", Edit::L2(1e-4), Base::Code).unwrap(), best);
        assert_eq!(
            edited("best", Edit::Portion(0.5), Base::Code).unwrap(),
            best
        );
        assert_eq!(edited("best", Edit::L2(1e-4), Base::Text).unwrap(), text);
        // and so must every other folder that two experiments share, on
        // either base: no label of one base names a config of the other
        let mut seen: std::collections::BTreeMap<String, agent::Config> =
            std::collections::BTreeMap::new();
        for (name, base, d) in every_def() {
            for a in d {
                if base == Base::Text {
                    assert!(a.label.starts_with("text"), "{name}: {}", a.label);
                }
                if let Some(c) = seen.get(&a.label) {
                    assert_eq!(c, &a.config, "{name}: folder {} differs", a.label);
                }
                seen.insert(a.label.clone(), a.config.clone());
            }
        }
    }

    #[test]
    fn ablation_arms_differ_from_their_base_in_one_field_each() {
        let (code, text) = (
            agent::preset("best").unwrap(),
            agent::preset("text").unwrap(),
        );
        for d in differences() {
            // the two bases hold the code's and the text's value of every
            // difference: setting it changes nothing
            assert_eq!(
                with_field(&code, d.path, &d.code).unwrap(),
                code,
                "best: {}",
                d.name
            );
            assert_eq!(
                with_field(&text, d.path, &d.text).unwrap(),
                text,
                "text: {}",
                d.name
            );
            let back = with_field(&code, d.path, &d.text).unwrap();
            assert_ne!(back, code, "{}", d.name);
            assert_eq!(
                with_field(&back, d.path, &d.code).unwrap(),
                code,
                "{}",
                d.name
            );
        }
        assert!(with_field(&code, &["optimizer", "lr_typo"], &serde_json::json!(1)).is_err());
        assert!(with_field(&code, &["optimizer", "lr"], &serde_json::json!("fast")).is_err());
        let arms = defs("ablation", Base::Code).unwrap();
        assert_eq!(arms.len(), 2 * (1 + differences().len() + 1 + 2));
        // the target arms: their base's config on the line-target world
        for (label, base) in [("code", &code), ("text", &text)] {
            let a = arms
                .iter()
                .find(|a| a.label == format!("ablation-{label}-target-line"))
                .unwrap();
            assert_eq!(&a.config, base);
            assert_eq!(
                a.train,
                TrainWorlds::StaticTarget {
                    target: worldgen::TargetShape::Line
                }
            );
        }
    }

    #[test]
    fn batch_sum_arms_change_only_the_l2_factor() {
        for a in defs("table3-batch-sum", Base::Code).unwrap() {
            let base = a.label.strip_suffix("-batch-sum").unwrap();
            let mut want = agent::preset(base).unwrap();
            assert_eq!(want.loss.l2, 1e-4, "{base}");
            want.loss.l2 = 1e-4 / 32.0;
            assert_eq!(a.config, want, "{base}");
        }
    }

    /// The rows of the regularization and portion sweeps are written in the
    /// table; each must name the value its edit sets.
    #[test]
    fn sweep_rows_name_the_value_their_edit_sets() {
        let mut checked = 0;
        for e in &EXPERIMENTS {
            let Arms::Listed(specs) = e.arms else {
                continue;
            };
            for s in specs {
                let want = match s.edit {
                    Edit::L2(l2) => format!("L2 {l2:e}"),
                    Edit::Portion(p) => format!("portion {p}"),
                    Edit::None | Edit::L2OverBatch => continue,
                };
                assert_eq!(s.row, want, "{}: {}", e.name, s.label);
                checked += 1;
            }
        }
        assert_eq!(checked, 5 + 3);
    }

    /// An arm named `PRESET@KIND` trains its preset on fresh worlds of that
    /// kind, and any other arm on Fig. 1's world.
    #[test]
    fn arm_labels_name_their_preset_and_worlds() {
        for e in &EXPERIMENTS {
            let Arms::Listed(specs) = e.arms else {
                continue;
            };
            for s in specs {
                match s.label.split_once('@') {
                    Some((preset, kind)) => {
                        assert_eq!(s.preset, preset, "{}", s.label);
                        assert_eq!(
                            s.worlds,
                            Worlds::Fresh(kind.parse().unwrap()),
                            "{}",
                            s.label
                        );
                    }
                    None => assert_eq!(s.worlds, Worlds::Static, "{}", s.label),
                }
            }
        }
    }
}
