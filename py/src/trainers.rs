//! Python access to the native trainers: the same functions the `evolve` binary calls,
//! with the GIL released, returning plain data.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use twolink_env_core::{ActionSet, ArmParams, ArmState, Integrator, Observed, Outcome, TaskParams};
use twolink_trainers::{LearnConfig, LearnReport, Learner, learn};

use crate::errors::{IntoPy, Kind, err, guard};

/// Outcome codes of `outcomes` arrays: 0 timeout, 1 success, 2 failure.
fn outcome_code(o: Outcome) -> u8 {
    match o {
        Outcome::Running => 0,
        Outcome::Success => 1,
        Outcome::Failure => 2,
    }
}

/// A learning report as a dict of plain values and NumPy arrays.
pub fn report_dict<'py>(py: Python<'py>, r: &LearnReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("fitness", r.fitness)?;
    d.set_item("successes", r.successes)?;
    d.set_item("failures", r.failures)?;
    d.set_item("timeouts", r.timeouts)?;
    d.set_item("steps", r.steps)?;
    let codes: Vec<u8> = r.outcomes.iter().map(|&o| outcome_code(o)).collect();
    d.set_item("outcomes", PyArray1::from_vec(py, codes))?;
    match &r.last_trial {
        Some(samples) => {
            let n = samples.len();
            let t: Vec<f64> = samples.iter().map(|s| s.t).collect();
            let st: Vec<f64> = samples.iter().flat_map(|s| s.state.to_array()).collect();
            let tau: Vec<f64> = samples.iter().flat_map(|s| s.tau).collect();
            let trial = PyDict::new(py);
            trial.set_item("t", PyArray1::from_vec(py, t))?;
            let reshape = |v: Vec<f64>, w: usize| {
                PyArray1::from_vec(py, v)
                    .reshape([n, w])
                    .map_err(|e| err(Kind::Internal, e.to_string()))
            };
            trial.set_item("state", reshape(st, 4)?)?;
            trial.set_item("tau", reshape(tau, 2)?)?;
            d.set_item("last_trial", trial)?;
        }
        None => d.set_item("last_trial", py.None())?,
    }
    Ok(d)
}

/// One Q-learning run (equation 3) from an empty table: the trainers' `learn`.
#[pyfunction]
#[pyo3(name = "learn", signature = (*, stiffness=(0.0, 0.0), damping=(0.0, 0.0), angles=true,
    rates=true, actions="table8", alpha=0.5, gamma=0.9999, epsilon=0.01, trials=20_000,
    dt=0.001, max_steps=10_000, integrator="semi-implicit-euler", seed=0, record=false))]
#[allow(clippy::too_many_arguments)]
fn learn_py<'py>(
    py: Python<'py>,
    stiffness: (f64, f64),
    damping: (f64, f64),
    angles: bool,
    rates: bool,
    actions: &str,
    alpha: f64,
    gamma: f64,
    epsilon: f64,
    trials: u32,
    dt: f64,
    max_steps: u32,
    integrator: &str,
    seed: u64,
    record: bool,
) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let learner = Learner {
            body: ArmParams::default()
                .with_springs(stiffness.0, stiffness.1)
                .with_dampers(damping.0, damping.1),
            observed: Observed { angles, rates },
            actions: actions.parse::<ActionSet>().py_err()?,
        };
        let cfg = LearnConfig {
            alpha,
            gamma,
            epsilon,
            trials,
            task: TaskParams {
                dt,
                max_steps,
                start: ArmState::PAPER_START,
            },
            integrator: integrator.parse::<Integrator>().py_err()?,
        };
        let report = py.detach(|| learn(&learner, &cfg, seed, record)).py_err()?;
        report_dict(py, &report)
    })
}

/// Adds the trainer functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(learn_py, m)?)?;
    Ok(())
}
