//! The exception hierarchy of the package and the conversions into it.
//!
//! ```text
//! TwoLinkError(Exception)                       root: `except twolink_ve.TwoLinkError`
//! ├── InvalidParameterError(TwoLinkError, ValueError)   body, task, mode names, sizes
//! │   └── InvalidGenomeError                             a genome of the wrong form
//! ├── InvalidActionError(TwoLinkError, ValueError)      out of range, NaN, wrong type/shape
//! ├── InvalidStateError(TwoLinkError, ValueError)       a non-finite or out-of-box state
//! └── InternalError(TwoLinkError, RuntimeError)         a bug: a Rust panic, caught
//! ```
//!
//! The classes are made with `type(...)` at import time because `create_exception!` allows
//! only one base, and each must also be the builtin a Python user expects.

use std::panic::{AssertUnwindSafe, catch_unwind};

use pyo3::PyClass;
use pyo3::exceptions::{PyException, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::pyclass::boolean_struct::False;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};
use twolink_env_core::{BatchError, EnvError};
use twolink_trainers::{GenomeError, TrainError};

/// The classes, in the order of [`Kind`].
static CLASSES: PyOnceLock<[Py<PyType>; 6]> = PyOnceLock::new();

/// Which exception class an error maps to.
#[derive(Debug, Clone, Copy)]
pub enum Kind {
    /// `TwoLinkError` itself.
    Root = 0,
    /// `InvalidParameterError`.
    Parameter = 1,
    /// `InvalidGenomeError`.
    Genome = 2,
    /// `InvalidActionError`.
    Action = 3,
    /// `InvalidStateError`.
    State = 4,
    /// `InternalError`.
    Internal = 5,
}

const DOCS: [(&str, &str); 6] = [
    ("TwoLinkError", "Root of every error raised by twolink_ve."),
    (
        "InvalidParameterError",
        "A parameter (body, task, mode, size, seed…) is of the wrong type or out of its range.",
    ),
    (
        "InvalidGenomeError",
        "A genome is not seven genes of the allowed alleles.",
    ),
    (
        "InvalidActionError",
        "An action is out of the action space: wrong type or shape, out of range, or NaN.",
    ),
    (
        "InvalidStateError",
        "A state is not four finite numbers inside the allowed box.",
    ),
    (
        "InternalError",
        "A bug inside the native core (a caught Rust panic). Please report it.",
    ),
];

fn make_classes(py: Python<'_>) -> PyResult<[Py<PyType>; 6]> {
    let type_ = py.get_type::<PyType>();
    let new = |i: usize, bases: Bound<'_, PyTuple>| -> PyResult<Py<PyType>> {
        let (name, doc) = DOCS[i];
        let ns = PyDict::new(py);
        ns.set_item("__doc__", doc)?;
        ns.set_item("__module__", "twolink_ve")?;
        Ok(type_
            .call1((name, bases, ns))?
            .cast_into::<PyType>()?
            .unbind())
    };
    let exc = py.get_type::<PyException>();
    let value = py.get_type::<PyValueError>();
    let runtime = py.get_type::<PyRuntimeError>();
    let root = new(0, PyTuple::new(py, [exc])?)?;
    let r = root.bind(py).clone();
    let param = new(1, PyTuple::new(py, [r.clone(), value.clone()])?)?;
    let genome = new(2, PyTuple::new(py, [param.bind(py).clone()])?)?;
    let action = new(3, PyTuple::new(py, [r.clone(), value.clone()])?)?;
    let state = new(4, PyTuple::new(py, [r.clone(), value])?)?;
    let internal = new(5, PyTuple::new(py, [r, runtime])?)?;
    Ok([root, param, genome, action, state, internal])
}

fn classes(py: Python<'_>) -> PyResult<&[Py<PyType>; 6]> {
    CLASSES.get_or_try_init(py, || make_classes(py))
}

/// The exception class of `kind`.
pub fn class(py: Python<'_>, kind: Kind) -> PyResult<Bound<'_, PyType>> {
    Ok(classes(py)?[kind as usize].bind(py).clone())
}

/// Adds the classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    for ((name, _), class) in DOCS.iter().zip(classes(m.py())?) {
        m.add(*name, class.bind(m.py()))?;
    }
    Ok(())
}

/// A `PyErr` of class `kind` with `msg`.
pub fn err(kind: Kind, msg: impl Into<String>) -> PyErr {
    let msg = msg.into();
    Python::attach(|py| match class(py, kind) {
        Ok(ty) => PyErr::from_type(ty, msg),
        Err(e) => e,
    })
}

/// `err(kind, format!(...))`: a `PyErr` of class `kind` with the formatted message.
macro_rules! error {
    ($kind:expr, $($message:tt)+) => {
        $crate::errors::err($kind, format!($($message)+))
    };
}
pub(crate) use error;

fn env_kind(e: &EnvError) -> Kind {
    match e {
        EnvError::InvalidParameter { .. }
        | EnvError::StepTooLong { .. }
        | EnvError::StepCount { .. }
        | EnvError::UnknownName { .. }
        | EnvError::InvalidCount { .. }
        | EnvError::WrongLength { .. }
        | EnvError::WrongObsType { .. }
        | EnvError::MismatchedConfig { .. }
        | EnvError::IndexOutOfRange { .. } => Kind::Parameter,
        EnvError::InvalidState { .. } | EnvError::StepsOutOfRange { .. } => Kind::State,
        EnvError::InvalidAction { .. } | EnvError::InvalidTorque { .. } => Kind::Action,
    }
}

/// A core error on its way to Python (the orphan rule forbids `From<EnvError> for PyErr`
/// here).
#[derive(Debug)]
pub struct CoreError(pub PyErr);

impl From<CoreError> for PyErr {
    fn from(e: CoreError) -> Self {
        e.0
    }
}

impl From<EnvError> for CoreError {
    fn from(e: EnvError) -> Self {
        CoreError(err(env_kind(&e), e.to_string()))
    }
}

impl From<BatchError> for CoreError {
    fn from(e: BatchError) -> Self {
        CoreError(err(env_kind(&e.source), e.to_string()))
    }
}

impl From<GenomeError> for CoreError {
    fn from(e: GenomeError) -> Self {
        CoreError(err(Kind::Genome, e.to_string()))
    }
}

impl From<TrainError> for CoreError {
    fn from(e: TrainError) -> Self {
        let kind = match &e {
            TrainError::Genome(_) => Kind::Genome,
            TrainError::Env(inner) | TrainError::StepTooLongForGenes(inner) => env_kind(inner),
            _ => Kind::Parameter,
        };
        CoreError(err(kind, e.to_string()))
    }
}

/// Shorthand: convert a core result.
pub trait IntoPy<T> {
    /// The result with its error converted for Python.
    fn py_err(self) -> PyResult<T>;
}

impl<T, E: Into<CoreError>> IntoPy<T> for Result<T, E> {
    #[inline]
    fn py_err(self) -> PyResult<T> {
        self.map_err(|e| e.into().0)
    }
}

/// Runs `f`, turning a Rust panic into `InternalError` instead of pyo3's `PanicException`
/// (a `BaseException` that `except Exception` would not catch).
#[inline]
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_owned());
            Err(error!(
                Kind::Internal,
                "internal error in the native core: {what}"
            ))
        }
    }
}

/// The env behind `slf`, borrowed for a change: a `TwoLinkError` that says so when another
/// thread is using it (pyo3 would raise a bare `RuntimeError: Already borrowed`).
#[inline]
pub fn exclusive<'py, T: PyClass<Frozen = False>>(
    slf: &Bound<'py, T>,
) -> PyResult<PyRefMut<'py, T>> {
    slf.try_borrow_mut().map_err(|_| in_use())
}

/// The env behind `slf`, borrowed to read it; see [`exclusive`].
#[inline]
pub fn shared<'py, T: PyClass>(slf: &Bound<'py, T>) -> PyResult<PyRef<'py, T>> {
    slf.try_borrow().map_err(|_| in_use())
}

/// What a call on an env that another thread is inside gets (the Python vector env's
/// methods of several native calls say it too).
pub const IN_USE: &str = "this env is in use by another thread: an env is not shared between \
                          threads (give each thread its own env, or hold a lock around every \
                          call)";

fn in_use() -> PyErr {
    err(Kind::Root, IN_USE)
}
