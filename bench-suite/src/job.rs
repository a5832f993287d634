//! One job: train one agent config with one seed, evaluate it on the arm's test
//! sets at checkpoints and at the end, and return a [`SeedResult`].

use crate::arm::{Arm, Scripted};
use crate::results::{CurvePoint, Example, SeedResult, SetScore, StartMap, TrainCurve};
use crate::sets::{train_world_set, LoadedSet, TRAIN_SET_WORLDS, TRAIN_WORLDS};
use crate::train_worlds::TrainWorlds;
use agent::{Evaluation, Evaluator, Event};
use anyhow::{Context, Result};
use std::collections::BTreeMap;
use std::time::Instant;
use worldgen::testset::{StartFilter, TestSet, WorldSource};
use worldgen::World;

/// Checkpoints of a run as (episodes trained, bytes).
pub type SavedCheckpoints = Vec<(u32, Vec<u8>)>;

/// Episodes per block of [`TrainCurve`].
pub const TRAIN_BLOCK: u32 = 10;

/// Trains and scores one seed of `arm`; `on_episodes(n)` is called as training
/// episodes finish (for progress; a diverged run reports its unplayed episodes at
/// the end).
///
/// Evaluation: at every checkpoint (`checkpoint_every` episodes) and at the end
/// (the last point of the curve),
/// every test set of the arm is run once with the config's `eval_epsilon`, the
/// evaluation seed being the run's seed, so every checkpoint sees the same draws.
/// Besides the result it returns the checkpoints as (episode, bytes) when the arm
/// saves them (every `checkpoint_every` episodes and the final network).
pub fn run_job(
    arm: &Arm,
    seed: u64,
    on_episodes: &(dyn Fn(u64) + Sync),
) -> Result<(SeedResult, SavedCheckpoints)> {
    if let Some(r) = arm.reference {
        let result = run_reference(arm, r, seed);
        on_episodes(u64::from(arm.config.episodes));
        return Ok((result?, Vec::new()));
    }
    let mut saved = Vec::new();
    let t0 = Instant::now();
    let config = &arm.config;
    let mut held = Vec::new();
    let worlds = arm.train.supply(seed, config.episodes, &mut held)?;
    let mut evaluators = arm
        .sets
        .iter()
        .map(|s| {
            Evaluator::new(&s.set, &s.worlds, config)
                .with_context(|| format!("test set {}", s.set.name))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut curve = Vec::new();
    let mut eval_error = None;
    let mut played = 0u64;
    let mut env_steps = 0u64;
    let result = agent::train_on(config, worlds.clone(), seed, None, |event| match event {
        Event::Episode(stats) => {
            played += 1;
            env_steps += u64::from(stats.steps);
            on_episodes(1);
        }
        Event::Checkpoint { checkpoint, .. } => {
            if arm.save_checkpoints {
                saved.push((checkpoint.episode, checkpoint.to_bytes()));
            }
            match evaluate_all(
                &mut evaluators,
                &checkpoint.network,
                config.eval_epsilon,
                seed,
            ) {
                Ok(evals) => curve.push(CurvePoint {
                    episode: checkpoint.episode,
                    env_steps: Some(env_steps),
                    sets: evals.iter().map(|e| (e.set.clone(), score(e))).collect(),
                }),
                Err(e) => {
                    eval_error.get_or_insert(e);
                }
            }
        }
    })
    .with_context(|| format!("{} seed {seed}", arm.label))?;
    if let Some(e) = eval_error {
        return Err(e.context(format!("{} seed {seed}: evaluation", arm.label)));
    }
    on_episodes(u64::from(config.episodes).saturating_sub(played));
    let finals = evaluate_all(
        &mut evaluators,
        &result.checkpoint.network,
        config.eval_epsilon,
        seed,
    )?;
    let mut final_scores: BTreeMap<String, SetScore> =
        finals.iter().map(|e| (e.set.clone(), score(e))).collect();
    let start_map = match every_start_set(&arm.train, seed)? {
        Some(set) => {
            let e = Evaluator::new(&set.set, &set.worlds, config)?.run(
                &result.checkpoint.network,
                config.eval_epsilon,
                seed,
            )?;
            Some(start_map_of(
                &set.set,
                &set.worlds[0],
                e.episodes.iter().map(|x| x.success),
            ))
        }
        None => None,
    };
    if arm.score_train_worlds && !arm.train.is_static() {
        // the first worlds of a fixed set; the last (most recently met) of fresh ones
        let n = worlds.count();
        let k = n.min(TRAIN_SET_WORLDS);
        let range = match arm.train {
            TrainWorlds::Fresh { .. } => n - k..n,
            _ => 0..k,
        };
        let pick: Vec<World> = range.map(|i| worlds.world(i)).collect();
        let set = train_world_set(&pick)?;
        let e = Evaluator::new(&set.set, &set.worlds, config)?.run(
            &result.checkpoint.network,
            config.eval_epsilon,
            seed,
        )?;
        final_scores.insert(TRAIN_WORLDS.into(), score(&e));
    }
    let trained = result.episodes.len() as u32;
    if curve
        .last()
        .is_none_or(|c: &CurvePoint| c.episode != trained)
    {
        curve.push(CurvePoint {
            episode: trained,
            env_steps: Some(env_steps),
            sets: final_scores.clone(),
        });
    }
    let final_max_q = finals
        .iter()
        .flat_map(|e| {
            e.episodes
                .iter()
                .flat_map(|ep| ep.q_values.iter().flatten())
        })
        .fold(0.0f64, |m, &q| m.max(f64::from(q.abs())));
    let example = pick_example(arm, &finals);
    let train = train_curve(&result.episodes);
    if arm.save_checkpoints
        && saved
            .last()
            .is_none_or(|(e, _)| *e != result.checkpoint.episode)
    {
        saved.push((result.checkpoint.episode, result.checkpoint.to_bytes()));
    }
    let r = SeedResult {
        seed,
        diverged: result.is_diverged(),
        diverged_at: result.is_diverged().then_some(result.episodes.len() as u32),
        episodes: result.episodes.len() as u32,
        env_steps: result.env_steps,
        learn_steps: result.learn_steps,
        wall_s: t0.elapsed().as_secs_f64(),
        final_max_q,
        final_scores,
        curve,
        train,
        example,
        start_map,
    };
    Ok((r, saved))
}

/// Scores a scripted reference policy on every test set: no training, no
/// exploration (the policy's own moves only), start `i` drawing from stream
/// `agent::rng::EVAL + i` of the seed, as every evaluated policy does.
fn run_reference(arm: &Arm, r: Scripted, seed: u64) -> Result<SeedResult> {
    let t0 = Instant::now();
    let score_set = |set: &LoadedSet| -> Result<Evaluation> {
        Ok(Evaluator::new(&set.set, &set.worlds, &arm.config)?.run_scripted(r, seed)?)
    };
    let mut final_scores = BTreeMap::new();
    let mut example = None;
    for s in arm.sets.iter() {
        let e = score_set(s).with_context(|| format!("{} on {}", arm.label, s.set.name))?;
        final_scores.insert(s.set.name.clone(), score(&e));
        if example.is_none() || s.set.name == "corner" {
            if let Some((i, e)) = e.episodes.iter().enumerate().find(|(_, e)| e.success) {
                example = Some(Example {
                    set: s.set.name.clone(),
                    world: s.set.worlds[s.set.starts[i].world].source.clone(),
                    start: i,
                    success: true,
                    path: e.path.iter().map(|&(x, y)| [x, y]).collect(),
                    q: Vec::new(),
                    actions: Vec::new(),
                });
            }
        }
    }
    let start_map = match every_start_set(&arm.train, seed)? {
        Some(set) => {
            let e = score_set(&set).with_context(|| format!("{} on every start", arm.label))?;
            Some(start_map_of(
                &set.set,
                &set.worlds[0],
                e.episodes.iter().map(|x| x.success),
            ))
        }
        None => None,
    };
    Ok(SeedResult {
        seed,
        diverged: false,
        diverged_at: None,
        episodes: 0,
        env_steps: 0,
        learn_steps: 0,
        wall_s: t0.elapsed().as_secs_f64(),
        final_max_q: 0.0,
        curve: vec![CurvePoint {
            episode: 0,
            env_steps: None,
            sets: final_scores.clone(),
        }],
        final_scores,
        train: TrainCurve::default(),
        example,
        start_map,
    })
}

/// Every valid start of the one training world of a static or PNG-file arm (the
/// start rule of III-B, row-major), or `None` for arms that train on many worlds.
fn every_start_set(train: &TrainWorlds, seed: u64) -> Result<Option<LoadedSet>> {
    let source = match train {
        TrainWorlds::Static | TrainWorlds::StaticTarget { .. } => {
            WorldSource::Spec(train.specs(seed, 1)[0].clone())
        }
        TrainWorlds::File { path, .. } => WorldSource::File(path.clone()),
        _ => return Ok(None),
    };
    let worlds = train.worlds(seed, 1)?;
    let set = TestSet::from_worlds(
        "every-start",
        "every valid start of the training world",
        vec![(source, worlds[0].clone())],
        StartFilter::Any,
        None,
    )?;
    Ok(Some(LoadedSet {
        set,
        worlds,
        sha256: String::new(),
    }))
}

fn start_map_of(set: &TestSet, world: &World, success: impl Iterator<Item = bool>) -> StartMap {
    StartMap::new(
        set.worlds[0].source.clone(),
        world.width(),
        world.height(),
        set.starts.iter().map(|s| s.point()).zip(success),
    )
}

fn evaluate_all(
    evaluators: &mut [Evaluator],
    network: &agent::Network,
    epsilon: f32,
    seed: u64,
) -> Result<Vec<Evaluation>> {
    evaluators
        .iter_mut()
        .map(|ev| ev.run(network, epsilon, seed).map_err(anyhow::Error::from))
        .collect()
}

fn score(e: &Evaluation) -> SetScore {
    SetScore::from_episodes(e.episodes.iter().map(|x| (x.success, x.steps)))
}

/// Fig. 5's episode: the first successful episode of the `corner` set (a path
/// around the corner, as Fig. 5a), else of the first set, else the first episode.
fn pick_example(arm: &Arm, finals: &[Evaluation]) -> Option<Example> {
    let order: Vec<usize> = (0..finals.len())
        .filter(|&i| finals[i].set == "corner")
        .chain(0..finals.len())
        .collect();
    let (si, ei) = order
        .iter()
        .find_map(|&i| {
            finals[i]
                .episodes
                .iter()
                .position(|e| e.success)
                .map(|j| (i, j))
        })
        .or_else(|| (!finals.is_empty() && !finals[0].episodes.is_empty()).then_some((0, 0)))?;
    let ep = &finals[si].episodes[ei];
    let set = &arm.sets[si].set;
    Some(Example {
        set: set.name.clone(),
        world: set.worlds[ep.world].source.clone(),
        start: ei,
        success: ep.success,
        path: ep.path.iter().map(|&(x, y)| [x, y]).collect(),
        q: ep.q_values.clone(),
        actions: ep.actions.iter().map(|a| a.index() as u8).collect(),
    })
}

fn train_curve(episodes: &[agent::EpisodeStats]) -> TrainCurve {
    let mut t = TrainCurve {
        block: TRAIN_BLOCK,
        ..TrainCurve::default()
    };
    for block in episodes.chunks(TRAIN_BLOCK as usize) {
        let k = block.len() as f64;
        t.success
            .push(block.iter().filter(|e| e.success).count() as f64 / k);
        t.steps
            .push(block.iter().map(|e| f64::from(e.steps)).sum::<f64>() / k);
        t.max_q.push(
            block
                .iter()
                .filter_map(|e| e.max_abs_q)
                .fold(0.0f64, |m, q| m.max(f64::from(q))),
        );
        // means over the block's learning steps (each episode's mean weighted
        // by its steps)
        let learn: u64 = block.iter().map(|e| u64::from(e.learn_steps)).sum();
        let weighted = |f: fn(&agent::EpisodeStats) -> Option<f32>| {
            (learn > 0).then(|| {
                block
                    .iter()
                    .filter_map(|e| f(e).map(|v| f64::from(v) * f64::from(e.learn_steps)))
                    .sum::<f64>()
                    / learn as f64
            })
        };
        t.loss.push(weighted(|e| e.loss_mean));
        t.td_abs.push(weighted(|e| e.td_abs_mean));
        t.learn_steps.push(learn);
    }
    t
}
