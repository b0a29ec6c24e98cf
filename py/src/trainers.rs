//! Python access to the native learners: one learning run and the GA's fitness of one
//! genome, the functions the `evolve` binary calls, with the GIL released, returning plain
//! data.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use twolink_env_core::{Observed, max_steps_for};
use twolink_trainers::{
    Budget, LearnConfig, LearnReport, Learner, MAX_TRIALS, evaluate_genome, learn, learn_for,
};

use crate::config::{
    body, flag, given, option, param, parse_genome, positive, read_into, read_options, real, whole,
};
use crate::env::outcome_code;
use crate::errors::{IntoPy, guard};
use crate::vector::matrix;

/// A learning report as a dict: its serde fields (the figures), then the trials as NumPy
/// arrays.
fn report_dict<'py>(py: Python<'py>, r: &LearnReport) -> PyResult<Bound<'py, PyDict>> {
    let d = pythonize::pythonize(py, r)?.cast_into::<PyDict>()?;
    let codes: Vec<u8> = r.outcomes.iter().map(|&o| outcome_code(o)).collect();
    d.set_item("outcomes", PyArray1::from_vec(py, codes))?;
    d.set_item("lengths", PyArray1::from_slice(py, &r.lengths))?;
    if !r.greedy.is_empty() {
        let g = PyDict::new(py);
        let at: Vec<u64> = r.greedy.iter().map(|e| e.env_steps).collect();
        let codes: Vec<u8> = r.greedy.iter().map(|e| outcome_code(e.outcome)).collect();
        let lengths: Vec<u32> = r.greedy.iter().map(|e| e.steps).collect();
        g.set_item("env_steps", PyArray1::from_vec(py, at))?;
        g.set_item("outcomes", PyArray1::from_vec(py, codes))?;
        g.set_item("lengths", PyArray1::from_vec(py, lengths))?;
        d.set_item("greedy", g)?;
    }
    match &r.last_trial {
        Some(samples) => {
            let n = samples.len();
            let t: Vec<f64> = samples.iter().map(|s| s.t).collect();
            let st: Vec<f64> = samples.iter().flat_map(|s| s.state.to_array()).collect();
            let tau: Vec<f64> = samples.iter().flat_map(|s| s.tau).collect();
            let trial = PyDict::new(py);
            trial.set_item("t", PyArray1::from_vec(py, t))?;
            trial.set_item("state", matrix(py, st, [n, 4])?)?;
            trial.set_item("tau", matrix(py, tau, [n, 2])?)?;
            d.set_item("last_trial", trial)?;
        }
        None => d.set_item("last_trial", py.None())?,
    }
    Ok(d)
}

type Arg<'a, 'py> = Option<&'a Bound<'py, PyAny>>;

/// The learner's settings of Table 2 from the options `func` was given (`_LearnOptions`),
/// each left out (or None) the trainers' default; another name is refused as Python
/// refuses an unknown keyword.
fn learn_config(
    func: &str,
    options: Option<&Bound<'_, PyDict>>,
    max_trials: u32,
) -> PyResult<LearnConfig> {
    let mut c = LearnConfig::default();
    // The time limit in seconds, the core's one check of it against `dt` (the default
    // `max_steps · dt` at any dt).
    let mut max_time = f64::from(c.task.max_steps) * c.task.dt;
    let trials_of = |name: &str, v: &Bound<'_, PyAny>| positive(name, v, max_trials.into());
    read_options(func, options, |n, v| match n {
        "alpha" => read_into(&mut c.alpha, n, v, real),
        "gamma" => read_into(&mut c.gamma, n, v, real),
        "epsilon" => read_into(&mut c.epsilon, n, v, real),
        "trials" => read_into(&mut c.trials, n, v, trials_of),
        "dt" => read_into(&mut c.task.dt, n, v, real),
        "max_time" => read_into(&mut max_time, n, v, real),
        "integrator" => read_into(&mut c.integrator, n, v, option),
        _ => Ok(false),
    })?;
    c.task.max_steps = max_steps_for(max_time, c.task.dt).py_err()?;
    Ok(c)
}

/// A seed, 0 when left out.
fn seed_arg(name: &str, v: Arg<'_, '_>) -> PyResult<u64> {
    given(name, v, 0, |name, v| whole(name, v, u64::MAX))
}

/// One Q-learning run (equation 3) from an empty table: the trainers' `learn`. Every
/// argument left out is the trainers' default (the bare arm, both variables observed,
/// Table 8's actions, the learner of Table 2).
#[pyfunction]
#[pyo3(name = "learn", signature = (*, stiffness=None, damping=None, angles=None,
    rates=None, actions=None, seed=None, record=None, budget=None, greedy_every=None,
    **options))]
#[allow(clippy::too_many_arguments)]
fn learn_py<'py>(
    py: Python<'py>,
    stiffness: Arg<'_, 'py>,
    damping: Arg<'_, 'py>,
    angles: Option<bool>,
    rates: Option<bool>,
    actions: Arg<'_, 'py>,
    seed: Arg<'_, 'py>,
    record: Arg<'_, 'py>,
    budget: Arg<'_, 'py>,
    greedy_every: Arg<'_, 'py>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let d = Learner::paper_comparison();
        let learner = Learner {
            body: body(stiffness, damping, d.body)?,
            observed: Observed {
                angles: angles.unwrap_or(d.observed.angles),
                rates: rates.unwrap_or(d.observed.rates),
            },
            actions: given("actions", actions, d.actions, option)?,
        };
        let cfg = learn_config("learn", options, u32::MAX)?;
        let seed = seed_arg("seed", seed)?;
        let record = given("record", record, false, flag)?;
        let steps = |name: &str, v: &Bound<'_, PyAny>| positive(name, v, u64::MAX).map(Some);
        let budget = given("budget", budget, None, steps)?;
        let greedy_every = given("greedy_every", greedy_every, None, steps)?;
        let report = match budget {
            None if greedy_every.is_some() => {
                return Err(param(
                    "greedy_every needs a budget: greedy trials are placed in env steps",
                ));
            }
            None => py.detach(|| learn(&learner, &cfg, seed, record)),
            Some(_) if record => {
                return Err(param(
                    "record=True needs a trial count, not a budget: a budget may cut the \
                     last trial",
                ));
            }
            Some(steps) => {
                let budget = Budget {
                    steps,
                    greedy_every,
                };
                py.detach(|| learn_for(&learner, &cfg, seed, &budget))
            }
        };
        report_dict(py, &report.py_err()?)
    })
}

/// The GA's fitness of ``genome``, exactly as ``evolve`` computes it: one learning run
/// from an empty table, seeded from ``run_seed`` and the genome (a genome that cannot act
/// is simulated once and counted ``trials`` times, which is exact). Returns the same
/// fields as :func:`learn`, plus ``genome``.
///
/// Every option left out (or None) is the trainers' default (Table 2): ``trials``,
/// ``alpha``, ``gamma``, ``epsilon``, ``dt`` (s), ``max_time`` (s), ``integrator``,
/// ``run_seed`` (0) and ``record`` (False).
#[pyfunction]
#[pyo3(name = "evaluate_genome", signature = (genome, *, run_seed=None, record=None,
    **options))]
fn evaluate_genome_py<'py>(
    py: Python<'py>,
    genome: &Bound<'py, PyAny>,
    run_seed: Arg<'_, 'py>,
    record: Arg<'_, 'py>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let g = parse_genome(genome)?;
        let cfg = learn_config("evaluate_genome", options, MAX_TRIALS)?;
        let run_seed = seed_arg("run_seed", run_seed)?;
        let record = given("record", record, false, flag)?;
        let report = py
            .detach(|| evaluate_genome(&g, &cfg, run_seed, record))
            .py_err()?;
        let d = report_dict(py, &report)?;
        d.set_item("genome", g.to_string())?;
        Ok(d)
    })
}

/// Adds the trainer functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(learn_py, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_genome_py, m)?)?;
    Ok(())
}
