//! `bench-suite explain`: relevance maps (VI-A-2) along one episode of a
//! stored checkpoint.
//!
//! [`explain`] loads a run folder's checkpoint (`checkpoints/SEED-EPISODE.ckpt`,
//! written by `run --checkpoints`), the world the run's `config.json` names
//! ([`pick_world`]), plays one episode from the start with the network
//! ([`agent::NetworkPolicy`] through [`agent::run_episode`], greedy or
//! epsilon-greedy from stream [`agent::rng::EVAL`] of the seed, so it is the
//! evaluator's episode of a one-start set), and scores at every step the
//! relevance of each input for the Q-value of the action taken
//! ([`agent::relevance`]). The command (`commands.rs`) writes the result
//! ([`Explanation`]) as `explain.json` and its figure
//! ([`crate::explain_plot`]) as `explain.png` and `explain.svg`, after
//! computing both.

use crate::arm::read_run_config_file;
use crate::error::usage;
use crate::sets::LoadedSet;
use crate::train_worlds::TrainWorlds;
use agent::{Checkpoint, Network, NetworkPolicy, Policy, RelevanceMethod, StepRecord};
use anyhow::{bail, Context, Result};
use glam::IVec2;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use worldgen::task::{Action, Env, Outcome};
use worldgen::testset::GeneratedSize;
use worldgen::{TestSet, World, WorldParams};

/// The largest checkpoint file read (bytes); a checkpoint of `best` is about
/// 18 kB.
pub const MAX_CHECKPOINT_BYTES: u64 = 64 << 20;

/// What `explain` is asked: the options of the command line, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Request {
    /// The run folder.
    pub run: PathBuf,
    /// The start, in pixels.
    pub start: IVec2,
    /// The run seed.
    pub seed: u64,
    /// The checkpoint's episode; `None`: the seed's last.
    pub episode: Option<u32>,
    /// `--world`: an index into the held-out set, a PNG file, or `None`.
    pub world: Option<String>,
    /// The relevance method.
    pub method: RelevanceMethod,
    /// Explain `Q(s, a) - Q(s, b)`, `b` the best other action, instead of
    /// `Q(s, a)`.
    pub contrast: bool,
    /// LRP's epsilon (used by `lrp-epsilon` only).
    pub lrp_epsilon: f64,
    /// Exploration probability while playing (0: greedy).
    pub eval_epsilon: f32,
    /// The first step drawn.
    pub first: u32,
    /// How many steps are drawn.
    pub steps: u32,
}

/// One episode explained: what `explain.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Explanation {
    /// The run folder, as given.
    pub run: String,
    /// The run's agent label.
    pub agent: String,
    /// The checkpoint file, relative to the run folder.
    pub checkpoint: String,
    /// Its run seed.
    pub seed: u64,
    /// Its training episode.
    pub episode: u32,
    /// The world: the run's, `heldout-set NAME world I`, or a file.
    pub world: String,
    /// The world's sha256 ([`World::sha256`]).
    pub world_sha256: String,
    /// The world's width and height, in pixels.
    pub world_size: [u32; 2],
    /// The start `[x, y]`.
    pub start: [i32; 2],
    /// The view's side, in pixels.
    pub view: u32,
    /// How many memory features follow the view in the input: the history's
    /// (rows of 4: up, down, left, right; row 0 the most recent), then the
    /// visit trace's (`view * view`, when the config has one).
    pub history_features: usize,
    /// The visit trace's features (0 without a trace).
    pub trace_features: usize,
    /// The relevance method (`grad-input`, `lrp-epsilon`, `gradient`).
    pub method: String,
    /// LRP's epsilon, for `lrp-epsilon`.
    pub lrp_epsilon: Option<f64>,
    /// The relevances are of `Q(s, a) - Q(s, b)`, `b` each step's best other
    /// action (`versus`), not of `Q(s, a)`.
    #[serde(default)]
    pub contrast: bool,
    /// The exploration probability the episode was played with (0: greedy).
    pub eval_epsilon: f32,
    /// How the episode ended: `target`, `out-of-bounds` or `time-limit`.
    pub outcome: String,
    /// The position `[x, y]` after the last step (one step off the map when
    /// the episode left it).
    pub end: [i32; 2],
    /// Every step, in order.
    pub steps: Vec<ExplainedStep>,
}

/// One step of an explained episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ExplainedStep {
    /// The step's index, from 0.
    pub t: u32,
    /// The position `[x, y]` the action was chosen at.
    pub position: [i32; 2],
    /// The action taken: `up`, `down`, `left` or `right`.
    pub action: String,
    /// The action was the greedy one (highest Q, first on ties); false when
    /// exploring chose another.
    pub greedy: bool,
    /// With `contrast`, the action weighed against: the best of the others
    /// (highest Q, first on ties).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub versus: Option<String>,
    /// The network's Q-values (up, down, left, right), f32.
    pub q: [f32; 4],
    /// The network input: the view (row-major, y down), then the memory
    /// features.
    pub input: Vec<f32>,
    /// The relevance of every input for the Q-value of the action taken
    /// (with `contrast`: for its difference to `versus`'s), in the input's
    /// order.
    pub relevance: Vec<f64>,
    /// The sum of `relevance`.
    pub relevance_sum: f64,
    /// The value explained, `Q(s, a)` (with `contrast`: `Q(s, a) - Q(s,
    /// b)`), by the f64 forward pass the relevances come from (equal to `q`'s
    /// to rounding).
    pub q_explained: f64,
}

/// The lowercase name of an action.
pub fn action_name(a: Action) -> &'static str {
    ["up", "down", "left", "right"][a.index()]
}

/// The name of an outcome as `explain.json` writes it.
fn outcome_name(o: Outcome) -> &'static str {
    match o {
        Outcome::Running => "running",
        Outcome::Target => "target",
        Outcome::OutOfBounds => "out-of-bounds",
        Outcome::TimeLimit => "time-limit",
    }
}

/// The explanation of `req` and its world, touching no file but those read.
/// Errors, each one message: no run folder or `config.json`, a reference
/// policy's run, no checkpoint of the seed (or episode), a recurrent
/// network, a `--world` that does not fit the run, a start off the map or
/// not valid, and `req.first` at or past the episode's end (nothing to
/// draw).
pub fn explain(req: &Request) -> Result<(Explanation, World)> {
    let run = &req.run;
    if !run.is_dir() {
        bail!("{}: no such run folder", run.display());
    }
    let config_path = run.join("config.json");
    let Some(rc) = read_run_config_file(&config_path.to_string_lossy())? else {
        bail!(
            "{}: not a run folder (no config.json of `bench-suite run`)",
            run.display()
        );
    };
    if let Some(r) = rc.reference {
        bail!(
            "{}: a run of the reference policy {}, which has no network to explain",
            run.display(),
            r.name()
        );
    }
    let (file, ckpt) = load_checkpoint(run, req.seed, req.episode)?;
    if ckpt.config != rc.config {
        bail!(
            "{}: its config differs from the run's config.json; the checkpoint is not of this run",
            file
        );
    }
    let network = &ckpt.network;
    if let Network::Recurrent(_) = network {
        usage!(
            "the run's network is recurrent (a GRU); relevance maps cover the MLP only, whose Q-values depend on the current input alone"
        );
    }
    let config = &ckpt.config;
    let (world, world_name) = pick_world(&rc.train, req.world.as_deref(), req.seed)?;
    let start = req.start;
    let view = config.env.view;
    if !world.contains(start) {
        usage!(
            "--start {},{} is off the {} x {} map (x in 0..{}, y in 0..{})",
            start.x,
            start.y,
            world.width(),
            world.height(),
            world.width(),
            world.height()
        );
    }
    if !worldgen::is_valid_start(&world, start, view) {
        usage!(
            "--start {},{} is not a valid start: its {view} x {view} view must show a path pixel and no target pixel (III-B)",
            start.x,
            start.y
        );
    }
    let mut env = Env::new(&world, config.env)?;
    let rng = agent::rng::stream(req.seed, agent::rng::EVAL);
    let mut policy = Recorder {
        inner: NetworkPolicy::new(network, config, req.eval_epsilon, rng)?,
        inputs: Vec::new(),
    };
    let mut track = Track::default();
    let mut ret = 0.0;
    let episode = agent::run_episode(&mut policy, &mut env, start, &mut track, &mut ret)?;
    let mut steps = Vec::with_capacity(track.actions.len());
    let mut position = start;
    for (t, ((&action, &q), input)) in track
        .actions
        .iter()
        .zip(&track.q)
        .zip(&policy.inputs)
        .enumerate()
    {
        let a = action.index();
        let (r, versus) = if req.contrast {
            let b = best_other(&q, a);
            let r = agent::relevance_contrast(network, input, a, b, req.method, req.lrp_epsilon)?;
            (r, Some(action_name(Action::from_index(b)).to_string()))
        } else {
            let r = agent::relevance(network, input, a, req.method, req.lrp_epsilon)?;
            (r, None)
        };
        steps.push(ExplainedStep {
            t: t as u32,
            position: [position.x, position.y],
            action: action_name(action).to_string(),
            greedy: agent::argmax(&q) == a,
            versus,
            q,
            input: input.clone(),
            relevance_sum: r.total(),
            q_explained: r.explained(),
            relevance: r.scores,
        });
        position = track.positions[t];
    }
    let n = steps.len();
    if req.first as usize >= n {
        usage!(
            "--first {}: the episode has {n} steps (0..{n}); draw from an earlier step",
            req.first
        );
    }
    let history_features = config.history.features();
    let explanation = Explanation {
        run: run.display().to_string(),
        agent: rc.agent.clone(),
        checkpoint: format!("checkpoints/{file}"),
        seed: ckpt.seed,
        episode: ckpt.episode,
        world: world_name,
        world_sha256: world.sha256(),
        world_size: [world.width(), world.height()],
        start: [start.x, start.y],
        view,
        history_features,
        trace_features: config.memory_len() - history_features,
        method: req.method.to_string(),
        lrp_epsilon: (req.method == RelevanceMethod::LrpEpsilon).then_some(req.lrp_epsilon),
        contrast: req.contrast,
        eval_epsilon: req.eval_epsilon,
        outcome: outcome_name(episode.outcome).to_string(),
        end: [position.x, position.y],
        steps,
    };
    Ok((explanation, world))
}

/// The action of highest Q other than `a` (the first on ties).
pub fn best_other(q: &[f32; 4], a: usize) -> usize {
    (0..q.len())
        .filter(|&b| b != a)
        .fold(None, |best: Option<usize>, b| match best {
            Some(k) if q[k] >= q[b] => Some(k),
            _ => Some(b),
        })
        .expect("four actions")
}

/// The checkpoint of run seed `seed` at `episode` (default: its last) in
/// `run/checkpoints/`, with its file name.
fn load_checkpoint(run: &Path, seed: u64, episode: Option<u32>) -> Result<(String, Checkpoint)> {
    let dir = run.join("checkpoints");
    let rerun = || {
        format!(
            "train it again with checkpoints: bench-suite run --agent {}/config.json --seeds {seed}..{} --checkpoints --out NEW_DIR",
            run.display(),
            seed + 1
        )
    };
    let mut episodes: Vec<u32> = Vec::new();
    if dir.is_dir() {
        let entries =
            std::fs::read_dir(&dir).with_context(|| format!("cannot read {}", dir.display()))?;
        for entry in entries {
            let name = entry
                .with_context(|| format!("cannot read {}", dir.display()))?
                .file_name();
            let name = name.to_string_lossy();
            if let Some((s, e)) = name
                .strip_suffix(".ckpt")
                .and_then(|stem| stem.split_once('-'))
            {
                if s.parse() == Ok(seed) {
                    if let Ok(e) = e.parse::<u32>() {
                        episodes.push(e);
                    }
                }
            }
        }
    }
    episodes.sort_unstable();
    let Some(&last) = episodes.last() else {
        bail!(
            "{} has no checkpoint of seed {seed} (the run was made without --checkpoints?); {}",
            dir.display(),
            rerun()
        );
    };
    let episode = episode.unwrap_or(last);
    if !episodes.contains(&episode) {
        let list: Vec<String> = episodes.iter().map(u32::to_string).collect();
        usage!(
            "--episode {episode}: seed {seed} has checkpoints at episodes {} only",
            list.join(", ")
        );
    }
    let file = format!("{seed}-{episode}.ckpt");
    let path = dir.join(&file);
    let bytes = worldgen::read_capped(&path, MAX_CHECKPOINT_BYTES, "a checkpoint")?;
    let ckpt =
        Checkpoint::from_bytes(&bytes).with_context(|| format!("checkpoint {}", path.display()))?;
    if ckpt.seed != seed || ckpt.episode != episode {
        bail!(
            "checkpoint {} holds seed {} episode {}, not what its name says",
            path.display(),
            ckpt.seed,
            ckpt.episode
        );
    }
    Ok((file, ckpt))
}

/// The world of `--world` for a run on `train` (run seed `seed`), with its
/// description: a run's one world by default; for random worlds, world I of
/// the kind's held-out set; or a PNG file.
pub fn pick_world(train: &TrainWorlds, world: Option<&str>, seed: u64) -> Result<(World, String)> {
    match world {
        Some(f) if f.ends_with(".png") => {
            let w = World::read_png(Path::new(f), None).with_context(|| format!("--world {f}"))?;
            Ok((w, f.to_string()))
        }
        Some(i) => {
            let Some(set) = train.heldout_set() else {
                usage!(
                    "--world {i}: this run trains on {}; leave out --world (or give a FILE.png)",
                    train.describe()
                );
            };
            let Ok(index) = i.trim().parse::<usize>() else {
                usage!("--world '{i}': use a world index of the held-out set {set} or a FILE.png");
            };
            let loaded = LoadedSet::new(TestSet::builtin(
                &set,
                GeneratedSize::default(),
                &WorldParams::default(),
            )?)?;
            let n = loaded.worlds.len();
            let Some(w) = loaded.worlds.into_iter().nth(index) else {
                usage!("--world {index}: the held-out set {set} has worlds 0..{n}");
            };
            Ok((w, format!("held-out set {set}, world {index}")))
        }
        None if train.heldout_set().is_some() => {
            let set = train.heldout_set().unwrap_or_default();
            usage!(
                "this run trains on {}: pass --world I (world I of the held-out set {set}) or --world FILE.png",
                train.describe()
            )
        }
        None => {
            let w = train.worlds(seed, 1)?.remove(0);
            Ok((w, train.describe()))
        }
    }
}

/// A [`NetworkPolicy`] that keeps the input of every action it chooses.
struct Recorder<'n> {
    inner: NetworkPolicy<'n>,
    inputs: Vec<Vec<f32>>,
}

impl Policy for Recorder<'_> {
    fn begin_episode(&mut self, obs: &[f32]) -> Result<Action, agent::Error> {
        let a = self.inner.begin_episode(obs)?;
        self.inputs.push(self.inner.last_input().to_vec());
        Ok(a)
    }
    fn step(&mut self, reward: f32, obs: &[f32]) -> Result<Action, agent::Error> {
        let a = self.inner.step(reward, obs)?;
        self.inputs.push(self.inner.last_input().to_vec());
        Ok(a)
    }
    fn end_episode(
        &mut self,
        reward: f32,
        obs: &[f32],
        end: agent::EpisodeEnd,
    ) -> Result<(), agent::Error> {
        self.inner.end_episode(reward, obs, end)
    }
    fn last_q_values(&self) -> Option<[f32; 4]> {
        self.inner.last_q_values()
    }
}

/// Every step's action, Q-values and the position after it.
#[derive(Default)]
struct Track {
    actions: Vec<Action>,
    q: Vec<[f32; 4]>,
    positions: Vec<IVec2>,
}

impl StepRecord for Track {
    fn record(&mut self, action: Action, q: Option<[f32; 4]>, position: IVec2) {
        self.actions.push(action);
        self.q.push(q.unwrap_or([f32::NAN; 4]));
        self.positions.push(position);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_best_other_action_is_the_highest_q_but_the_taken_first_on_ties() {
        let check = |q: [f32; 4], a: usize, expected: usize| {
            assert_eq!(best_other(&q, a), expected, "{q:?} without {a}");
        };
        check([0.1, 0.5, 0.3, 0.2], 1, 2);
        check([0.1, 0.5, 0.3, 0.2], 2, 1);
        check([0.4, 0.4, 0.4, 0.4], 0, 1);
        check([0.4, 0.4, 0.4, 0.4], 1, 0);
        check([0.1, 0.2, 0.3, 0.9], 3, 2);
    }
}
