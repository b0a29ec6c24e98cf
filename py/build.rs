//! Sets PyO3's interpreter cfgs (`Py_GIL_DISABLED`, `PyPy`, …) for this crate: `fresh`
//! reuses objects only where reference counts are exact under the GIL.

fn main() {
    pyo3_build_config::use_pyo3_cfgs();
}
