//! From Python arguments to an [`EnvConfig`]. The binding reads each argument's type — a
//! number, an integer of the width the core stores, a name of one of the core's options —
//! and names the argument when it is of the wrong type; every range is the core's
//! (`EnvConfig::validate`, `max_steps_for`). An argument left out takes the core's default.

use std::fmt::Display;
use std::str::FromStr;

use numpy::{PyArrayDescrMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyByteArray, PyBytes, PyDict, PyString};
use twolink_env_core::{ArmParams, EnvConfig, EnvError, IMAGE_SIDE};
use twolink_trainers::{Genome, LearnConfig};

use crate::errors::{IntoPy, Kind, err, error, guard};

pub fn repr(v: &Bound<'_, PyAny>) -> String {
    v.repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// An array's shape as Python writes it: `(10, 7)`, `(3,)`.
pub fn shape(a: &Bound<'_, PyUntypedArray>) -> String {
    a.getattr("shape")
        .map(|s| repr(&s))
        .unwrap_or_else(|_| format!("{:?}", a.shape()))
}

/// Bad input: a `TwoLinkError` (a `ValueError`) with `msg`.
pub fn param(msg: impl Into<String>) -> PyErr {
    err(Kind::Parameter, msg)
}

/// Bad input of `kind`: "invalid WHAT VALUE: expected EXPECTED", the value as Python writes it.
pub fn invalid(kind: Kind, what: &str, v: &Bound<'_, PyAny>, expected: impl Display) -> PyErr {
    error!(kind, "invalid {what} {}: expected {expected}", repr(v))
}

/// A keyword argument of the wrong type or out of range: "invalid parameter `NAME` = VALUE:
/// expected EXPECTED".
pub fn bad_arg(name: &str, v: &Bound<'_, PyAny>, expected: impl Display) -> PyErr {
    invalid(
        Kind::Parameter,
        &format!("parameter `{name}` ="),
        v,
        expected,
    )
}

/// A name of one of the core's options (observation mode, action mode, integrator), parsed
/// by the core; an unknown name, or a value that is not a string, is refused with the
/// accepted names the core gives. (A `FromPyObject` type could not name the argument in its
/// message.)
pub fn option<T: FromStr<Err = EnvError>>(name: &str, v: &Bound<'_, PyAny>) -> PyResult<T> {
    let given = v.cast::<PyString>().ok().map(|s| s.to_str()).transpose()?;
    // Not a string: parsed as "", which names no option, for the core's names.
    match given.unwrap_or_default().parse::<T>() {
        Ok(t) if given.is_some() => Ok(t),
        Err(EnvError::UnknownName { expected, .. }) => {
            Err(bad_arg(name, v, format_args!("one of {expected}")))
        }
        _ => Err(bad_arg(name, v, "a string")),
    }
}

/// `numbers.Real`, the class of every real number Python and NumPy make.
fn real_class(py: Python<'_>) -> PyResult<&Bound<'_, PyAny>> {
    static REAL: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    REAL.import(py, "numbers", "Real")
}

/// The number `v` as a float, finite or not (the core checks the range): any real number
/// (an int, a float, a NumPy scalar…), not a bool or a string.
pub fn real(name: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    if v.is_instance_of::<PyBool>() || !v.is_instance(real_class(v.py())?)? {
        return Err(bad_arg(name, v, "a number"));
    }
    v.extract::<f64>().map_err(|_| {
        // An integer too large for a float (10**400).
        bad_arg(name, v, "a number within the float range")
    })
}

/// Torques as NumPy reads `v`, as a float64 array of any shape, when they are real numbers:
/// bools, integers, floats, or objects that are `numbers.Real`. Otherwise the inner `Err`
/// says what NumPy read instead: the dtype (complex numbers, text, dates…) or no array.
pub fn real_array<'py>(v: &Bound<'py, PyAny>) -> PyResult<Result<Bound<'py, PyAny>, String>> {
    let py = v.py();
    let numpy = py.import(intern!(py, "numpy"))?;
    let a = match numpy.getattr(intern!(py, "asarray"))?.call1((v,)) {
        Ok(a) => a,
        Err(e) => {
            return Ok(Err(format!(
                "an object NumPy cannot read as an array ({e})"
            )));
        }
    };
    let dtype = a.cast::<PyUntypedArray>()?.dtype();
    let real = match dtype.kind() {
        b'b' | b'i' | b'u' | b'f' => true,
        b'O' => {
            let real = real_class(py)?;
            let mut all = true;
            for x in a.call_method0(intern!(py, "ravel"))?.try_iter()? {
                all &= x?.is_instance(real)?;
            }
            all
        }
        _ => false,
    };
    if !real {
        return Ok(Err(format!("a {dtype} array")));
    }
    // An integer beyond the float range (10**400) is real but no float.
    Ok(
        a.call_method1(intern!(py, "astype"), (intern!(py, "float64"),))
            .map_err(|e| format!("numbers beyond the float range ({e})")),
    )
}

/// Two numbers, as `stiffness=(k1, k2)` is given.
pub fn pair(name: &str, v: &Bound<'_, PyAny>) -> PyResult<[f64; 2]> {
    let [a, b] =
        two(v).ok_or_else(|| bad_arg(name, v, format_args!("two numbers ({name}1, {name}2)")))?;
    Ok([
        real(&format!("{name}[0]"), &a)?,
        real(&format!("{name}[1]"), &b)?,
    ])
}

/// The two items of `v` (a pair, a list of two, an array of two…), or None when it is a
/// string or does not hold exactly two. A third item is enough to refuse: an endless
/// iterator is never drained.
fn two<'py>(v: &Bound<'py, PyAny>) -> Option<[Bound<'py, PyAny>; 2]> {
    if v.is_instance_of::<PyString>() {
        return None;
    }
    let items = v
        .try_iter()
        .ok()?
        .take(3)
        .collect::<PyResult<Vec<_>>>()
        .ok()?;
    items.try_into().ok()
}

/// An integer from `lo` to `hi` as the type `T` the core stores it in (a count, a seed, a
/// size the binding allots): not a bool, a float or a string. The message of a value that
/// does not fit `T` (`-1`, `2**70`) says the same range as of one that fits but is out of it.
pub fn integer<T: TryFrom<u64>>(name: &str, v: &Bound<'_, PyAny>, lo: u64, hi: u64) -> PyResult<T> {
    let n = int::<u64>(v)
        .filter(|n| (lo..=hi).contains(n))
        .ok_or_else(|| bad_arg(name, v, format_args!("an integer from {lo} to {hi}")))?;
    T::try_from(n).map_err(|_| error!(Kind::Internal, "`{name}` = {n} does not fit"))
}

/// `v` as an integer of type `T`, when it is one that `T` holds and no bool (which Python
/// counts as an integer).
pub fn int<'a, 'py, T: FromPyObject<'a, 'py>>(v: &'a Bound<'py, PyAny>) -> Option<T> {
    if v.is_instance_of::<PyBool>() {
        return None;
    }
    v.extract().ok()
}

/// An integer from 0 to `hi`, the largest the core's type `T` stores (a seed, a size, a
/// thread count): the core checks its range.
pub fn whole<T: TryFrom<u64>>(name: &str, v: &Bound<'_, PyAny>, hi: u64) -> PyResult<T> {
    integer(name, v, 0, hi)
}

/// The argument `name` as `read` reads it, or `default` when it is left out (None).
pub fn given<T>(
    name: &str,
    v: Option<&Bound<'_, PyAny>>,
    default: T,
    read: impl FnOnce(&str, &Bound<'_, PyAny>) -> PyResult<T>,
) -> PyResult<T> {
    v.map_or(Ok(default), |v| read(name, v))
}

/// A `str` (or, where `bytes` are allowed, UTF-8 bytes) such as a TOML or JSON text.
pub fn text(name: &str, v: &Bound<'_, PyAny>, bytes: bool, what: &str) -> PyResult<String> {
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(s.to_str()?.to_owned());
    }
    if bytes && let Ok(b) = v.cast::<PyBytes>() {
        return Ok(String::from_utf8_lossy(b.as_bytes()).into_owned());
    }
    Err(error!(
        Kind::Parameter,
        "invalid {name} {}: expected {what}",
        type_name(v)
    ))
}

/// A path: a `str` or an `os.PathLike`.
pub fn path(name: &str, v: &Bound<'_, PyAny>) -> PyResult<std::path::PathBuf> {
    if (v.is_instance_of::<PyString>() || v.hasattr("__fspath__")?)
        && let Ok(p) = v.extract::<std::path::PathBuf>()
    {
        return Ok(p);
    }
    Err(invalid(Kind::Parameter, name, v, "a path"))
}

/// A strict bool (not 0 or 1).
pub fn flag(name: &str, v: &Bound<'_, PyAny>) -> PyResult<bool> {
    v.cast::<PyBool>()
        .map(|b| b.is_true())
        .map_err(|_| invalid(Kind::Parameter, name, v, "True or False"))
}

/// A callable, e.g. a callback.
pub fn callable<'a, 'py>(name: &str, v: &'a Bound<'py, PyAny>) -> PyResult<&'a Bound<'py, PyAny>> {
    if v.is_callable() {
        return Ok(v);
    }
    Err(invalid(Kind::Parameter, name, v, "a callable"))
}

/// The name of `v`'s type, for a message about a value of the wrong kind.
pub fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// An integer from 1 to `hi` (a count the core also checks is at least 1, up to what its
/// type `T` or its own bound holds).
pub fn positive<T: TryFrom<u64>>(name: &str, v: &Bound<'_, PyAny>, hi: u64) -> PyResult<T> {
    integer(name, v, 1, hi)
}

/// A step count, stored by the core as a `u32`.
pub fn count(name: &str, v: &Bound<'_, PyAny>) -> PyResult<u32> {
    positive(name, v, u64::from(u32::MAX))
}

/// Option `name` = `v` into `slot` as `read` reads it; None keeps the default there.
pub fn read_into<T>(
    slot: &mut T,
    name: &str,
    v: &Bound<'_, PyAny>,
    read: impl FnOnce(&str, &Bound<'_, PyAny>) -> PyResult<T>,
) -> PyResult<bool> {
    if !v.is_none() {
        *slot = read(name, v)?;
    }
    Ok(true)
}

/// The body of `stiffness` and `damping` (pairs of real numbers, N·m/rad and N·m·s/rad),
/// `default`'s gains where one is left out.
pub fn body(
    stiffness: Option<&Bound<'_, PyAny>>,
    damping: Option<&Bound<'_, PyAny>>,
    default: ArmParams,
) -> PyResult<ArmParams> {
    let [k1, k2] = given("stiffness", stiffness, [default.k1, default.k2], pair)?;
    let [c1, c2] = given("damping", damping, [default.c1, default.c2], pair)?;
    Ok(default.with_springs(k1, k2).with_dampers(c1, c2))
}

/// Reads each option of the `**options` given to `func` with `read(name, value)`, which
/// returns false for a name it does not know (each known name is written once, in its
/// `read`): that one is refused as Python refuses a keyword argument `func` does not take, a
/// `TypeError`, "`func`() got an unexpected keyword argument …", even as None.
pub fn read_options(
    func: &str,
    options: Option<&Bound<'_, PyDict>>,
    mut read: impl FnMut(&str, &Bound<'_, PyAny>) -> PyResult<bool>,
) -> PyResult<()> {
    for (k, v) in options.into_iter().flat_map(|o| o.iter()) {
        if !read(&k.extract::<String>()?, &v)? {
            return Err(PyTypeError::new_err(format!(
                "{func}() got an unexpected keyword argument {}",
                repr(&k)
            )));
        }
    }
    Ok(())
}

/// The validated configuration of a body and the options given to `func`, each left out
/// (or None) the core's default: the names of `_EnvOptions` in the stub.
pub fn env_config(
    func: &str,
    stiffness: Option<&Bound<'_, PyAny>>,
    damping: Option<&Bound<'_, PyAny>>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<EnvConfig> {
    let boolean = |_: &str, v: &Bound<'_, PyAny>| v.extract::<bool>();
    let d = EnvConfig::default();
    let mut c = EnvConfig {
        params: body(stiffness, damping, d.params)?,
        ..d
    };
    read_options(func, options, |n, v| match n {
        "angles" => read_into(&mut c.observed.angles, n, v, boolean),
        "rates" => read_into(&mut c.observed.rates, n, v, boolean),
        "obs_mode" => read_into(&mut c.obs_mode, n, v, option),
        "actions" => read_into(&mut c.action_mode, n, v, option),
        "integrator" => read_into(&mut c.integrator, n, v, option),
        "dt" => read_into(&mut c.task.dt, n, v, real),
        "max_steps" => read_into(&mut c.task.max_steps, n, v, count),
        "frame_skip" => read_into(&mut c.frame_skip, n, v, count),
        "start_noise" => read_into(&mut c.start_noise, n, v, real),
        _ => Ok(false),
    })?;
    // Name the keyword argument beside the core's field name (k1 is `stiffness[0]`…).
    if let Err(e) = c.params.validate() {
        let arg = match &e {
            EnvError::InvalidParameter { name, .. } => match *name {
                "k1" | "k2" => " (from `stiffness` = (k1, k2), N·m/rad)",
                "c1" | "c2" => " (from `damping` = (c1, c2), N·m·s/rad)",
                _ => "",
            },
            _ => "",
        };
        return Err(param(format!("{e}{arg}")));
    }
    c.validate().py_err()?;
    Ok(c)
}

/// Parses a genome given as a string ("0007845", "0,0,0,7,8,4,5") or a sequence of ints.
/// A `twolink_ve.Genome` (anything with `genes`) is read by its genes.
pub fn parse_genome(genome: &Bound<'_, PyAny>) -> PyResult<Genome> {
    if let Ok(s) = genome.extract::<String>() {
        return s.parse::<Genome>().py_err();
    }
    if let Ok(genes) = genome.getattr("genes") {
        return parse_genome(&genes);
    }
    // Bytes are a sequence of integers too, but never genes: `b"0007845"` is refused as
    // no string rather than read as genes 48, 48, ...
    let bytes = genome.is_instance_of::<PyBytes>() || genome.is_instance_of::<PyByteArray>();
    if !bytes && let Ok(items) = genome.extract::<Vec<Bound<'_, PyAny>>>() {
        let ints: Option<Vec<i128>> = items.iter().map(int::<i128>).collect();
        if let Some(ints) = ints {
            let Ok(genes) = ints
                .into_iter()
                .map(i64::try_from)
                .collect::<Result<Vec<_>, _>>()
            else {
                return Err(error!(
                    Kind::Genome,
                    "invalid genome {}: a gene does not fit an integer (expected 0 or 1 for \
                     genes 1 to 3, 0 to 9 for genes 4 to 7)",
                    genome.repr()?
                ));
            };
            return Genome::from_ints(&genes).py_err();
        }
    }
    Err(error!(
        Kind::Genome,
        "invalid genome {}: expected a string such as \"0007845\" or a sequence of 7 integers",
        genome.repr()?
    ))
}

/// An image size `(width, height)` in pixels, as `render_size` is given; the core checks
/// its range.
#[pyfunction]
pub fn image_size(size: &Bound<'_, PyAny>) -> PyResult<(usize, usize)> {
    guard(|| {
        let [w, h] = two(size).ok_or_else(|| {
            invalid(
                Kind::Parameter,
                "render_size",
                size,
                "(width, height) in pixels",
            )
        })?;
        // The core's range, said alike for a side that is no integer, does not fit or is
        // out of range.
        let (lo, hi) = (*IMAGE_SIDE.start(), *IMAGE_SIDE.end());
        let side = |name: &str, v: &Bound<'_, PyAny>| {
            let n = int::<usize>(v).filter(|n| IMAGE_SIDE.contains(n));
            n.ok_or_else(|| {
                bad_arg(
                    name,
                    v,
                    format_args!(
                        "an image size from {lo} to {hi} pixels (from `render_size` = (width, \
                         height))"
                    ),
                )
            })
        };
        Ok((side("width", &w)?, side("height", &h)?))
    })
}

/// The phenotype of a genome as plain data: `(genes, angles, rates, actions, stiffness,
/// damping)`, exactly as the GA builds its learner.
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn genome_phenotype(
    genome: &Bound<'_, PyAny>,
) -> PyResult<(Vec<i64>, bool, bool, String, (f64, f64), (f64, f64))> {
    guard(|| {
        let g = parse_genome(genome)?;
        let p = g.phenotype();
        Ok((
            Vec::<i64>::from(g),
            p.observed.angles,
            p.observed.rates,
            p.actions.name().to_owned(),
            (p.body.k1, p.body.k2),
            (p.body.c1, p.body.c2),
        ))
    })
}

/// The step count of a time limit of `max_time` seconds at time step `dt` (s): the core's
/// one check of both and of the count (from 1 to 4294967295).
#[pyfunction]
pub fn max_steps(max_time: &Bound<'_, PyAny>, dt: &Bound<'_, PyAny>) -> PyResult<u32> {
    guard(|| {
        let dt = real("dt", dt)?;
        twolink_env_core::max_steps_for(real("max_time", max_time)?, dt).py_err()
    })
}

/// The core's defaults of every env and learner argument (`EnvConfig::default()`,
/// `LearnConfig::default()`), for the Python signatures to read instead of restating them:
/// `stiffness`, `damping` (pairs), `angles`, `rates` (bools), `obs_mode`, `actions`,
/// `integrator` (names), `dt` (s), `max_steps`, `max_time` (s, `max_steps · dt`),
/// `frame_skip`, `start_noise` (rad, rad/s); `alpha`, `gamma`, `epsilon`, `trials`. A new
/// dict on every call.
#[pyfunction]
pub fn defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = EnvConfig::default();
    let l = LearnConfig::default();
    let out = PyDict::new(py);
    out.set_item("stiffness", (d.params.k1, d.params.k2))?;
    out.set_item("damping", (d.params.c1, d.params.c2))?;
    out.set_item("angles", d.observed.angles)?;
    out.set_item("rates", d.observed.rates)?;
    out.set_item("obs_mode", d.obs_mode.name())?;
    out.set_item("actions", d.action_mode.name())?;
    out.set_item("integrator", d.integrator.name())?;
    out.set_item("dt", d.task.dt)?;
    out.set_item("max_steps", d.task.max_steps)?;
    out.set_item("max_time", f64::from(d.task.max_steps) * d.task.dt)?;
    out.set_item("frame_skip", d.frame_skip)?;
    out.set_item("start_noise", d.start_noise)?;
    out.set_item("alpha", l.alpha)?;
    out.set_item("gamma", l.gamma)?;
    out.set_item("epsilon", l.epsilon)?;
    out.set_item("trials", l.trials)?;
    Ok(out)
}
