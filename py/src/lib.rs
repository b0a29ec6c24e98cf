//! The native module `twolink_ve._core`: thin PyO3 wrappers over `twolink-env-core` (the
//! arm, the task, batched stepping, rendering), `twolink-trainers` (genome, Q-learning,
//! the GA) and `twolink-ve-app` (the run folder). Conversions, errors and GIL release live
//! here; physics, algorithms and files do not.

mod config;
mod env;
mod errors;
mod evolution;
mod flags;
mod trainers;
mod vector;

use pyo3::prelude::*;

/// Panics inside the binding's panic guard: lets the tests check that a Rust panic reaches
/// Python as `InternalError`, never as a crash or a `BaseException`.
#[pyfunction]
fn _panic_for_tests() -> PyResult<()> {
    errors::guard(|| panic!("deliberate panic for the tests"))
}

/// The native core of twolink_ve. Use the package, not this module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<env::CoreEnv>()?;
    m.add_class::<vector::CoreBatch>()?;
    m.add_function(wrap_pyfunction!(config::genome_phenotype, m)?)?;
    m.add_function(wrap_pyfunction!(config::max_steps, m)?)?;
    m.add_function(wrap_pyfunction!(config::defaults, m)?)?;
    m.add_function(wrap_pyfunction!(config::image_size, m)?)?;
    trainers::register(m)?;
    evolution::register(m)?;
    m.add_function(wrap_pyfunction!(flags::parse_run_flags, m)?)?;
    m.add_function(wrap_pyfunction!(flags::evolve_command, m)?)?;
    m.add_function(wrap_pyfunction!(flags::evolve_commands, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    m.add("TORQUE_LIMIT", twolink_env_core::TORQUE_LIMIT)?;
    m.add("BIN_EDGES", twolink_env_core::BIN_EDGES.to_vec())?;
    m.add("PARALLEL_MIN", twolink_env_core::PARALLEL_MIN)?;
    m.add("IN_USE", errors::IN_USE)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
