//! Scoring a policy on a test set with the bench-suite's rules.
//!
//! * A reference policy (`"random"`, `"oracle"`, `"follow"`, `"guided"`, `"shortcut"`, `"frontier"`, `"frontier-sweep"`, `"planner"`, `"planner-sweep"`) is scored exactly
//!   as `bench-suite run --agent NAME` scores it: `agent::Evaluator::run_scripted`
//!   under the given rules, start `i` drawing from stream `2^32 + i` of the seed
//!   (the rule of every evaluated policy), no exploration.
//! * A Python callable is scored as bench-suite scores a trained agent
//!   (`agent::Evaluator`): start `i` draws from stream `2^32 + i` of the seed;
//!   each step the policy is asked for an action, then with probability
//!   `epsilon` a uniformly random action replaces it (`random::<f32>() <
//!   epsilon`, then `random_range(0..4)`, as the agent's evaluator draws). The
//!   history, visit trace and seen map in its observation follow the actions
//!   taken (and the views seen, for the seen map), as `agent::Evaluator`
//!   keeps them.
//!
//! [`summarize`] gives the bench-suite's statistics over seeds: the same code,
//! [`pathsearch_stats::SetSummary::from_scores`].

use crate::core::{action, outcome_code};
use crate::data::LoadedSet;
use crate::env::{extract_action, observation, observation_batch, Layout};
use crate::error::{Error, Result};
use crate::options::{agent_config, env_config, from_json, py_to_json, seen_map_config};
use agent::scripted::Scripted;
use agent::ActionHistory;
use numpy::PyReadonlyArray1;
use pathsearch_stats::{SetScore, SetSummary};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use worldgen::task::{Action, Env, EnvConfig, Outcome};

/// The options of an evaluation, as Python passes them.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EvalOptions {
    /// The policy's action history: `none` (default), `last:N`, `sum`,
    /// `normed-sum` or `average:N`.
    #[serde(default = "none")]
    history: String,
    /// The visit-trace channel in the policy's observation.
    #[serde(default)]
    visit_trace: bool,
    /// The seen map in the policy's observation: `None` or the fields of
    /// `agent::SeenMapConfig`.
    #[serde(default)]
    seen_map: Option<serde_json::Value>,
    /// Fields of `worldgen::task::EnvConfig`, each defaulting to the Rust default.
    #[serde(default = "empty")]
    rules: serde_json::Value,
}

fn none() -> String {
    "none".into()
}

fn empty() -> serde_json::Value {
    serde_json::Value::Object(serde_json::Map::new())
}

/// One start, played once.
struct Episode {
    success: bool,
    steps: u32,
    outcome: Outcome,
}

/// A reference policy by name.
fn reference(name: &str) -> Option<Scripted> {
    Scripted::from_name(name)
}

/// The state of one start being played by a Python policy.
struct PolicyLane {
    env: Env,
    memory: ActionHistory,
    rng: ChaCha8Rng,
    done: Option<Episode>,
}

/// Asks a Python policy for its action on `obs`.
fn ask(policy: &Bound<'_, PyAny>, obs: Bound<'_, PyAny>) -> Result<Action> {
    let a = policy.call1((obs,))?;
    extract_action(&a)
        .and_then(action)
        .map_err(|e| Error::arg(format!("the policy returned an unusable action: {e}")))
}

/// Actions of a batched Python policy for `n` observations.
fn ask_batch(policy: &Bound<'_, PyAny>, obs: Bound<'_, PyAny>, n: usize) -> Result<Vec<Action>> {
    let out = policy.call1((obs,))?;
    let raw: Vec<i64> = if let Ok(a) = out.extract::<PyReadonlyArray1<'_, i64>>() {
        a.as_array().to_vec()
    } else {
        out.extract::<Vec<i64>>().map_err(|_| {
            Error::arg("a batched policy must return a sequence or 1-d integer array of actions")
        })?
    };
    if raw.len() != n {
        return Err(Error::arg(format!(
            "the batched policy returned {} actions for {n} observations",
            raw.len()
        )));
    }
    raw.into_iter()
        .map(|a| {
            action(a)
                .map_err(|e| Error::arg(format!("the policy returned an unusable action: {e}")))
        })
        .collect()
}

/// The info handed to a policy's `reset`.
fn start_info<'py>(py: Python<'py>, set: &LoadedSet, k: usize) -> PyResult<Bound<'py, PyDict>> {
    let st = &set.set.starts[k];
    let d = PyDict::new(py);
    d.set_item(intern!(py, "start"), k)?;
    d.set_item(intern!(py, "world"), st.world)?;
    d.set_item(intern!(py, "position"), (st.x, st.y))?;
    d.set_item(intern!(py, "distance"), st.distance)?;
    let seed = match &set.set.worlds[st.world].source {
        worldgen::testset::WorldSource::Spec(s) => Some(s.seed()),
        worldgen::testset::WorldSource::File(_) => None,
    };
    d.set_item(intern!(py, "world_seed"), seed)?;
    Ok(d)
}

/// Plays every start of `set` once with a Python policy.
#[allow(clippy::too_many_arguments)]
fn play_python(
    py: Python<'_>,
    policy: &Bound<'_, PyAny>,
    set: &LoadedSet,
    config: EnvConfig,
    memory: &ActionHistory,
    layout: Layout,
    epsilon: f32,
    seed: u64,
    batched: bool,
) -> Result<Vec<Episode>> {
    let envs = set
        .worlds
        .iter()
        .map(|w| Env::new(w, config))
        .collect::<std::result::Result<Vec<_>, _>>()?;
    let reset = policy
        .getattr_opt(intern!(py, "reset"))?
        .filter(|r| r.is_callable());
    let lane = |i: usize| -> Result<PolicyLane> {
        let st = &set.set.starts[i];
        let mut env = envs[st.world].clone();
        env.reset(st.point())?;
        let mut m = memory.clone();
        m.reset();
        m.see(env.observation());
        Ok(PolicyLane {
            env,
            memory: m,
            rng: agent::rng::stream(seed, agent::rng::EVAL + i as u64),
            done: None,
        })
    };
    let n = set.set.starts.len();
    let act = |lane: &mut PolicyLane, chosen: Action| {
        let explore = lane.rng.random::<f32>() < epsilon;
        let a = if explore {
            Action::from_index(lane.rng.random_range(0..Action::COUNT))
        } else {
            chosen
        };
        lane.memory.push(a);
        let s = lane.env.step(a);
        lane.memory.see(lane.env.observation());
        if s.done() {
            lane.done = Some(Episode {
                success: s.outcome == Outcome::Target,
                steps: lane.env.steps(),
                outcome: s.outcome,
            });
        }
    };
    if batched {
        // every start advances together, as agent::Evaluator runs them
        let mut lanes = (0..n).map(lane).collect::<Result<Vec<_>>>()?;
        if let Some(r) = &reset {
            let infos = PyList::empty(py);
            for k in 0..n {
                infos.append(start_info(py, set, k)?)?;
            }
            r.call1((infos,))?;
        }
        let mut running: Vec<usize> = (0..n).collect();
        let (mut views, mut hist, mut trace, mut seen) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let ms = layout.seen_map_start();
        while !running.is_empty() {
            views.clear();
            hist.clear();
            trace.clear();
            seen.clear();
            for &i in &running {
                let l = &lanes[i];
                views.extend_from_slice(l.env.observation());
                let f = l.memory.features();
                hist.extend_from_slice(&f[..layout.history]);
                trace.extend_from_slice(&f[layout.history..ms]);
                seen.extend_from_slice(&f[ms..ms + layout.seen_map_len()]);
            }
            let obs = observation_batch(py, layout, running.len(), &views, &hist, &trace, &seen)?;
            let actions = ask_batch(policy, obs, running.len())?;
            for (&i, a) in running.iter().zip(actions) {
                act(&mut lanes[i], a);
            }
            running.retain(|&i| lanes[i].done.is_none());
        }
        Ok(lanes
            .into_iter()
            .map(|l| l.done.expect("every lane finished"))
            .collect())
    } else {
        // one start after the other, each with its own stream: the same episodes
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let mut l = lane(k)?;
            if let Some(r) = &reset {
                r.call1((start_info(py, set, k)?,))?;
            }
            while l.done.is_none() {
                let obs = observation(py, layout, l.env.observation(), l.memory.features())?;
                let a = ask(policy, obs)?;
                act(&mut l, a);
            }
            out.push(l.done.expect("the loop ran to the end"));
        }
        Ok(out)
    }
}

/// Plays every start of `set` once with the reference policy `kind`, as
/// bench-suite does.
fn play_reference(
    kind: Scripted,
    set: &LoadedSet,
    config: EnvConfig,
    seed: u64,
) -> Result<Vec<Episode>> {
    let config = agent::Config {
        env: config,
        ..agent::Config::default()
    };
    let e = agent::Evaluator::new(&set.set, &set.worlds, &config)?.run_scripted(kind, seed)?;
    Ok(e.episodes
        .into_iter()
        .map(|e| Episode {
            success: e.success,
            steps: e.steps,
            outcome: e.outcome,
        })
        .collect())
}

/// Scores `policy` (a Python callable, or the name of a reference policy) on
/// every start of `testset` once with evaluation seed `seed`. Returns a dict of
/// the seed's score (`success`, `steps_success`, `steps_all`, `starts`) and the
/// episodes (`successes`, `steps`, `outcomes` as arrays, in start order).
#[pyfunction]
#[pyo3(signature = (policy, testset, epsilon, seed, options, batched=false))]
pub fn score<'py>(
    py: Python<'py>,
    policy: &Bound<'py, PyAny>,
    testset: &LoadedSet,
    epsilon: f64,
    seed: u64,
    options: &Bound<'py, PyDict>,
    batched: bool,
) -> PyResult<Bound<'py, PyDict>> {
    if !(0.0..=1.0).contains(&epsilon) {
        return Err(Error::arg(format!("epsilon {epsilon} must be in [0, 1]")).into());
    }
    let o: EvalOptions = from_json(py_to_json(options.as_any(), "options")?, "options")?;
    let config = env_config(o.rules)?;
    if config.view != testset.set.view {
        return Err(Error::arg(format!(
            "the test set {} is for view {}, the rules use view {}",
            testset.set.name, testset.set.view, config.view
        ))
        .into());
    }
    let episodes = if let Ok(name) = policy.cast::<PyString>() {
        let name = name.to_cow()?;
        let name: &str = &name;
        let make = reference(name).ok_or_else(|| {
            Error::arg(format!(
                "unknown reference policy '{name}': use random, oracle, follow, guided, shortcut, frontier, frontier-sweep, planner or planner-sweep, or pass a callable"
            ))
        })?;
        if epsilon != 0.0 {
            return Err(Error::arg(format!(
                "bench-suite scores the reference policy '{name}' without exploration: pass epsilon=0"
            ))
            .into());
        }
        if o.history != "none"
            || o.visit_trace
            || !matches!(o.seen_map, None | Some(serde_json::Value::Null))
        {
            return Err(Error::arg(
                "reference policies see the view only: history, visit_trace and seen_map do not apply",
            )
            .into());
        }
        play_reference(make, testset, config, seed)?
    } else {
        if !policy.is_callable() {
            return Err(Error::arg(
                "policy must be a callable (observation -> action) or the name of a reference policy",
            )
            .into());
        }
        let seen_map = seen_map_config(o.seen_map)?;
        let agent = agent_config(&o.history, o.visit_trace, seen_map, config, 0)?;
        let memory = ActionHistory::for_config(&agent);
        let layout = Layout::of_agent(&agent);
        play_python(
            py,
            policy,
            testset,
            config,
            &memory,
            layout,
            epsilon as f32,
            seed,
            batched,
        )?
    };
    let s = SetScore::from_episodes(episodes.iter().map(|e| (e.success, e.steps)));
    let d = PyDict::new(py);
    d.set_item("seed", seed)?;
    d.set_item("success", s.success)?;
    d.set_item("steps_success", s.steps_success)?;
    d.set_item("steps_all", s.steps_all)?;
    d.set_item("starts", s.starts)?;
    let n = episodes.len();
    let ok: Vec<bool> = episodes.iter().map(|e| e.success).collect();
    let steps: Vec<i64> = episodes.iter().map(|e| i64::from(e.steps)).collect();
    let outcomes: Vec<i8> = episodes.iter().map(|e| outcome_code(e.outcome)).collect();
    d.set_item("successes", crate::env::array(py, [n], &ok))?;
    d.set_item("steps", crate::env::array(py, [n], &steps))?;
    d.set_item("outcomes", crate::env::array(py, [n], &outcomes))?;
    Ok(d)
}

/// The bench-suite's summary over seeds of per-seed scores, each given as
/// `(success, steps_success or None, steps_all, starts)` in seed order.
#[pyfunction]
pub fn summarize<'py>(
    py: Python<'py>,
    scores: Vec<(f64, Option<f64>, f64, usize)>,
) -> PyResult<Bound<'py, PyDict>> {
    let scores: Vec<SetScore> = scores
        .into_iter()
        .map(|(success, steps_success, steps_all, starts)| SetScore {
            success,
            steps_success,
            steps_all,
            starts,
        })
        .collect();
    let s = SetSummary::from_scores(&scores);
    let d = PyDict::new(py);
    d.set_item("success_mean", s.success_mean)?;
    d.set_item("success_std", s.success_std)?;
    d.set_item("success_iqm", s.success_iqm)?;
    d.set_item("success_iqm_lo", s.success_iqm_lo)?;
    d.set_item("success_iqm_hi", s.success_iqm_hi)?;
    d.set_item("steps_mean", s.steps_mean)?;
    d.set_item("steps_all_mean", s.steps_all_mean)?;
    d.set_item("starts", s.starts)?;
    Ok(d)
}
