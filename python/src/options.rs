//! The keyword arguments of an environment, read from Python and checked once.
//!
//! Python passes its keyword arguments as a dict; [`py_to_json`] turns it into
//! JSON (numpy scalars included) and serde reads it into [`EnvOptions`], so a
//! misspelt option or a value of the wrong type is refused with serde's message,
//! which names the allowed fields and values. [`Setup::new`] then checks the
//! options against the Rust crates (world parameters by `WorldSpec::new`, rules
//! by `EnvConfig::validate` and `agent::Config::validate`) before any world is
//! made.

use crate::error::{Error, Result};
use agent::{ActionHistory, History, SeenMapConfig};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde::Deserialize;
use serde_json::Value;
use std::str::FromStr;
use worldgen::task::EnvConfig;
use worldgen::{CornerRange, Generator, Kind, TargetShape, WorldParams, TEST_SEED_BASE};

/// Largest view side accepted, in pixels (the Rust rules take any odd side; a
/// larger one would only allocate a huge padded map).
pub const MAX_VIEW: u32 = 255;
/// Largest `N` of `last:N` and `average:N` accepted, in actions.
pub const MAX_HISTORY: usize = 4096;

/// Converts a Python value (None, bool, int, float, str, list, tuple, dict with
/// str keys, and numpy scalars) into JSON. `at` names the value in errors.
pub fn py_to_json(obj: &Bound<'_, PyAny>, at: &str) -> Result<Value> {
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if obj.is_instance_of::<PyBool>() || is_numpy_bool(obj) {
        return Ok(Value::Bool(obj.is_truthy()?));
    }
    if obj.is_instance_of::<PyInt>() || obj.hasattr("__index__")? {
        if let Ok(v) = obj.extract::<u64>() {
            return Ok(Value::from(v));
        }
        if let Ok(v) = obj.extract::<i64>() {
            return Ok(Value::from(v));
        }
        return Err(Error::arg(format!(
            "{at}: {} is out of the range of a 64-bit integer",
            obj.str()?
        )));
    }
    if obj.is_instance_of::<PyFloat>() || obj.hasattr("__float__")? {
        let v: f64 = obj.extract()?;
        return serde_json::Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| Error::arg(format!("{at} must be a finite number, got {v}")));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                Error::arg(format!(
                    "{at}: keys must be strings, got {}",
                    k.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?;
            let inner = format!("{at}.{key}");
            map.insert(key, py_to_json(&v, &inner)?);
        }
        return Ok(Value::Object(map));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            items.push(py_to_json(&v?, &format!("{at}[{i}]"))?);
        }
        return Ok(Value::Array(items));
    }
    Err(Error::arg(format!(
        "{at}: cannot use a value of type {}",
        obj.get_type().name()?
    )))
}

fn is_numpy_bool(obj: &Bound<'_, PyAny>) -> bool {
    obj.get_type()
        .name()
        .map(|n| n == "bool" || n == "bool_")
        .unwrap_or(false)
}

/// Reads JSON into `T`, naming `what` in the error.
pub fn from_json<T: for<'de> Deserialize<'de>>(value: Value, what: &str) -> Result<T> {
    serde_json::from_value(value).map_err(|e| Error::arg(format!("{what}: {e}")))
}

/// The keyword arguments of an environment, as Python passes them.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvOptions {
    /// Kind of world: `static`, `one-corner`, `rotated` or `multi-corner`.
    pub kind: String,
    /// Number of training worlds (levels, a count), seeds `start_level ..
    /// start_level + num_levels`; 0 draws a new world every episode (Procgen's
    /// meaning). Default 0.
    #[serde(default)]
    pub num_levels: u64,
    /// Seed of the first level (a world seed). Default 0.
    #[serde(default)]
    pub start_level: u64,
    /// One fixed world of this seed (any `u64`, held-out seeds included).
    #[serde(default)]
    pub world_seed: Option<u64>,
    /// One fixed world read from this PNG file.
    #[serde(default)]
    pub world_file: Option<String>,
    /// `multi-corner`: fewest and most corners (counts), both included
    /// (default 2..6).
    #[serde(default)]
    pub corners: Option<(u32, u32)>,
    /// `rotated`: turn by a seeded angle in [0, 360) degrees.
    #[serde(default)]
    pub any_angle: bool,
    /// Shape of the target: `plus` (default) or `line`.
    #[serde(default)]
    pub target: Option<String>,
    /// `multi-corner`: `ours` (default) or `code` (the authors' generator).
    #[serde(default)]
    pub generator: Option<String>,
    /// Width and height of generated worlds, in pixels (default 70 x 70).
    #[serde(default)]
    pub size: Option<(u32, u32)>,
    /// The agent's action history in the observation: `none` (default),
    /// `last:N`, `sum`, `normed-sum` or `average:N`.
    #[serde(default = "default_history")]
    pub history: String,
    /// A `view x view` channel (cells, 0 or 1) of the cells in view visited in
    /// the episode.
    #[serde(default)]
    pub visit_trace: bool,
    /// The agent's seen map in the observation: `None` (default) or the fields
    /// of `agent::SeenMapConfig` (`size`, `pixels`, `seen`, `visits`), read and
    /// checked by [`seen_map_config`] and `agent::Config::validate`.
    #[serde(default)]
    pub seen_map: Option<Value>,
    /// Episodes over which expansive sampling grows the start area (default 250,
    /// the Rust agent's; used by `start_rule` `expansive` only), in episodes.
    #[serde(default = "default_expansion")]
    pub expansion_episodes: u32,
    /// The task's rules: the fields of `worldgen::task::EnvConfig` (`view`,
    /// `max_steps`, `target_reward`, `shaping`, `out_of_bounds`, `start_rule`,
    /// `observation`), each defaulting to the Rust default.
    #[serde(default = "empty_object")]
    pub rules: Value,
}

fn default_history() -> String {
    "none".into()
}

fn default_expansion() -> u32 {
    agent::Config::default().expansion_episodes
}

fn empty_object() -> Value {
    Value::Object(serde_json::Map::new())
}

/// Where the worlds of an environment come from.
#[derive(Clone, Debug)]
pub enum WorldSource {
    /// One world: a seed of the kind (`world_seed`, or the static world), or a file.
    One {
        /// The world.
        world: worldgen::World,
        /// Its seed, `None` for a world from a file.
        seed: Option<u64>,
    },
    /// `num_levels` worlds of seeds `start .. start + count`, one drawn per episode.
    Levels {
        /// The kind.
        kind: Kind,
        /// Its parameters.
        params: WorldParams,
        /// Seed of the first level.
        start: u64,
        /// Number of levels (at least 1).
        count: u64,
    },
    /// A new world every episode: episode `e` after `reset(seed=s)` plays world
    /// seed `(s << 32 | e) & (2^63 - 1)`, as `bench-suite --train-worlds fresh`.
    Fresh {
        /// The kind.
        kind: Kind,
        /// Its parameters.
        params: WorldParams,
    },
}

/// Checked options: the world source, the task rules and the agent's memory.
#[derive(Clone, Debug)]
pub struct Setup {
    /// Where the worlds come from.
    pub source: WorldSource,
    /// The task's rules.
    pub config: EnvConfig,
    /// Episodes of the expansive schedule.
    pub expansion: u32,
    /// The agent-side config holding `history`, `visit_trace`, `seen_map` and
    /// `env` (for [`ActionHistory::for_config`]).
    pub agent: agent::Config,
}

/// Parses `kind` as the Python ids name it.
pub fn parse_kind(kind: &str) -> Result<Kind> {
    Ok(Kind::from_str(kind)?)
}

/// World parameters from the world options.
pub fn world_params(o: &EnvOptions) -> Result<WorldParams> {
    let mut p = WorldParams {
        any_angle: o.any_angle,
        ..WorldParams::default()
    };
    if let Some((min, max)) = o.corners {
        p.corners = Some(CornerRange { min, max });
    }
    if let Some(t) = &o.target {
        p.target = TargetShape::from_str(t)?;
    }
    if let Some(g) = &o.generator {
        p.generator = Generator::from_str(g)?;
    }
    if let Some(s) = o.size {
        p.size = s;
    }
    Ok(p)
}

/// The task rules of `rules` (a JSON object of `EnvConfig` fields), checked.
pub fn env_config(rules: Value) -> Result<EnvConfig> {
    if !rules.is_object() {
        return Err(Error::arg("rules must be a dict of task-rule options"));
    }
    let config: EnvConfig = from_json(rules, "task rules")?;
    config.validate()?;
    if config.view > MAX_VIEW {
        return Err(Error::arg(format!(
            "view {} is larger than this package accepts ({MAX_VIEW} pixels)",
            config.view
        )));
    }
    Ok(config)
}

/// The seen map of a `seen_map` option: `None` for a missing or null value,
/// else the JSON object read as `agent::SeenMapConfig` (unknown fields
/// refused, missing ones defaulted; the ranges are checked with the rest of
/// the agent config by [`agent_config`]).
pub fn seen_map_config(value: Option<Value>) -> Result<Option<SeenMapConfig>> {
    match value {
        None | Some(Value::Null) => Ok(None),
        Some(v) => Ok(Some(from_json(v, "seen_map")?)),
    }
}

/// The agent-side config for the history, visit trace and seen map of the
/// observation, checked by `agent::Config::validate`.
pub fn agent_config(
    history: &str,
    visit_trace: bool,
    seen_map: Option<SeenMapConfig>,
    config: EnvConfig,
    expansion: u32,
) -> Result<agent::Config> {
    let history = History::from_str(history)?;
    if let History::Last(n) | History::Average(n) = history {
        if n > MAX_HISTORY {
            return Err(Error::arg(format!(
                "history '{history}': N must be at most {MAX_HISTORY}"
            )));
        }
    }
    let c = agent::Config {
        history,
        visit_trace,
        seen_map,
        env: config,
        expansion_episodes: expansion,
        ..agent::Config::default()
    };
    c.validate()?;
    Ok(c)
}

impl Setup {
    /// Checks `options` and reads a world file if one is named.
    pub fn new(o: EnvOptions) -> Result<Setup> {
        let kind = parse_kind(&o.kind)?;
        let params = world_params(&o)?;
        let world_options_given = o.corners.is_some()
            || o.any_angle
            || o.target.is_some()
            || o.generator.is_some()
            || o.size.is_some();
        if o.world_seed.is_some() && o.world_file.is_some() {
            return Err(Error::arg("give world_seed or world_file, not both"));
        }
        let fixed = o.world_seed.is_some() || o.world_file.is_some();
        if fixed && (o.num_levels != 0 || o.start_level != 0) {
            return Err(Error::arg(
                "num_levels and start_level choose among seeded worlds; they do not apply with world_seed or world_file",
            ));
        }
        if o.num_levels == 0 && o.start_level != 0 {
            return Err(Error::arg(
                "start_level applies with num_levels >= 1 (num_levels=0 draws a new world every episode from the seed given to reset)",
            ));
        }
        if kind == Kind::Static && (o.num_levels != 0 || o.start_level != 0) {
            return Err(Error::arg(
                "kind static has one world (Fig. 1): num_levels and start_level do not apply",
            ));
        }
        let end = o.start_level.checked_add(o.num_levels);
        if o.num_levels > 0 && end.is_none_or(|e| e > TEST_SEED_BASE) {
            return Err(Error::arg(format!(
                "levels {}..{}+{} reach the held-out seeds (2^63 and above); training levels must end at or below 2^63 = {TEST_SEED_BASE}",
                o.start_level, o.start_level, o.num_levels
            )));
        }
        if o.num_levels > usize::MAX as u64 {
            return Err(Error::arg("num_levels is too large for this machine"));
        }
        // checks the parameters for the kind whatever the seed (they do not depend on it)
        let spec = worldgen::WorldSpec::new(kind, o.world_seed.unwrap_or(0), &params)?;
        let source = if let Some(path) = &o.world_file {
            if world_options_given {
                return Err(Error::arg(
                    "corners, any_angle, target, generator and size describe generated worlds; they do not apply with world_file",
                ));
            }
            let bytes = crate::error::read_file(path)?;
            let world = worldgen::World::from_png(&bytes, None)
                .map_err(|e| Error::arg(format!("{path}: {e}")))?;
            WorldSource::One { world, seed: None }
        } else if let Some(seed) = o.world_seed {
            WorldSource::One {
                world: spec.generate(),
                seed: Some(seed),
            }
        } else if kind == Kind::Static {
            WorldSource::One {
                world: spec.generate(),
                seed: Some(0),
            }
        } else if o.num_levels == 0 {
            WorldSource::Fresh { kind, params }
        } else {
            WorldSource::Levels {
                kind,
                params,
                start: o.start_level,
                count: o.num_levels,
            }
        };
        let config = env_config(o.rules)?;
        let seen_map = seen_map_config(o.seen_map)?;
        let agent = agent_config(
            &o.history,
            o.visit_trace,
            seen_map,
            config,
            o.expansion_episodes,
        )?;
        Ok(Setup {
            source,
            config,
            expansion: o.expansion_episodes,
            agent,
        })
    }

    /// A fresh memory (history, trace and seen map) for this setup.
    pub fn memory(&self) -> ActionHistory {
        ActionHistory::for_config(&self.agent)
    }

    /// Number of history features (4 per row), without the trace.
    pub fn history_len(&self) -> usize {
        self.agent.history.features()
    }

    /// `(channels, size)` of the seen map, `None` without one.
    pub fn seen_map_shape(&self) -> Option<(usize, usize)> {
        seen_map_shape(&self.agent)
    }
}

/// `(channels, size)` of `config`'s seen map, `None` without one.
pub fn seen_map_shape(config: &agent::Config) -> Option<(usize, usize)> {
    config
        .seen_map
        .as_ref()
        .map(|m| (m.channels(), m.size as usize))
}
