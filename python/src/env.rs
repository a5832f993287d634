//! The Python classes `_core.Env` (one environment) and `_core.VecEnv` (N
//! environments stepped in one call, Gymnasium 1.x next-step autoreset), both on
//! [`Core`]. The Gymnasium classes of `pathsearch/env.py` and
//! `pathsearch/vector.py` wrap them; these classes return numpy arrays and plain
//! dicts and never run Python code per environment.

use crate::core::{action, outcome_code, outcome_name, Core, Lane, OUTCOMES};
use crate::error::{Error, Result};
use crate::options::{from_json, py_to_json, seen_map_shape, EnvOptions, Setup};
use numpy::ndarray::{Dim, Dimension, IntoDimension};
use numpy::{Element, PyArray, PyArrayMethods, PyReadonlyArray1};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// A new C-contiguous array of shape `dims` holding `data`.
pub fn array<'py, T, D, Sh>(py: Python<'py>, dims: Sh, data: &[T]) -> Bound<'py, PyArray<T, D>>
where
    T: Element + Copy,
    D: Dimension,
    Sh: IntoDimension<Dim = D>,
{
    // SAFETY: the array is new, C-contiguous (`is_fortran = false`) and not yet
    // shared with Python, so nothing else reads or writes it while it is filled;
    // `copy_from_slice` writes every element (it checks that the lengths match)
    // before the array is returned.
    unsafe {
        let a = PyArray::<T, D>::new(py, dims, false);
        a.as_slice_mut()
            .expect("a new array is contiguous")
            .copy_from_slice(data);
        a
    }
}

/// What an observation holds besides the view. The memory features of
/// `agent::ActionHistory` are laid out in this order: history, trace, seen map.
#[derive(Clone, Copy, Debug)]
pub struct Layout {
    /// Side of the view, in pixels.
    pub view: usize,
    /// Number of history features (0 without history).
    pub history: usize,
    /// Whether the visit trace is on.
    pub trace: bool,
    /// `(channels, size)` of the seen map, `None` without one.
    pub seen_map: Option<(usize, usize)>,
}

impl Layout {
    /// The layout of `setup`'s observations.
    pub fn of(setup: &Setup) -> Layout {
        Layout::of_agent(&setup.agent)
    }

    /// The layout of the observations of an agent-side config.
    pub fn of_agent(config: &agent::Config) -> Layout {
        Layout {
            view: config.env.view as usize,
            history: config.history.features(),
            trace: config.visit_trace,
            seen_map: seen_map_shape(config),
        }
    }

    /// True when the observation is the view alone (a `Box`), not a `Dict`.
    pub fn bare(&self) -> bool {
        self.history == 0 && !self.trace && self.seen_map.is_none()
    }

    /// Number of trace values (0 without the trace).
    pub fn trace_len(&self) -> usize {
        if self.trace {
            self.view * self.view
        } else {
            0
        }
    }

    /// Where the seen map begins in the memory features.
    pub fn seen_map_start(&self) -> usize {
        self.history + self.trace_len()
    }

    /// Number of seen-map values (0 without the seen map).
    pub fn seen_map_len(&self) -> usize {
        self.seen_map.map_or(0, |(c, s)| c * s * s)
    }

    /// `(channels, size, size)` of the seen map, `(0, 0, 0)` without one.
    pub fn seen_map_dims(&self) -> [usize; 3] {
        self.seen_map.map_or([0, 0, 0], |(c, s)| [c, s, s])
    }

    /// `(view, history features, trace on, seen-map shape)` as Python's
    /// `layout()` returns it.
    pub fn to_python(self) -> (usize, usize, bool, Option<(usize, usize, usize)>) {
        (
            self.view,
            self.history,
            self.trace,
            self.seen_map.map(|(c, s)| (c, s, s)),
        )
    }
}

/// One observation: the `(view, view)` array, or a dict of `view`, `history`,
/// `trace`, `seen_map` when the memory is on.
pub fn observation<'py>(
    py: Python<'py>,
    layout: Layout,
    view: &[f32],
    memory: &[f32],
) -> PyResult<Bound<'py, PyAny>> {
    let v = layout.view;
    let image = array(py, [v, v], view);
    if layout.bare() {
        return Ok(image.into_any());
    }
    let d = PyDict::new(py);
    d.set_item(intern!(py, "view"), image)?;
    if layout.history > 0 {
        d.set_item(
            intern!(py, "history"),
            array(py, [layout.history], &memory[..layout.history]),
        )?;
    }
    if layout.trace {
        d.set_item(
            intern!(py, "trace"),
            array(py, [v, v], &memory[layout.history..layout.seen_map_start()]),
        )?;
    }
    if layout.seen_map.is_some() {
        let k = layout.seen_map_start();
        d.set_item(
            intern!(py, "seen_map"),
            array(
                py,
                layout.seen_map_dims(),
                &memory[k..k + layout.seen_map_len()],
            ),
        )?;
    }
    Ok(d.into_any())
}

/// A batch of observations of `n` rows, laid out as [`observation`] with a
/// leading axis.
pub fn observation_batch<'py>(
    py: Python<'py>,
    layout: Layout,
    n: usize,
    views: &[f32],
    histories: &[f32],
    traces: &[f32],
    seen_maps: &[f32],
) -> PyResult<Bound<'py, PyAny>> {
    let v = layout.view;
    let image = array(py, [n, v, v], views);
    if layout.bare() {
        return Ok(image.into_any());
    }
    let d = PyDict::new(py);
    d.set_item(intern!(py, "view"), image)?;
    if layout.history > 0 {
        d.set_item(
            intern!(py, "history"),
            array(py, [n, layout.history], histories),
        )?;
    }
    if layout.trace {
        d.set_item(intern!(py, "trace"), array(py, [n, v, v], traces))?;
    }
    if layout.seen_map.is_some() {
        let [c, s, _] = layout.seen_map_dims();
        d.set_item(intern!(py, "seen_map"), array(py, [n, c, s, s], seen_maps))?;
    }
    Ok(d.into_any())
}

/// Reads the options dict of an environment.
pub fn setup_from(options: &Bound<'_, PyDict>) -> Result<Setup> {
    let json = py_to_json(options.as_any(), "options")?;
    let o: EnvOptions = from_json(json, "options")?;
    Setup::new(o)
}

/// The info dict of one lane.
fn info<'py>(py: Python<'py>, lane: &Lane) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "world_seed"), lane.world_seed())?;
    let p = lane.position();
    d.set_item(intern!(py, "position"), (p.x, p.y))?;
    d.set_item(
        intern!(py, "distance"),
        lane.distance().map_or(-1i64, i64::from),
    )?;
    d.set_item(intern!(py, "outcome"), outcome_name(lane.outcome))?;
    Ok(d)
}

/// The world's gray levels as a `(height, width)` uint8 array.
pub fn world_levels<'py>(
    py: Python<'py>,
    w: &worldgen::World,
) -> Bound<'py, PyArray<u8, Dim<[usize; 2]>>> {
    let levels: Vec<u8> = w.cells().iter().map(|&c| w.level_of(c)).collect();
    array(py, [w.height() as usize, w.width() as usize], &levels)
}

/// An RGB picture of lane's world, `scale` pixels per cell: the world's gray
/// levels, the view's border in green, the agent in red.
fn render_rgb<'py>(
    py: Python<'py>,
    lane: &Lane,
    scale: usize,
    view: usize,
) -> Result<Bound<'py, PyAny>> {
    let Some(world) = lane.world.as_ref() else {
        return Err(Error::arg("nothing to render before the first reset()"));
    };
    let w = &world.world;
    let (width, height) = (w.width() as usize, w.height() as usize);
    let (sw, sh) = (width * scale, height * scale);
    let mut rgb = vec![0u8; sw * sh * 3];
    let p = lane.position();
    let r = (view / 2) as i32;
    for y in 0..height {
        for x in 0..width {
            let q = glam::IVec2::new(x as i32, y as i32);
            let l = w.level(q);
            let d = q - p;
            let mut c = [l, l, l];
            if d.x.abs() <= r && d.y.abs() <= r && (d.x.abs() == r || d.y.abs() == r) {
                c = [l / 2, 160u8.max(l), l / 2];
            }
            if d == glam::IVec2::ZERO {
                c = [230, 30, 30];
            }
            for dy in 0..scale {
                let row = (y * scale + dy) * sw;
                for dx in 0..scale {
                    let at = (row + x * scale + dx) * 3;
                    rgb[at..at + 3].copy_from_slice(&c);
                }
            }
        }
    }
    Ok(array(py, [sh, sw, 3], &rgb).into_any())
}

/// The world as text (`.` background, `#` path, `T` target) with the agent as `A`.
fn render_ansi(lane: &Lane) -> Result<String> {
    let Some(world) = lane.world.as_ref() else {
        return Err(Error::arg("nothing to render before the first reset()"));
    };
    let w = &world.world;
    let p = lane.position();
    let mut s = String::new();
    for y in 0..w.height() as i32 {
        for x in 0..w.width() as i32 {
            let q = glam::IVec2::new(x, y);
            s.push(if q == p { 'A' } else { w.get(q).ascii() });
        }
        s.push('\n');
    }
    Ok(s)
}

fn check_scale(scale: usize) -> Result<usize> {
    if (1..=64).contains(&scale) {
        Ok(scale)
    } else {
        Err(Error::arg(format!(
            "render scale {scale} must be in 1..=64"
        )))
    }
}

/// One environment: reset and step return numpy arrays and a dict `info`.
#[pyclass(module = "pathsearch._core")]
pub struct Env {
    core: Core,
    layout: Layout,
}

#[pymethods]
impl Env {
    /// An environment from the options dict built by `pathsearch.PathSearchEnv`.
    #[new]
    fn new(options: &Bound<'_, PyDict>) -> PyResult<Env> {
        let setup = setup_from(options)?;
        let layout = Layout::of(&setup);
        Ok(Env {
            core: Core::new(setup, 1)?,
            layout,
        })
    }

    /// `(view, history features, trace on, seen-map shape or None)` of the
    /// observations.
    fn layout(&self) -> (usize, usize, bool, Option<(usize, usize, usize)>) {
        self.layout.to_python()
    }

    /// The task rules as JSON (every `EnvConfig` field).
    fn rules_json(&self) -> String {
        serde_json::to_string(&self.core.setup().config).expect("rules serialise")
    }

    /// True once the environment has been reset with a seed.
    fn seeded(&self) -> bool {
        self.core.seeded(0)
    }

    /// Begins an episode; `seed` restarts the random stream, `start` replaces
    /// the start draw. Returns `(observation, info)`.
    #[pyo3(signature = (seed=None, start=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        start: Option<(i32, i32)>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        self.core.reset(0, seed, start)?;
        let lane = &self.core.lanes[0];
        let (view, memory) = lane.observation();
        let obs = observation(py, self.layout, view, memory)?;
        PyTuple::new(py, [obs, info(py, lane)?.into_any()])
    }

    /// One step with `action` (0 up, 1 down, 2 left, 3 right). Returns
    /// `(observation, reward, terminated, truncated, info)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let a = crate::core::action(extract_action(action)?)?;
        let s = self.core.step(0, a)?;
        let lane = &self.core.lanes[0];
        let (view, memory) = lane.observation();
        let obs = observation(py, self.layout, view, memory)?;
        PyTuple::new(
            py,
            [
                obs,
                f64::from(s.reward).into_pyobject(py)?.into_any(),
                pyo3::types::PyBool::new(py, s.terminated)
                    .to_owned()
                    .into_any(),
                pyo3::types::PyBool::new(py, s.truncated)
                    .to_owned()
                    .into_any(),
                info(py, lane)?.into_any(),
            ],
        )
    }

    /// The current world's gray levels, `(height, width)` uint8; `None` before
    /// the first reset of an environment whose world changes.
    fn world<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        self.core
            .world(0)
            .map(|w| world_levels(py, &w.world).into_any())
    }

    /// Position `(x, y)` of the agent.
    fn position(&self) -> (i32, i32) {
        let p = self.core.lanes[0].position();
        (p.x, p.y)
    }

    /// An RGB picture, `(height * scale, width * scale, 3)` uint8.
    #[pyo3(signature = (scale=4))]
    fn render_rgb<'py>(&self, py: Python<'py>, scale: usize) -> PyResult<Bound<'py, PyAny>> {
        Ok(render_rgb(
            py,
            &self.core.lanes[0],
            check_scale(scale)?,
            self.layout.view,
        )?)
    }

    /// The world as text with the agent as `A`.
    fn render_ansi(&self) -> PyResult<String> {
        Ok(render_ansi(&self.core.lanes[0])?)
    }
}

/// An action given as a Python int, a numpy integer or a 0-d / 1-element
/// integer array.
pub fn extract_action(a: &Bound<'_, PyAny>) -> Result<i64> {
    if a.is_instance_of::<pyo3::types::PyBool>() {
        return Err(Error::arg("action must be an integer in 0..3, got a bool"));
    }
    if let Ok(v) = a.extract::<i64>() {
        return Ok(v);
    }
    let text = a.repr().map(|r| r.to_string()).unwrap_or_default();
    Err(Error::arg(format!(
        "action must be an integer in 0..3, got {text}"
    )))
}

/// Most environments of a [`VecEnv`].
pub const MAX_ENVS: usize = 1 << 16;
/// Most environments of a [`VecEnv`] with the visit trace (the agent's trace
/// keeps a 512 x 512 grid of visit stamps, 1 MiB, per environment) or the seen
/// map (the agent's seen map keeps a grid of every cell its episodes reached,
/// 12 bytes a cell: 48 KiB at first, growing by doubling a side to cover the
/// episodes; on 70 x 70 worlds up to 256 x 256 cells, 0.75 MiB, for sizes up
/// to 31 and 512 x 512, 3 MiB, for the largest; more on larger worlds).
pub const MAX_TRACED_ENVS: usize = 4096;

/// N environments stepped in one call, with numpy arrays in and out.
#[pyclass(module = "pathsearch._core")]
pub struct VecEnv {
    core: Core,
    layout: Layout,
}

impl VecEnv {
    fn n(&self) -> usize {
        self.core.lanes.len()
    }

    /// Observations, infos, and (after a step) rewards and flags as a tuple.
    /// Every array is new and written in place, one pass over the lanes.
    fn outputs<'py>(
        &mut self,
        py: Python<'py>,
        step: Option<(&[f64], &[bool], &[bool])>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (n, l) = (self.n(), self.layout);
        let (v, vv, k) = (l.view, l.view * l.view, l.history);
        let (ms, ml) = (l.seen_map_start(), l.seen_map_len());
        let [mc, mside, _] = l.seen_map_dims();
        let views = empty::<f32, _, _>(py, [n, v, v]);
        let histories = empty::<f32, _, _>(py, [n, k]);
        let traces = empty::<f32, _, _>(py, [n, if l.trace { v } else { 0 }, v]);
        let seen_maps = empty::<f32, _, _>(py, [n, mc, mside, mside]);
        let seeds = empty::<u64, _, _>(py, [n]);
        let has_seed = empty::<bool, _, _>(py, [n]);
        let pos = empty::<i64, _, _>(py, [n, 2]);
        let dist = empty::<i64, _, _>(py, [n]);
        let outcome = empty::<i8, _, _>(py, [n]);
        // SAFETY: the arrays were just made, C-contiguous, and are not shared with
        // Python until this function returns; each slice is the only reference to
        // its array while it is written, and every element is written below.
        unsafe {
            let (ov, oh, ot, om) = (
                views.as_slice_mut().map_err(not_contiguous)?,
                histories.as_slice_mut().map_err(not_contiguous)?,
                traces.as_slice_mut().map_err(not_contiguous)?,
                seen_maps.as_slice_mut().map_err(not_contiguous)?,
            );
            let (os, oq, op, od, oo) = (
                seeds.as_slice_mut().map_err(not_contiguous)?,
                has_seed.as_slice_mut().map_err(not_contiguous)?,
                pos.as_slice_mut().map_err(not_contiguous)?,
                dist.as_slice_mut().map_err(not_contiguous)?,
                outcome.as_slice_mut().map_err(not_contiguous)?,
            );
            for (i, lane) in self.core.lanes.iter().enumerate() {
                let (view, memory) = lane.observation();
                let out = &mut ov[i * vv..(i + 1) * vv];
                if view.len() == vv {
                    out.copy_from_slice(view);
                } else {
                    out.fill(0.0); // a lane whose first reset failed: no view yet
                }
                oh[i * k..(i + 1) * k].copy_from_slice(&memory[..k]);
                if l.trace {
                    ot[i * vv..(i + 1) * vv].copy_from_slice(&memory[k..k + vv]);
                }
                if ml > 0 {
                    om[i * ml..(i + 1) * ml].copy_from_slice(&memory[ms..ms + ml]);
                }
                let seed = lane.world_seed();
                os[i] = seed.unwrap_or(0);
                oq[i] = seed.is_some();
                let p = lane.position();
                op[2 * i] = i64::from(p.x);
                op[2 * i + 1] = i64::from(p.y);
                od[i] = lane.distance().map_or(-1i64, i64::from);
                oo[i] = outcome_code(lane.outcome);
            }
        }
        let obs = if l.bare() {
            views.into_any()
        } else {
            let d = PyDict::new(py);
            d.set_item(intern!(py, "view"), views)?;
            if k > 0 {
                d.set_item(intern!(py, "history"), histories)?;
            }
            if l.trace {
                d.set_item(intern!(py, "trace"), traces)?;
            }
            if ml > 0 {
                d.set_item(intern!(py, "seen_map"), seen_maps)?;
            }
            d.into_any()
        };
        let all = vec![true; n];
        let infos = PyDict::new(py);
        infos.set_item(intern!(py, "world_seed"), seeds)?;
        infos.set_item(intern!(py, "_world_seed"), has_seed)?;
        infos.set_item(intern!(py, "position"), pos)?;
        infos.set_item(intern!(py, "_position"), array(py, [n], &all))?;
        infos.set_item(intern!(py, "distance"), dist)?;
        infos.set_item(intern!(py, "_distance"), array(py, [n], &all))?;
        infos.set_item(intern!(py, "outcome"), outcome)?;
        infos.set_item(intern!(py, "_outcome"), array(py, [n], &all))?;
        match step {
            None => PyTuple::new(py, [obs, infos.into_any()]),
            Some((rewards, terminated, truncated)) => PyTuple::new(
                py,
                [
                    obs,
                    array(py, [n], rewards).into_any(),
                    array(py, [n], terminated).into_any(),
                    array(py, [n], truncated).into_any(),
                    infos.into_any(),
                ],
            ),
        }
    }
}

/// The error of an array that is not contiguous (never for a new array).
fn not_contiguous(_: numpy::AsSliceError) -> PyErr {
    Error::arg("internal: a new array is not contiguous").into()
}

/// A new C-contiguous array of shape `dims`, not yet initialised: the caller
/// must write every element before Python sees it.
fn empty<'py, T, D, Sh>(py: Python<'py>, dims: Sh) -> Bound<'py, PyArray<T, D>>
where
    T: Element,
    D: Dimension,
    Sh: IntoDimension<Dim = D>,
{
    // SAFETY: callers fill every element before the array is handed to Python
    // (see `VecEnv::outputs`).
    unsafe { PyArray::<T, D>::new(py, dims, false) }
}

#[pymethods]
impl VecEnv {
    /// `num_envs` environments from the options dict built by
    /// `pathsearch.VectorEnv`.
    #[new]
    fn new(options: &Bound<'_, PyDict>, num_envs: usize) -> PyResult<VecEnv> {
        if !(1..=MAX_ENVS).contains(&num_envs) {
            return Err(
                Error::arg(format!("num_envs {num_envs} must be in 1..={MAX_ENVS}")).into(),
            );
        }
        let setup = setup_from(options)?;
        if setup.agent.visit_trace && num_envs > MAX_TRACED_ENVS {
            return Err(Error::arg(format!(
                "num_envs {num_envs}: with visit_trace each environment keeps a 1 MiB grid of visits; at most {MAX_TRACED_ENVS} environments"
            ))
            .into());
        }
        if setup.agent.seen_map.is_some() && num_envs > MAX_TRACED_ENVS {
            return Err(Error::arg(format!(
                "num_envs {num_envs}: with seen_map each environment keeps a grid of every cell its episodes reached (0.75 to 3 MiB on 70 x 70 worlds); at most {MAX_TRACED_ENVS} environments"
            ))
            .into());
        }
        let layout = Layout::of(&setup);
        Ok(VecEnv {
            core: Core::new(setup, num_envs)?,
            layout,
        })
    }

    /// `(view, history features, trace on, seen-map shape or None)` of one
    /// environment's observations.
    fn layout(&self) -> (usize, usize, bool, Option<(usize, usize, usize)>) {
        self.layout.to_python()
    }

    /// Number of environments.
    fn num_envs(&self) -> usize {
        self.n()
    }

    /// True once every environment has been reset with a seed.
    fn seeded(&self) -> bool {
        (0..self.n()).all(|i| self.core.seeded(i))
    }

    /// Begins an episode in every environment; `seeds` (one per environment)
    /// restart their streams. Returns `(observations, infos)`.
    #[pyo3(signature = (seeds=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<Vec<u64>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.n();
        if let Some(s) = &seeds {
            if s.len() != n {
                return Err(
                    Error::arg(format!("{} seeds given for {n} environments", s.len())).into(),
                );
            }
        }
        for i in 0..n {
            self.core.reset(i, seeds.as_ref().map(|s| s[i]), None)?;
        }
        self.outputs(py, None)
    }

    /// One step of every environment with `actions` (int64, one per
    /// environment). An environment whose last step ended its episode is reset
    /// instead (its action ignored, reward 0, not terminated or truncated):
    /// Gymnasium's next-step autoreset. Returns `(observations, rewards,
    /// terminations, truncations, infos)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, i64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.n();
        let acts = actions
            .as_slice()
            .map_err(|_| Error::arg("actions must be a contiguous array"))?;
        if acts.len() != n {
            return Err(
                Error::arg(format!("{} actions given for {n} environments", acts.len())).into(),
            );
        }
        let mut parsed = Vec::with_capacity(n);
        for &a in acts {
            parsed.push(action(a)?);
        }
        let mut rewards = vec![0.0f64; n];
        let mut terminated = vec![false; n];
        let mut truncated = vec![false; n];
        for (i, &a) in parsed.iter().enumerate() {
            if self.core.lanes[i].done {
                self.core.reset(i, None, None)?;
            } else {
                let s = self.core.step(i, a)?;
                rewards[i] = f64::from(s.reward);
                terminated[i] = s.terminated;
                truncated[i] = s.truncated;
            }
        }
        self.outputs(py, Some((&rewards, &terminated, &truncated)))
    }

    /// The gray levels of environment `i`'s current world.
    fn world<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.lane(i)?;
        Ok(self
            .core
            .world(i)
            .map(|w| world_levels(py, &w.world).into_any()))
    }

    /// An RGB picture of environment `i`.
    #[pyo3(signature = (i=0, scale=4))]
    fn render_rgb<'py>(
        &self,
        py: Python<'py>,
        i: usize,
        scale: usize,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(render_rgb(
            py,
            self.lane(i)?,
            check_scale(scale)?,
            self.layout.view,
        )?)
    }

    /// Environment `i`'s world as text with the agent as `A`.
    #[pyo3(signature = (i=0))]
    fn render_ansi(&self, i: usize) -> PyResult<String> {
        Ok(render_ansi(self.lane(i)?)?)
    }
}

impl VecEnv {
    fn lane(&self, i: usize) -> Result<&Lane> {
        self.core.lanes.get(i).ok_or_else(|| {
            Error::arg(format!(
                "environment {i} does not exist ({} environments)",
                self.n()
            ))
        })
    }
}

/// The outcome names, in the order of the codes in vector infos.
#[pyfunction]
pub fn outcomes() -> Vec<&'static str> {
    OUTCOMES.to_vec()
}
