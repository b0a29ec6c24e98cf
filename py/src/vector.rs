//! `CoreBatch`: a [`Batch`] behind `twolink_ve.TwoLinkVEVectorEnv`. One call steps every
//! sub-env with the GIL released, writing into NumPy arrays the caller allocated once.

use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayDyn, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::borrow::Cow;

use twolink_env_core::{
    ActionMode, Actions, ArmParams, ArmState, Batch, BatchError, Env, EnvConfig, ObsBuf, Outcome,
    Outputs,
};

use crate::config::{
    bad_arg, body, count, env_config, int, param, positive, real_array, repr, shape,
};
use crate::env::{image, layout, outcome_code, state_of};
use crate::errors::{IntoPy, Kind, err, error, exclusive, guard, shared};

/// Many arms stepped together with next-step autoreset; the Python vector env builds the
/// other autoreset modes from `reset_some` and the infos from `fill_info`.
#[pyclass(module = "twolink_ve._core", name = "CoreBatch")]
pub struct CoreBatch {
    batch: Batch,
    cfg: EnvConfig,
}

/// One pair per sub-env, `stiffness` or `damping`: the core's default body (None), one pair
/// for every sub-env, or an array of shape `(n, 2)` — real numbers NumPy reads in those
/// shapes (not text, not complex). The core checks the values.
fn per_env(
    name: &str,
    v: Option<&Bound<'_, PyAny>>,
    n: usize,
    default: [f64; 2],
) -> PyResult<Vec<[f64; 2]>> {
    let Some(v) = v else {
        return Ok(vec![default; n]);
    };
    let a = real_array(v)?.map_err(|read| {
        bad_arg(
            name,
            v,
            format_args!("a pair or an array of shape ({n}, 2) of real numbers, not {read}"),
        )
    })?;
    let a = a.cast_into::<PyArrayDyn<f64>>()?;
    let rows = a.readonly();
    let rows = rows.as_array();
    match *rows.shape() {
        [2] => Ok(vec![[rows[[0]], rows[[1]]]; n]),
        [m, 2] if m == n => Ok(rows.outer_iter().map(|r| [r[[0]], r[[1]]]).collect()),
        _ => Err(param(format!(
            "invalid parameter `{name}` of shape {}: expected (2,) or ({n}, 2)",
            shape(a.as_untyped())
        ))),
    }
}

/// The elements of `a` in index order (C order): the array's own memory when it is laid out
/// so, else a copy. Never its memory order, which for a Fortran-ordered or strided array
/// would give one sub-env's torque to another.
fn in_index_order<'a, T: Copy, D: numpy::ndarray::Dimension>(
    a: numpy::ndarray::ArrayView<'a, T, D>,
) -> Cow<'a, [T]> {
    match a.to_slice() {
        Some(s) => Cow::Borrowed(s),
        None => Cow::Owned(a.iter().copied().collect()),
    }
}

/// The start rows of `init_state`, real numbers NumPy reads in shape `(4,)` (the row of
/// every sub-env) or `(n, 4)`, every one in `mask` checked (finite, inside the allowed box)
/// before any is returned; the error names the first bad sub-env.
fn start_states(init: &Bound<'_, PyAny>, n: usize, mask: &[bool]) -> PyResult<Vec<ArmState>> {
    let py = init.py();
    let bad = |read: &str| {
        error!(
            Kind::State,
            "invalid init_state {}: expected real numbers of shape (4,) or ({n}, 4){read}",
            repr(init)
        )
    };
    let a = real_array(init)?.map_err(|read| bad(&format!(", not {read}")))?;
    let rows = py
        .import(intern!(py, "numpy"))?
        .call_method1(intern!(py, "broadcast_to"), (a, (n, 4)))
        .map_err(|_| bad(""))?
        .cast_into::<PyArray2<f64>>()?;
    let mut out = Vec::with_capacity(n);
    for (index, r) in rows.readonly().as_array().rows().into_iter().enumerate() {
        let s = arm_state(r);
        if mask[index] {
            Env::check_start(&s)
                .map_err(|source| BatchError { index, source })
                .py_err()?;
        }
        out.push(s);
    }
    Ok(out)
}

/// The state of a row `[q1, q2, dq1, dq2]`.
fn arm_state(r: numpy::ndarray::ArrayView1<'_, f64>) -> ArmState {
    ArmState::from_array([r[0], r[1], r[2], r[3]])
}

/// Shadows the NumPy array `$name` with a mutable C-contiguous slice of its `$ty`s, borrowed
/// to the end of the block; an error names the array.
macro_rules! slice_mut {
    ($name:ident: $ty:ty) => {
        let what = stringify!($name);
        let arr = $name.cast::<numpy::PyArrayDyn<$ty>>().map_err(|_| {
            param(format!(
                "{what} must be a NumPy array of {}",
                stringify!($ty)
            ))
        })?;
        let mut guard = arr.try_readwrite().map_err(|e| match e {
            // The env's own buffer, borrowed already: the caller gave it as the actions.
            numpy::BorrowError::AlreadyBorrowed => error!(
                Kind::Action,
                "invalid actions: they are the env's own `{what}` array, which the step \
                 writes (with copy=False the arrays returned are the env's buffers): \
                 pass a copy, e.g. obs.copy()"
            ),
            e => param(e.to_string()),
        })?;
        let $name = guard
            .as_slice_mut()
            .map_err(|_| param(format!("{what} must be C-contiguous")))?;
    };
}

/// Runs `f` on `obs` as an observation buffer: int64 for the integer modes, else float32;
/// C-contiguous either way.
fn with_obs<R>(
    integer: bool,
    obs: &Bound<'_, PyAny>,
    f: impl FnOnce(ObsBuf<'_>) -> PyResult<R>,
) -> PyResult<R> {
    if integer {
        slice_mut!(obs: i64);
        f(ObsBuf::Int(obs))
    } else {
        slice_mut!(obs: f32);
        f(ObsBuf::Float(obs))
    }
}

/// An optional 1-d array argument as a slice, or an error naming `what`.
fn opt_slice<'a, T: numpy::Element>(
    a: &'a Option<PyReadonlyArray1<'_, T>>,
    what: &str,
) -> PyResult<Option<&'a [T]>> {
    a.as_ref()
        .map(|a| {
            a.as_slice()
                .map_err(|_| param(format!("{what} must be C-contiguous")))
        })
        .transpose()
}

/// A new 2-d array of `shape` from `flat`, in C order.
pub fn matrix<T: numpy::Element>(
    py: Python<'_>,
    flat: Vec<T>,
    shape: [usize; 2],
) -> PyResult<Bound<'_, PyArray2<T>>> {
    PyArray1::from_vec(py, flat)
        .reshape(shape)
        .map_err(|e| err(Kind::Internal, e.to_string()))
}

/// A new `(n, 4)` float64 array of one row per sub-env (states or bodies), in sub-env order.
fn rows(
    py: Python<'_>,
    rows: impl Iterator<Item = [f64; 4]>,
) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let flat: Vec<f64> = rows.flatten().collect();
    let n = flat.len() / 4;
    matrix(py, flat, [n, 4])
}

/// A sub-env index as Python gives it: a whole number, whose range the batch checks (the
/// message of a negative one or of another type says the same range).
fn index_arg(v: &Bound<'_, PyAny>, len: usize) -> PyResult<usize> {
    int::<usize>(v).ok_or_else(|| {
        bad_arg(
            "index",
            v,
            format_args!("a sub-env index below num_envs = {len}"),
        )
    })
}

/// The most threads a batch steps on.
const MAX_BATCH_THREADS: usize = 256;

#[pymethods]
impl CoreBatch {
    /// `num_envs` sub-envs (from 1 to 16777216); `stiffness` and `damping` give every
    /// sub-env one pair, or each its own (arrays of shape `(num_envs, 2)`). Every value is
    /// validated by the core, and one left out (None) is the core's default; the sub-envs
    /// truncate after the earlier of `max_steps` simulation steps and `max_episode_steps` env
    /// steps. `threads`: from 1 to 256 (default: one per CPU this process may use, at most
    /// 256).
    #[new]
    #[pyo3(signature = (num_envs, *, stiffness=None, damping=None, max_episode_steps=None,
        threads=None, **options))]
    fn new(
        num_envs: &Bound<'_, PyAny>,
        stiffness: Option<&Bound<'_, PyAny>>,
        damping: Option<&Bound<'_, PyAny>>,
        max_episode_steps: Option<&Bound<'_, PyAny>>,
        threads: Option<&Bound<'_, PyAny>>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        guard(|| {
            let n = positive("num_envs", num_envs, 1 << 24)?;
            let threads = match threads {
                Some(t) => positive("threads", t, MAX_BATCH_THREADS as u64)?,
                // One per CPU this process may use, at most `MAX_BATCH_THREADS` (a machine
                // with more CPUs still makes its env).
                None => std::thread::available_parallelism()
                    .map_or(1, |n| n.get())
                    .clamp(1, MAX_BATCH_THREADS),
            };
            let d = ArmParams::default();
            let ks = per_env("stiffness", stiffness, n, [d.k1, d.k2])?;
            let cs = per_env("damping", damping, n, [d.c1, d.c2])?;
            let mut base = env_config("CoreBatch.__new__", None, None, options)?;
            let mut time_limit_after = None;
            if let Some(limit) = max_episode_steps {
                let limit = count("max_episode_steps", limit)?;
                base.task.max_steps = base
                    .task
                    .max_steps
                    .min(limit.saturating_mul(base.frame_skip));
                // As Gymnasium's `TimeLimit` over `gym.make`'s env: the step that reaches the
                // limit is truncated even when it terminates.
                time_limit_after = Some((limit - 1).saturating_mul(base.frame_skip));
            }
            let configs: Vec<EnvConfig> = ks
                .iter()
                .zip(&cs)
                .map(|(k, c)| EnvConfig {
                    params: ArmParams::default()
                        .with_springs(k[0], k[1])
                        .with_dampers(c[0], c[1]),
                    ..base
                })
                .collect();
            let mut batch = Batch::new(&configs, threads).py_err()?;
            batch.truncate_terminal_after(time_limit_after);
            Ok(Self { batch, cfg: base })
        })
    }

    /// Steps every sub-env (next-step autoreset) and writes into the four output arrays.
    fn step(
        slf: &Bound<'_, Self>,
        py: Python<'_>,
        actions: &Bound<'_, PyAny>,
        obs: &Bound<'_, PyAny>,
        reward: &Bound<'_, PyAny>,
        terminated: &Bound<'_, PyAny>,
        truncated: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        guard(|| {
            let bad_actions = |what: &str| {
                error!(
                    Kind::Action,
                    "invalid actions: expected {what} (got {})",
                    repr(actions)
                )
            };
            // Torques that are no float32 or float64 array are converted first, with no
            // borrow held: the conversion may run Python code (a tensor's `__array__`) and,
            // meanwhile, other threads.
            let continuous = shared(slf)?.cfg.action_mode == ActionMode::Continuous;
            let floats = || {
                actions.cast::<PyArray2<f32>>().is_ok() || actions.cast::<PyArray2<f64>>().is_ok()
            };
            let converted = if continuous && !floats() {
                real_array(actions)?
                    .map_err(|read| bad_actions(&format!("real torques (N·m), not {read}")))?
            } else {
                actions.clone()
            };
            let actions = &converted;
            let mut this = exclusive(slf)?;
            let this = &mut *this;
            // Keep the borrow guards alive for the duration of the step. An array in C order
            // is read in place; any other layout (Fortran order, a strided view) is read
            // element by element in index order, never by its memory order.
            let (i_guard, f_guard, f32_guard);
            let (i_rows, f_rows, f32_rows);
            let acts = match this.cfg.action_mode {
                ActionMode::Discrete(_) => {
                    let a = actions
                        .cast::<PyArray1<i64>>()
                        .map_err(|_| bad_actions("a 1-d int64 array, one action per sub-env"))?;
                    i_guard = a.readonly();
                    i_rows = in_index_order(i_guard.as_array());
                    Actions::Discrete(&i_rows)
                }
                ActionMode::Continuous => {
                    if let Ok(a) = actions.cast::<PyArray2<f32>>() {
                        f32_guard = a.readonly();
                        if f32_guard.shape()[1] != 2 {
                            return Err(bad_actions("shape (num_envs, 2)"));
                        }
                        f32_rows = in_index_order(f32_guard.as_array());
                        Actions::Continuous32(&f32_rows)
                    } else {
                        let a = actions
                            .cast::<PyArray2<f64>>()
                            .map_err(|_| bad_actions("a (num_envs, 2) array of torques (N·m)"))?;
                        f_guard = a.readonly();
                        if f_guard.shape()[1] != 2 {
                            return Err(bad_actions("shape (num_envs, 2)"));
                        }
                        f_rows = in_index_order(f_guard.as_array());
                        Actions::Continuous(&f_rows)
                    }
                }
            };
            let n = this.batch.len();
            let given = match acts {
                Actions::Discrete(a) => a.len(),
                Actions::Continuous(a) => a.len() / 2,
                Actions::Continuous32(a) => a.len() / 2,
            };
            if given != n {
                return Err(bad_actions(&format!("one action per sub-env, {n} in all")));
            }
            slice_mut!(reward: f64);
            slice_mut!(terminated: bool);
            slice_mut!(truncated: bool);
            let batch = &mut this.batch;
            with_obs(this.cfg.obs_mode.is_integer(), obs, |obs| {
                let out = Outputs {
                    obs,
                    reward,
                    terminated,
                    truncated,
                };
                py.detach(|| batch.step(acts, out)).py_err()
            })
        })
    }

    /// Starts sub-env `index` from `[q1, q2, dq1, dq2]`; the next `step` moves it from there.
    fn reset_to(
        slf: &Bound<'_, Self>,
        index: &Bound<'_, PyAny>,
        state: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        guard(|| {
            let mut this = exclusive(slf)?;
            let index = index_arg(index, this.batch.len())?;
            let s = state_of(state)?;
            this.batch.reset_to(index, s).py_err()
        })
    }

    /// Replaces the springs and dampers of sub-env `index`, keeping its state.
    fn set_body(
        slf: &Bound<'_, Self>,
        index: &Bound<'_, PyAny>,
        stiffness: &Bound<'_, PyAny>,
        damping: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        guard(|| {
            let mut this = exclusive(slf)?;
            let index = index_arg(index, this.batch.len())?;
            let p = body(Some(stiffness), Some(damping), ArmParams::default())?;
            this.batch.set_params(index, p).py_err()
        })
    }

    /// The raw states, shape `(num_envs, 4)`, float64 (a new array).
    fn states<'py>(slf: &Bound<'py, Self>, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, shared(slf)?.batch.states().map(|s| s.to_array()))
    }

    /// Simulated time of every sub-env since its last reset (s).
    fn times<'py>(slf: &Bound<'py, Self>, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t: Vec<f64> = shared(slf)?.batch.times().collect();
        Ok(PyArray1::from_vec(py, t))
    }

    /// The bodies, shape `(num_envs, 4)`: k1, k2, c1, c2.
    fn bodies<'py>(slf: &Bound<'py, Self>, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let this = shared(slf)?;
        let p = this.batch.configs().map(|c| c.params);
        rows(py, p.map(|p| [p.k1, p.k2, p.c1, p.c2]))
    }

    /// An RGB image of sub-env `index`, shape `(height, width, 3)`.
    #[pyo3(signature = (index, width=500, height=500))]
    fn render<'py>(
        slf: &Bound<'py, Self>,
        py: Python<'py>,
        index: usize,
        width: usize,
        height: usize,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        guard(|| {
            let this = shared(slf)?;
            let e = this.batch.env(index).ok_or_else(|| {
                param(format!(
                    "invalid sub-env index {index}: expected an integer from 0 to {}",
                    this.batch.len() - 1
                ))
            })?;
            image(py, &e, width, height)
        })
    }

    /// Starts a new trial now in every sub-env whose entry of `mask` is true (every reset of
    /// the vector env: all, the masked or the ended ones), reseeding it first with its entry
    /// of `seeds` if given (as `TwoLinkVEEnv.reset` would), from its row of `init` if given
    /// (the `init_state` of a reset, see [`start_states`]; every masked row a valid start,
    /// checked before any sub-env changes; no start noise is drawn, as the single env's
    /// `init_state`), and writes every sub-env's current observation into `obs`.
    #[pyo3(signature = (mask, seeds, obs, init=None))]
    fn reset_some(
        slf: &Bound<'_, Self>,
        py: Python<'_>,
        mask: PyReadonlyArray1<'_, bool>,
        seeds: Option<PyReadonlyArray1<'_, u64>>,
        obs: &Bound<'_, PyAny>,
        init: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        guard(|| {
            let n = shared(slf)?.batch.len();
            let mask = mask
                .as_slice()
                .map_err(|_| param("reset_mask must be C-contiguous"))?;
            let seeds = opt_slice(&seeds, "seeds")?;
            if mask.len() != n || seeds.is_some_and(|s| s.len() != n) {
                return Err(param(format!(
                    "invalid reset_mask or seeds: expected one entry per sub-env, {n} in all"
                )));
            }
            // Every row is checked before any is applied: a bad row changes nothing.
            let starts = init.map(|s| start_states(s, n, mask)).transpose()?;
            let mut this = exclusive(slf)?;
            let this = &mut *this;
            let (integer, batch) = (this.cfg.obs_mode.is_integer(), &mut this.batch);
            if starts.is_none() && !mask.contains(&false) {
                // All of them from their noise: the batch's own reset, in one pass.
                return with_obs(integer, obs, |o| {
                    py.detach(|| batch.reset(seeds, o)).py_err()
                });
            }
            for i in (0..n).filter(|&i| mask[i]) {
                if let Some(seeds) = seeds {
                    let (s, steps, _, pending) = batch.snapshot(i).unwrap_or_default();
                    batch.restore(i, (s, steps, seeds[i], pending)).py_err()?;
                }
                match &starts {
                    Some(starts) => batch.reset_to(i, starts[i]).py_err()?,
                    None => batch.reset_one(i).py_err()?,
                }
            }
            with_obs(integer, obs, |o| batch.observe(o).py_err())
        })
    }

    /// Writes the infos of every sub-env: its raw state (`state`, `(num_envs, 4)` float64),
    /// simulated time since its trial began (`time`, s) and the outcome code of its last step
    /// (`outcome`: running where `terminated` is false or absent, else success or failure by
    /// the state's Table 3 region).
    #[pyo3(signature = (terminated, state, time, outcome))]
    fn fill_info(
        slf: &Bound<'_, Self>,
        terminated: Option<PyReadonlyArray1<'_, bool>>,
        state: &Bound<'_, PyAny>,
        time: &Bound<'_, PyAny>,
        outcome: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        guard(|| {
            let this = shared(slf)?;
            let n = this.batch.len();
            slice_mut!(state: f64);
            slice_mut!(time: f64);
            slice_mut!(outcome: i64);
            let term = opt_slice(&terminated, "terminated")?;
            if state.len() != 4 * n
                || time.len() != n
                || outcome.len() != n
                || term.is_some_and(|t| t.len() != n)
            {
                return Err(param(format!(
                    "info buffers must hold {n} sub-envs (state of shape ({n}, 4))"
                )));
            }
            let subs = this.batch.states().zip(this.batch.times());
            let out = state.chunks_exact_mut(4).zip(time).zip(outcome);
            for (i, ((s, t), ((st, ti), oc))) in subs.zip(out).enumerate() {
                st.copy_from_slice(&s.to_array());
                *ti = t;
                let ended = term.is_some_and(|t| t[i]);
                let o = if ended {
                    Outcome::of(s)
                } else {
                    Outcome::Running
                };
                *oc = i64::from(outcome_code(o));
            }
            Ok(())
        })
    }

    /// Everything the sub-envs need to continue exactly from here: `(states (num_envs, 4)
    /// float64, simulation steps uint32, noise generator states uint64, pending autoresets
    /// bool)`.
    #[allow(clippy::type_complexity)]
    fn snapshot<'py>(
        slf: &Bound<'py, Self>,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<u32>>,
        Bound<'py, PyArray1<u64>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let this = shared(slf)?;
        let n = this.batch.len();
        let snaps: Vec<_> = (0..n)
            .map(|i| this.batch.snapshot(i).unwrap_or_default())
            .collect();
        Ok((
            rows(py, snaps.iter().map(|s| s.0.to_array()))?,
            PyArray1::from_iter(py, snaps.iter().map(|s| s.1)),
            PyArray1::from_iter(py, snaps.iter().map(|s| s.2)),
            PyArray1::from_iter(py, snaps.iter().map(|s| s.3)),
        ))
    }

    /// Continues every sub-env from a `snapshot()`; nothing changes on error.
    fn restore(
        slf: &Bound<'_, Self>,
        states: PyReadonlyArray2<'_, f64>,
        steps: PyReadonlyArray1<'_, u32>,
        rngs: PyReadonlyArray1<'_, u64>,
        pending: PyReadonlyArray1<'_, bool>,
    ) -> PyResult<()> {
        guard(|| {
            let mut this = exclusive(slf)?;
            let n = this.batch.len();
            if states.shape() != [n, 4] || steps.len() != n || rngs.len() != n || pending.len() != n
            {
                return Err(error!(
                    Kind::State,
                    "invalid snapshot: expected {n} sub-envs"
                ));
            }
            let old: Vec<_> = (0..n).filter_map(|i| this.batch.snapshot(i)).collect();
            let (s, k) = (states.as_array(), steps.as_array());
            let (r, p) = (rngs.as_array(), pending.as_array());
            for i in 0..n {
                let snap = (arm_state(s.row(i)), k[i], r[i], p[i]);
                if let Err(e) = this.batch.restore(i, snap) {
                    for (j, o) in old.into_iter().enumerate().take(i) {
                        let _ = this.batch.restore(j, o);
                    }
                    return Err(e).py_err();
                }
            }
            Ok(())
        })
    }

    /// Number of sub-envs.
    #[getter]
    fn num_envs(slf: &Bound<'_, Self>) -> PyResult<usize> {
        Ok(shared(slf)?.batch.len())
    }

    /// Worker threads for large batches.
    #[getter]
    fn threads(slf: &Bound<'_, Self>) -> PyResult<usize> {
        Ok(shared(slf)?.batch.threads())
    }

    /// What the Python env builds its spaces and rates from (see [`layout`]).
    #[getter]
    fn layout<'py>(slf: &Bound<'py, Self>, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        layout(py, &shared(slf)?.cfg)
    }

    /// Bounds `(low, high)` of each continuous observation value over all sub-envs (their
    /// bodies differ, so the widest).
    #[getter]
    fn obs_bounds(slf: &Bound<'_, Self>) -> PyResult<Vec<(f64, f64)>> {
        let this = shared(slf)?;
        let all = this.batch.configs().map(|c| c.obs_bounds());
        let all: Vec<Vec<(f64, f64)>> = all.collect::<Result<_, _>>().py_err()?;
        let widest = |a: Vec<(f64, f64)>, b: Vec<(f64, f64)>| {
            let pairs = a.into_iter().zip(b);
            pairs.map(|(o, n)| (o.0.min(n.0), o.1.max(n.1))).collect()
        };
        Ok(all.into_iter().reduce(widest).unwrap_or_default())
    }
}
