//! `CoreEnv`: one [`Env`] behind the Gymnasium env `twolink_ve.TwoLinkVEEnv`. It converts
//! actions in and observations out; stepping, frame skip, noise and observations are the
//! core's.

use numpy::{PyArray1, PyArray3, PyArrayMethods};
use pyo3::IntoPyObjectExt;
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyFloat, PyInt, PyString, PyTuple};
use twolink_env_core::{
    ActionMode, ArmState, Env, EnvConfig, FAILURE_REWARD, ObsMode, Outcome, SUCCESS_REWARD, Step,
    clip_torque, render,
};

use crate::config::{env_config, invalid, real_array, repr};
use crate::errors::{IntoPy, Kind, err, error, exclusive, guard};

/// One simulated arm with the task, as the Gymnasium env drives it.
#[pyclass(module = "twolink_ve._core", name = "CoreEnv")]
pub struct CoreEnv {
    env: Env,
    /// Whether `reset` has been called.
    has_reset: bool,
    last: Outcome,
    // The modes, read once: every step needs them.
    action_mode: ActionMode,
    obs_mode: ObsMode,
    width: usize,
}

/// The two torques of a continuous action: anything `numpy.asarray` makes two real numbers
/// of, shape (2,): a float32/float64 array (any strides), a sequence, a torch tensor…
pub fn torque_pair(action: &Bound<'_, PyAny>) -> PyResult<[f64; 2]> {
    let bad = |expected: &str| invalid(Kind::Action, "action", action, expected);
    let shape = || bad("two finite torques (N·m), shape (2,)");
    // The common cases first, without a call into NumPy; views honour the strides.
    if let Ok(a) = action.cast::<PyArray1<f32>>() {
        return pair_of(a.readonly().as_array()).ok_or_else(shape);
    }
    if let Ok(a) = action.cast::<PyArray1<f64>>() {
        return pair_of(a.readonly().as_array()).ok_or_else(shape);
    }
    // A pair of Python floats or ints (bools included), as `[0.5, 0]` is written.
    let number = |v: &Bound<'_, PyAny>| {
        (v.is_instance_of::<PyFloat>() || v.is_instance_of::<PyInt>())
            .then(|| v.extract::<f64>().ok())
            .flatten()
    };
    if let Ok([x, y]) = action.extract::<[Bound<'_, PyAny>; 2]>()
        && let (Some(x), Some(y)) = (number(&x), number(&y))
    {
        return Ok([x, y]);
    }
    // Anything else NumPy reads as real numbers: a list, a torch tensor, a float16, integer
    // or bool array; not complex numbers (the imaginary part would be lost), text or dates.
    match real_array(action)? {
        Ok(a) => match a.cast::<PyArray1<f64>>() {
            Ok(a) => pair_of(a.readonly().as_array()).ok_or_else(shape),
            Err(_) => Err(shape()),
        },
        Err(read) => Err(bad(&format!(
            "two finite torques (N·m) as real numbers, not {read}"
        ))),
    }
}

/// The two values of a 1-d array of length 2, as floats.
fn pair_of<T: Copy + Into<f64>>(v: numpy::ndarray::ArrayView1<'_, T>) -> Option<[f64; 2]> {
    (v.len() == 2).then(|| [v[0].into(), v[1].into()])
}

/// A discrete action: a Python or NumPy integer (or a 0-d integer array).
pub fn action_index(action: &Bound<'_, PyAny>, n: usize) -> PyResult<i64> {
    action.extract::<i64>().map_err(|_| {
        error!(
            Kind::Action,
            "invalid action {}: expected an integer from 0 to {}",
            repr(action),
            n.saturating_sub(1)
        )
    })
}

/// What `step` returns, `(obs, reward, terminated, truncated, info)`: pyo3 makes the tuple
/// from its items directly.
type StepResult<'py> = (
    Bound<'py, PyAny>,
    Bound<'py, PyFloat>,
    bool,
    bool,
    Bound<'py, PyDict>,
);

/// The reward as a Python float; the three rewards of Table 3 are made once and shared
/// (floats are immutable), any other sum is made anew.
fn reward_float(py: Python<'_>, r: f64) -> Bound<'_, PyFloat> {
    static REWARDS: PyOnceLock<[Py<PyFloat>; 3]> = PyOnceLock::new();
    let [zero, success, failure] = REWARDS.get_or_init(py, || {
        [0.0, SUCCESS_REWARD, FAILURE_REWARD].map(|v| PyFloat::new(py, v).unbind())
    });
    let cached = if r.to_bits() == 0.0f64.to_bits() {
        zero
    } else if r == SUCCESS_REWARD {
        success
    } else if r == FAILURE_REWARD {
        failure
    } else {
        return PyFloat::new(py, r);
    };
    cached.bind(py).clone()
}

impl CoreEnv {
    /// The observation as a Python object: an int (`index`), an int64 array (`discrete`)
    /// or a float32 array (`continuous`).
    fn observation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (env, w) = (&self.env, self.width);
        match self.obs_mode {
            ObsMode::Index => {
                let mut o = [0i64; 1];
                env.write_int_obs(&mut o);
                o[0].into_bound_py_any(py)
            }
            ObsMode::Discrete => {
                let mut o = [0i64; 4];
                env.write_int_obs(&mut o[..w]);
                Ok(PyArray1::from_slice(py, &o[..w]).into_any())
            }
            ObsMode::Continuous => {
                let mut o = [0f32; 4];
                env.write_float_obs(&mut o[..w]);
                Ok(PyArray1::from_slice(py, &o[..w]).into_any())
            }
        }
    }

    /// `info`: a new dict `{"state": float64 [q1, q2, dq1, dq2], "time": s, "outcome": int
    /// code}` with a new state array, as Gymnasium wants every step's results to be.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let arm = self.env.arm();
        let [state, time, outcome] = info_keys(py);
        let d = info_template(py)?.copy()?;
        d.set_item(state, PyArray1::from_slice(py, &arm.state().to_array()))?;
        d.set_item(time, PyFloat::new(py, arm.time()))?;
        d.set_item(outcome, outcome_code(self.last))?;
        Ok(d)
    }

    /// After a reset of either kind: the trial has begun; returns `(obs, info)`.
    fn started<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        self.has_reset = true;
        self.last = Outcome::Running;
        PyTuple::new(py, [self.observation(py)?, self.info(py)?.into_any()])
    }

    /// `Ok` when a step may be taken; before the first reset, and after a trial ended
    /// (terminated, or truncated by the time limit) until the next, Gymnasium's
    /// `ResetNeeded`.
    #[inline]
    fn ready(&self, py: Python<'_>) -> PyResult<()> {
        let arm = self.env.arm();
        let ended = self.last.is_terminal() || arm.steps() >= arm.task().max_steps;
        if self.has_reset && !ended {
            return Ok(());
        }
        let msg = if self.has_reset {
            "Cannot call `step` after the episode ended (terminated or truncated): call \
             `reset` first."
        } else {
            "Cannot call `step` before `reset`."
        };
        let cls = py.import("gymnasium.error")?.getattr("ResetNeeded")?;
        Err(PyErr::from_value(cls.call1((msg,))?))
    }
}

/// The keys of `info` (interned strings), in order.
fn info_keys(py: Python<'_>) -> [&Bound<'_, PyString>; 3] {
    [
        intern!(py, "state"),
        intern!(py, "time"),
        intern!(py, "outcome"),
    ]
}

/// A dict with the keys of `info` and None values, made once. Copying it and replacing the
/// values costs about two thirds of building the dict key by key (CPython copies the key
/// table whole), and keeps the keys in their order.
fn info_template(py: Python<'_>) -> PyResult<&Bound<'_, PyDict>> {
    static TEMPLATE: PyOnceLock<Py<PyDict>> = PyOnceLock::new();
    let t = TEMPLATE.get_or_try_init(py, || {
        let d = PyDict::new(py);
        for key in info_keys(py) {
            d.set_item(key, py.None())?;
        }
        PyResult::Ok(d.unbind())
    })?;
    Ok(t.bind(py))
}

/// The integer code of an outcome in `info["outcome"]`: 0 running, 1 success, 2 failure
/// (the Python package names them `twolink_ve.Outcome`).
pub const fn outcome_code(o: Outcome) -> u8 {
    match o {
        Outcome::Running => 0,
        Outcome::Success => 1,
        Outcome::Failure => 2,
    }
}

/// What the Python envs build their spaces and rates from, the same for every sub-env of
/// a batch: `obs_mode` (its name), `dt` (simulated time of one env step, `dt ·
/// frame_skip`, s), `obs_width` (values per observation), `obs_nvec` (exclusive upper
/// bounds of integer observations, one per value) and `n_actions` (None for torques).
pub fn layout<'py>(py: Python<'py>, c: &EnvConfig) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("obs_mode", c.obs_mode.name())?;
    d.set_item("dt", c.task.dt * f64::from(c.frame_skip))?;
    d.set_item("obs_width", c.obs_width())?;
    d.set_item("obs_nvec", c.obs_nvec())?;
    d.set_item("n_actions", c.action_mode.n_actions())?;
    Ok(d)
}

#[pymethods]
impl CoreEnv {
    /// Builds the env; every value is validated by the core, and one left out (None) is the
    /// core's default.
    #[new]
    #[pyo3(signature = (*, stiffness=None, damping=None, **options))]
    fn new(
        stiffness: Option<&Bound<'_, PyAny>>,
        damping: Option<&Bound<'_, PyAny>>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        guard(|| {
            let cfg = env_config("CoreEnv.__new__", stiffness, damping, options)?;
            Ok(Self {
                env: Env::new(cfg).py_err()?,
                has_reset: false,
                last: Outcome::Running,
                action_mode: cfg.action_mode,
                obs_mode: cfg.obs_mode,
                width: cfg.obs_width(),
            })
        })
    }

    /// Reseeds the start-noise generator.
    fn seed(slf: &Bound<'_, Self>, seed: u64) -> PyResult<()> {
        exclusive(slf)?.env.seed(seed);
        Ok(())
    }

    /// Starts a trial (the task's start plus noise); returns `(obs, info)`.
    fn reset<'py>(slf: &Bound<'py, Self>, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        guard(|| {
            let mut this = exclusive(slf)?;
            this.env.reset();
            this.started(py)
        })
    }

    /// Starts a trial from `[q1, q2, dq1, dq2]`; returns `(obs, info)`.
    fn reset_to<'py>(
        slf: &Bound<'py, Self>,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        guard(|| {
            let s = state_of(state)?;
            let mut this = exclusive(slf)?;
            this.env.reset_to(s).py_err()?;
            this.started(py)
        })
    }

    /// One env step: `(obs, reward, terminated, truncated, info)`. Before the first reset,
    /// and after a trial ended (terminated or truncated) until the next reset, it raises
    /// `gymnasium.error.ResetNeeded`: stepping on would run the physics outside the task.
    fn step<'py>(
        slf: &Bound<'py, Self>,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<StepResult<'py>> {
        guard(|| {
            let mut this = exclusive(slf)?;
            this.ready(py)?;
            let tau = match this.action_mode {
                ActionMode::Discrete(set) => {
                    let a = action_index(action, set.len())?;
                    set.torque(a).py_err()?
                }
                ActionMode::Continuous => {
                    // Torques are read with no borrow held: reading them may run Python code
                    // (a tensor's or an object's `__array__`) and, meanwhile, other threads,
                    // one of which may end the trial.
                    drop(this);
                    let tau = clip_torque(torque_pair(action)?).py_err()?;
                    this = exclusive(slf)?;
                    this.ready(py)?;
                    tau
                }
            };
            let this = &mut *this;
            let Step {
                outcome,
                reward,
                truncated,
            } = this.env.step(tau);
            this.last = outcome;
            Ok((
                this.observation(py)?,
                reward_float(py, reward),
                outcome.is_terminal(),
                truncated,
                this.info(py)?,
            ))
        })
    }

    /// An RGB image of the arm, shape `(height, width, 3)`, uint8.
    #[pyo3(signature = (width=500, height=500))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        width: i64,
        height: i64,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        guard(|| {
            let size = |v: i64| usize::try_from(v).unwrap_or(0);
            image(py, &self.env, size(width), size(height))
        })
    }

    /// The raw state `[q1, q2, dq1, dq2]` (rad, rad/s), float64.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.env.arm().state().to_array())
    }

    /// Simulated time since the last reset (s).
    #[getter]
    fn time(&self) -> f64 {
        self.env.arm().time()
    }

    /// What the Python env builds its spaces and rates from (see [`layout`]).
    #[getter]
    fn layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        layout(py, &self.env.config())
    }

    /// Bounds `(low, high)` of each continuous observation value (rad, rad/s).
    #[getter]
    fn obs_bounds(&self) -> PyResult<Vec<(f64, f64)>> {
        self.env.config().obs_bounds().py_err()
    }

    /// The torque pairs of the discrete action set (N·m), or None.
    #[getter]
    fn torque_table(&self) -> Option<Vec<(f64, f64)>> {
        match self.env.config().action_mode {
            ActionMode::Discrete(set) => Some(set.pairs().iter().map(|p| (p[0], p[1])).collect()),
            ActionMode::Continuous => None,
        }
    }

    /// The body: `(k1, k2, c1, c2)` (N·m/rad, N·m·s/rad).
    #[getter]
    fn body(&self) -> (f64, f64, f64, f64) {
        let p = self.env.arm().params();
        (p.k1, p.k2, p.c1, p.c2)
    }

    /// Everything needed to continue exactly from here: `(state, steps, rng, has_reset,
    /// last_outcome)`.
    fn snapshot(&self) -> ([f64; 4], u32, u64, bool, &'static str) {
        let (s, n, rng) = self.env.snapshot();
        (s.to_array(), n, rng, self.has_reset, self.last.name())
    }

    /// Continues from a `snapshot()`, after checking that it describes a trial this env can
    /// be in (see `Env::check_snapshot`): a tampered or foreign snapshot is refused with
    /// `InvalidStateError` and nothing changes.
    fn restore(slf: &Bound<'_, Self>, snapshot: &Bound<'_, PyAny>) -> PyResult<()> {
        guard(|| {
            let bad = |why: &str| {
                error!(
                    Kind::State,
                    "invalid env snapshot {}: {why}; expected (state: four finite \
                     numbers, steps: an integer, rng: an integer from 0 to \
                     18446744073709551615, has_reset: a bool, last outcome: \
                     \"running\", \"success\" or \"failure\")",
                    repr(snapshot)
                )
            };
            let (s, n, rng, has_reset, last) = snapshot
                .extract::<([f64; 4], u32, u64, bool, String)>()
                .map_err(|_| bad("not of that form"))?;
            let last = [Outcome::Running, Outcome::Success, Outcome::Failure]
                .into_iter()
                .find(|o| o.name() == last)
                .ok_or_else(|| bad("unknown outcome"))?;
            let state = ArmState::from_array(s);
            let mut this = exclusive(slf)?;
            if !has_reset && (n != 0 || last != Outcome::Running) {
                return Err(bad("a trial that never began has no steps or outcome"));
            }
            this.env.check_snapshot(&state, n, last).py_err()?;
            this.env.restore(state, n, rng).py_err()?;
            this.has_reset = has_reset;
            this.last = last;
            Ok(())
        })
    }
}

/// An RGB image of `env`'s arm, shape `(height, width, 3)`, drawn with the GIL released.
pub fn image<'py>(
    py: Python<'py>,
    env: &Env,
    width: usize,
    height: usize,
) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let (params, state) = (env.arm().params(), env.arm().state());
    let frame = py
        .detach(|| render(params, state, width, height))
        .py_err()?;
    let (h, w) = (frame.height, frame.width);
    PyArray1::from_vec(py, frame.rgb)
        .reshape([h, w, 3])
        .map_err(|e| err(Kind::Internal, e.to_string()))
}

/// A state from a length-4 sequence or array of numbers.
pub fn state_of(state: &Bound<'_, PyAny>) -> PyResult<ArmState> {
    let bad = |read: String| {
        error!(
            Kind::State,
            "invalid state {}: expected four real numbers [q1, q2, dq1, dq2] (rad, \
             rad/s){read}",
            repr(state)
        )
    };
    let a = real_array(state)?.map_err(|read| bad(format!(", not {read}")))?;
    match a.extract::<Vec<f64>>() {
        Ok(v) if v.len() == 4 => Ok(ArmState::from_array([v[0], v[1], v[2], v[3]])),
        _ => Err(bad(String::new())),
    }
}
