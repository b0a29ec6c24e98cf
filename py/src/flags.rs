//! The flags of a GA run for `python -m twolink_ve.evolve`, parsed by the `evolve` binary's
//! own declaration (`twolink_ve_app::run_flags`): the same flags, checks, messages and exit
//! codes; the Python driver adds only its executors' flags. Its other commands (`eval`,
//! `compare`, `landscape`) are the binary's own code, run here (`evolve_command`).

use pyo3::prelude::*;
use pyo3::types::PyDict;
use twolink_ve_app::output;
use twolink_ve_app::run_dir::default_base;
use twolink_ve_app::run_flags::{self, RunRequest};

use crate::config::param;
use crate::errors::guard;

/// Parses `args` as `evolve`'s flags of a run. Flags that do not parse, `--help` and
/// `--version` give `{"exit": code, "message": text, "stderr": bool}`: clap's text, to
/// print as it is, and its exit code (2 for bad flags). Flags that parse give `threads`,
/// `quiet` and either `resume` (a folder) or `settings` (the TOML text of the new run's
/// `config.toml`), `out` (a folder: `--out`'s, or the default's base name) and `unique`
/// (whether `out` is the default's base, to which `-2`, `-3`, … may be appended). Settings
/// out of range or an unreadable config file raise `InvalidParameterError`.
#[pyfunction]
#[pyo3(signature = (args, *, prog, about, after_help))]
pub fn parse_run_flags<'py>(
    py: Python<'py>,
    args: Vec<String>,
    prog: &str,
    about: &str,
    after_help: &str,
) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let d = PyDict::new(py);
        let flags = match run_flags::parse(prog, about, after_help, &args) {
            Ok(flags) => flags,
            Err(e) => {
                d.set_item("exit", e.exit_code())?;
                d.set_item("message", e.render().to_string())?;
                d.set_item("stderr", e.use_stderr())?;
                return Ok(d);
            }
        };
        // The error and its causes on one line, `error: cause: cause`, as `evolve` prints it.
        let request = flags
            .request()
            .map_err(|e| param(format!("{:#}", anyhow::Error::new(e))))?;
        d.set_item("threads", flags.threads)?;
        d.set_item("quiet", flags.quiet)?;
        match request {
            RunRequest::Resume(dir) => d.set_item("resume", dir)?,
            RunRequest::New { settings, out } => {
                d.set_item("resume", py.None())?;
                d.set_item("settings", output::settings_toml(&settings))?;
                d.set_item("unique", out.is_none())?;
                let base = || default_base("evolve", Some(settings.seed));
                d.set_item("out", out.unwrap_or_else(base))?;
            }
        }
        Ok(d)
    })
}

/// The `evolve` binary's commands besides the run: `(name, description)` pairs.
#[pyfunction]
pub fn evolve_commands() -> Vec<(String, String)> {
    twolink_ve_app::evolve_cli::commands()
}

/// Runs the `evolve` command line `args` (a command such as `eval` first) as the binary
/// does, with the GIL released: the same output on stdout and stderr, the same files, and
/// its exit code, returned. `prog` names the program in usage and help.
#[pyfunction]
#[pyo3(signature = (args, *, prog))]
pub fn evolve_command(py: Python<'_>, args: Vec<String>, prog: String) -> PyResult<u8> {
    guard(|| {
        let argv = std::iter::once(prog.clone()).chain(args).map(Into::into);
        let argv: Vec<std::ffi::OsString> = argv.collect();
        Ok(py.detach(|| twolink_ve_app::evolve_cli::main(argv, &prog)))
    })
}
