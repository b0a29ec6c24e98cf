//! The GA driven from Python: `Evolution` (a whole run: GA, fitness cache, history,
//! checkpoint, and the generation loop), `RunDir` (the run folder of the `evolve` binary)
//! and `evaluate_genomes` (many genomes on a thread pool, the unit of work a cluster task
//! runs). Each wraps the trainers' type of the same name and is what the Python package
//! exports; the binding reads the type of each argument, the trainers check its range.

use std::ops::ControlFlow;
use std::sync::{Mutex, MutexGuard, TryLockError};

use numpy::{PyArray1, PyArray2, PyArrayDescrMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::type_object::PyTypeCheck;
use pyo3::types::{PyByteArray, PyBytes, PyDict, PyFrozenSet, PyMapping, PySet, PyString};
use pythonize::pythonize;
use serde::Serialize;
use twolink_trainers::{
    Evaluate, Evaluation, Evaluator, Evolution, EvolveSettings, GENOME_LEN, GenerationRecord,
    Genome, Learning, MAX_POPULATION, MAX_THREADS, MAX_TRIALS, TrainError,
};
use twolink_ve_app::output::{self, GenomeSummary, OutputError};
use twolink_ve_app::run_dir::{RunDir, RunError};

use crate::config::{
    bad_arg, callable, flag, given, int, invalid, option, param, parse_genome, path, positive,
    real, repr, shape, text, type_name, whole,
};
use crate::errors::{CoreError, IntoPy, Kind, err, error, guard};
use crate::vector::matrix;

/// A file error of the run folder: bad input (`Parameter`) when opening or creating, a
/// failure of the run (`Root`) when writing during it or when the machine failed (a full
/// disk, an I/O error), whenever that is.
fn output_err(e: OutputError, kind: Kind) -> PyErr {
    let kind = if e.machine_failed() { Kind::Root } else { kind };
    err(kind, e.to_string())
}

fn run_err(e: RunError, kind: Kind) -> PyErr {
    match e {
        RunError::Train(t) => CoreError::from(t).0,
        RunError::Output(o) => output_err(o, kind),
        // Another run's state given to a folder, or a folder that holds a run given to a new
        // one: bad input, whenever it is written.
        e @ (RunError::OtherRun { .. } | RunError::HoldsRun { .. }) => {
            err(Kind::Parameter, e.to_string())
        }
    }
}

/// Genomes as a `(n, 7)` uint8 array, one row per genome.
fn genomes_array<'py>(py: Python<'py>, genomes: &[Genome]) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let flat: Vec<u8> = genomes.iter().flat_map(Genome::genes).collect();
    matrix(py, flat, [genomes.len(), GENOME_LEN])
}

/// The keys of an evaluations dict: `genomes` (n, 7), then one integer per genome each.
const EVALUATION_KEYS: [&str; 6] = [
    "genomes",
    "fitness",
    "successes",
    "failures",
    "timeouts",
    "steps",
];

/// The items of `v`, a sequence or an array that `fits` (read through `tolist`), or bad
/// input of `kind`, "invalid WHAT …: expected EXPECTED". Text (which Python iterates letter
/// by letter), a set or a mapping (in no order; a mapping's keys, not its values) is none.
fn items<'py>(
    v: &Bound<'py, PyAny>,
    fits: impl Fn(&Bound<'py, PyUntypedArray>) -> bool,
    (kind, what, expected): (Kind, &str, &str),
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let bad = || invalid(kind, what, v, expected);
    let unordered = v.is_instance_of::<PySet>()
        || v.is_instance_of::<PyFrozenSet>()
        || v.cast::<PyMapping>().is_ok();
    let list = match v.cast::<PyUntypedArray>() {
        Ok(a) if fits(a) => a.call_method0("tolist")?,
        Ok(a) => {
            let (shape, dtype) = (shape(a), a.dtype());
            return Err(error!(
                kind,
                "invalid {what} of shape {shape} and dtype {dtype}: expected {expected}"
            ));
        }
        Err(_) if unordered || v.is_instance_of::<PyString>() => return Err(bad()),
        Err(_) => v.clone(),
    };
    list.try_iter().map_err(|_| bad())?.collect()
}

/// Whether an array holds integers (or nothing, of any dtype).
fn integers(a: &Bound<'_, PyUntypedArray>) -> bool {
    a.is_empty() || b"iu".contains(&a.dtype().kind())
}

/// Genomes as Python gives them: an `(n, 7)` integer array, or a sequence of genomes
/// (strings such as "0007845", rows of seven ints, `Genome`s), or one genome string; every
/// gene checked by the genome's parser.
fn genomes_from(v: &Bound<'_, PyAny>) -> PyResult<Vec<Genome>> {
    // Bytes are one genome (that the parser refuses), not a sequence of genes 48, 48, ...
    if v.is_instance_of::<PyString>()
        || v.is_instance_of::<PyBytes>()
        || v.is_instance_of::<PyByteArray>()
    {
        return Ok(vec![parse_genome(v)?]);
    }
    let fits = |a: &Bound<'_, PyUntypedArray>| matches!(a.shape(), [_, GENOME_LEN]) && integers(a);
    let expected = "an (n, 7) array of integer genes or a sequence of genomes";
    let genomes = items(v, fits, (Kind::Genome, "genomes", expected))?;
    genomes.iter().map(parse_genome).collect()
}

/// One integer per genome, `n` of them, each as `read` converts it (`expected` in words).
fn column<T>(
    name: &str,
    v: &Bound<'_, PyAny>,
    n: usize,
    expected: &str,
    read: impl Fn(i128) -> Option<T>,
) -> PyResult<Vec<T>> {
    let (what, expected_n) = (format!("`{name}`"), format!("{n} integers, one per genome"));
    let fits = |a: &Bound<'_, PyUntypedArray>| a.shape() == [n] && integers(a);
    let values = items(v, fits, (Kind::Parameter, &what, &expected_n))?;
    if values.len() != n {
        return Err(param(format!(
            "invalid `{name}` of length {}: expected {n}, one value per genome",
            values.len()
        )));
    }
    values
        .iter()
        .enumerate()
        .map(|(i, x)| {
            int::<i128>(x).and_then(&read).ok_or_else(|| {
                param(format!(
                    "invalid `{name}[{i}]` = {}: expected {expected}",
                    repr(x)
                ))
            })
        })
        .collect()
}

/// The evaluations dict of a batch of genomes (the keys of [`EVALUATION_KEYS`]), each
/// value checked against its type.
fn evaluations_from(v: &Bound<'_, PyAny>) -> PyResult<Vec<(Genome, Evaluation)>> {
    let keys = EVALUATION_KEYS.join(", ");
    let m = v.cast::<PyMapping>().map_err(|_| {
        param(format!(
            "invalid evaluations {}: expected a dict with keys {keys}",
            type_name(v)
        ))
    })?;
    let missing: Vec<&str> = EVALUATION_KEYS
        .into_iter()
        .filter(|k| !m.contains(*k).unwrap_or(false))
        .collect();
    if !missing.is_empty() {
        return Err(param(format!(
            "invalid evaluations: missing keys {missing:?} (expected {keys})"
        )));
    }
    let g = genomes_from(&m.get_item("genomes")?)?;
    let n = g.len();
    let f = column("fitness", &m.get_item("fitness")?, n, "an integer", |k| {
        i64::try_from(k).ok()
    })?;
    let count = |key: &str| {
        let expected = "a whole number from 0 to 4294967295";
        column(key, &m.get_item(key)?, n, expected, |k| {
            u32::try_from(k).ok()
        })
    };
    let (s, fl, t) = (count("successes")?, count("failures")?, count("timeouts")?);
    // At most i64::MAX: the dicts hold int64 figures.
    let steps = "a whole number from 0 to 9223372036854775807";
    let st = column("steps", &m.get_item("steps")?, n, steps, |k| {
        u64::try_from(i64::try_from(k).ok()?).ok()
    })?;
    Ok((0..n)
        .map(|i| {
            let e = Evaluation {
                fitness: f[i],
                successes: s[i],
                failures: fl[i],
                timeouts: t[i],
                steps: st[i],
            };
            (g[i], e)
        })
        .collect())
}

/// The evaluations of `genomes` as a dict of arrays (the keys of [`EVALUATION_KEYS`]).
fn evaluations_dict<'py>(
    py: Python<'py>,
    genomes: &[Genome],
    evals: &[Evaluation],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(
        "genomes",
        genomes_array(py, genomes)?.call_method1("astype", ("int64",))?,
    )?;
    let col = |f: fn(&Evaluation) -> i64| PyArray1::from_vec(py, evals.iter().map(f).collect());
    d.set_item("fitness", col(|e| e.fitness))?;
    d.set_item("successes", col(|e| i64::from(e.successes)))?;
    d.set_item("failures", col(|e| i64::from(e.failures)))?;
    d.set_item("timeouts", col(|e| i64::from(e.timeouts)))?;
    // Steps of one learning run are far below 2⁶³ (and read back at most that).
    d.set_item("steps", col(|e| i64::try_from(e.steps).unwrap_or(i64::MAX)))?;
    Ok(d)
}

/// A record of the core's as Python reads it: a dict of its serde fields, the genome at
/// `key` as its seven digits (its serde form is a list of genes).
fn record<'py>(
    py: Python<'py>,
    r: &impl Serialize,
    key: &str,
    genome: Genome,
) -> PyResult<Bound<'py, PyDict>> {
    let d = pythonize(py, r)?.cast_into::<PyDict>()?;
    d.set_item(key, genome.to_string())?;
    Ok(d)
}

/// A row of `generations.csv` as a dict with its columns as keys.
fn row_dict<'py>(py: Python<'py>, r: &GenerationRecord) -> PyResult<Bound<'py, PyDict>> {
    record(py, r, "best_genome", r.stats.best_genome)
}

/// The figures of `genome` (as in `best.json`, without the phenotype): a [`GenomeSummary`]
/// or a `best.json`.
fn figures_dict<'py>(
    py: Python<'py>,
    s: &impl Serialize,
    genome: Genome,
) -> PyResult<Bound<'py, PyDict>> {
    let d = record(py, s, "genome", genome)?;
    d.del_item("phenotype")?;
    Ok(d)
}

/// A whole evolution run: the GA of Table 6, the run's fitness cache (a genome is learned
/// at most once per run), the rows of `generations.csv` and the checkpoint — the run the
/// `evolve` binary makes, with the binary's loop (`run`).
///
/// Settings come from the TOML file `config` (default: the paper's settings), each keyword
/// given overriding it, exactly as `evolve --config FILE --population N ...`::
///
///     evo = Evolution(seed=0, population=100, generations=100, trials=20_000)
///     evo.run(log=print)             # every generation, learned here
///     evo.best()                     # the best of the last generation
///
/// `run(evaluate)` has the genomes learned elsewhere (`evaluate(genomes, generation)`
/// returns their evaluations, e.g. from a cluster). One generation at a time: `ask` the
/// genomes not known yet, learn them (`evaluate`), `tell` their evaluations; or `step`,
/// which does both here.
#[pyclass(module = "twolink_ve._core", name = "Evolution", frozen)]
pub struct PyEvolution {
    /// Held by each call for its whole length: a call while another is in progress (a
    /// `run` in another thread, or a callback of its own `run`) is refused as busy.
    evo: Mutex<Evolution>,
}

impl PyEvolution {
    /// The run the trainers made, or their error.
    fn of(evo: Result<Evolution, TrainError>) -> PyResult<Self> {
        let evo = Mutex::new(evo.py_err()?);
        Ok(Self { evo })
    }

    /// The run, for one call; a `TwoLinkError` when another call holds it.
    fn evo(&self) -> PyResult<MutexGuard<'_, Evolution>> {
        self.evo.try_lock().map_err(|e| match e {
            TryLockError::WouldBlock => err(
                Kind::Root,
                "this Evolution is busy: another call on it (a run() or step() in another \
                 thread, or a callback of its own run()) has not returned; the callbacks of \
                 run() get what they need as arguments",
            ),
            TryLockError::Poisoned(_) => err(
                Kind::Internal,
                "this Evolution failed inside an earlier call and may be inconsistent: \
                 continue from its last checkpoint",
            ),
        })
    }
}

/// A thread count (0: every core), whose range the trainers check.
fn threads_arg(v: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
    given("threads", v, 0, |n, v| whole(n, v, MAX_THREADS as u64))
}

/// A count from 1 to `hi`, read as [`given`] reads an argument.
fn up_to<T: TryFrom<u64>>(hi: usize) -> impl Fn(&str, &Bound<'_, PyAny>) -> PyResult<T> {
    move |name, v| positive(name, v, hi as u64)
}

/// Gene 3 in the run, as `--learning` takes it.
fn learning_arg(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Learning> {
    v.cast::<PyString>()
        .ok()
        .and_then(|s| s.to_str().ok()?.parse().ok())
        .ok_or_else(|| bad_arg(name, v, format_args!("one of {}", Learning::NAMES)))
}

fn settings_arg(v: &Bound<'_, PyAny>) -> PyResult<EvolveSettings> {
    let s = text("settings", v, false, "the TOML text of a run's config.toml")?;
    output::parse_settings(&s).map_err(|m| param(format!("invalid evolve settings: {m}")))
}

/// `v` as the native class `T`, named `class` in Python, or bad input named `name`.
fn native<'a, 'py, T: PyTypeCheck>(
    name: &str,
    v: &'a Bound<'py, PyAny>,
    class: &str,
) -> PyResult<&'a Bound<'py, T>> {
    v.cast::<T>().map_err(|_| {
        param(format!(
            "invalid {name} {}: expected a twolink_ve.{class}",
            type_name(v)
        ))
    })
}

fn evolution_arg<'a, 'py>(v: &'a Bound<'py, PyAny>) -> PyResult<&'a Bound<'py, PyEvolution>> {
    native("evolution", v, "Evolution")
}

/// The evaluations dict of `genomes` under `settings` on `threads` threads, the GIL released.
fn evaluate_under<'py>(
    py: Python<'py>,
    genomes: &[Genome],
    settings: EvolveSettings,
    threads: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let evals = py
        .detach(|| {
            let mut ev = Evaluator::new(settings.learning, settings.seed, threads)?;
            ev.evaluate(genomes)?;
            let evals = genomes.iter().map(|x| *ev.get(x).expect("just evaluated"));
            Ok::<_, twolink_trainers::TrainError>(evals.collect::<Vec<_>>())
        })
        .py_err()?;
    evaluations_dict(py, genomes, &evals)
}

#[pymethods]
impl PyEvolution {
    /// Settings from the TOML file `config` (or the defaults, the paper's), each keyword
    /// given overriding it as a flag of `evolve` does; `threads` for `step` and `run` (0:
    /// every core).
    #[new]
    #[pyo3(signature = (config=None, *, seed=None, population=None, generations=None,
        crossover=None, mutation=None, elitism=None, learning=None, trials=None,
        integrator=None, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        config: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        population: Option<&Bound<'_, PyAny>>,
        generations: Option<&Bound<'_, PyAny>>,
        crossover: Option<&Bound<'_, PyAny>>,
        mutation: Option<&Bound<'_, PyAny>>,
        elitism: Option<&Bound<'_, PyAny>>,
        learning: Option<&Bound<'_, PyAny>>,
        trials: Option<&Bound<'_, PyAny>>,
        integrator: Option<&Bound<'_, PyAny>>,
        threads: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        guard(|| {
            let mut s = match config {
                Some(v) => output::read_settings(&path("config", v)?)
                    .map_err(|e| output_err(e, Kind::Parameter))?,
                None => EvolveSettings::default(),
            };
            let (g, l) = (&mut s.ga, &mut s.learning);
            s.seed = given("seed", seed, s.seed, |n, v| whole(n, v, u64::MAX))?;
            let size = up_to(MAX_POPULATION);
            g.population = given("population", population, g.population, size)?;
            g.generations = given("generations", generations, g.generations, up_to(usize::MAX))?;
            g.crossover = given("crossover", crossover, g.crossover, real)?;
            g.mutation = given("mutation", mutation, g.mutation, real)?;
            g.elitism = given("elitism", elitism, g.elitism, |n, v| whole(n, v, u64::MAX))?;
            g.learning = given("learning", learning, g.learning, learning_arg)?;
            l.trials = given("trials", trials, l.trials, up_to(MAX_TRIALS as usize))?;
            l.integrator = given("integrator", integrator, l.integrator, option)?;
            let threads = threads_arg(threads)?;
            Self::of(py.detach(|| Evolution::new(s, threads)))
        })
    }

    /// A new run of the settings in `settings`, the TOML text of a run folder's
    /// `config.toml` (e.g. `settings_toml`).
    #[staticmethod]
    #[pyo3(signature = (settings, *, threads=None))]
    fn from_settings(
        py: Python<'_>,
        settings: &Bound<'_, PyAny>,
        threads: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        guard(|| {
            let (s, threads) = (settings_arg(settings)?, threads_arg(threads)?);
            Self::of(py.detach(|| Evolution::new(s, threads)))
        })
    }

    /// Continues a run from the JSON text of its checkpoint (`checkpoint()` or a run
    /// folder's `checkpoint.json`); it goes on exactly as an uninterrupted run.
    #[staticmethod]
    #[pyo3(signature = (checkpoint, *, threads=None))]
    fn from_checkpoint(
        py: Python<'_>,
        checkpoint: &Bound<'_, PyAny>,
        threads: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        guard(|| {
            let text = text("checkpoint", checkpoint, true, "its JSON text")?;
            let cp = output::parse_checkpoint(text.as_bytes())
                .map_err(|m| param(format!("invalid evolve checkpoint: {m}")))?;
            let threads = threads_arg(threads)?;
            Self::of(py.detach(|| Evolution::resume(cp, threads)))
        })
    }

    /// Pickles (and copies) the run as its checkpoint: the copy goes on exactly as the
    /// original, with one worker thread per core of the machine it runs on.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let text = slf.get().checkpoint()?;
        Ok((slf.get_type().getattr("from_checkpoint")?, (text,)))
    }

    /// The genomes of the current generation whose fitness is not known yet, each once,
    /// learners first: `(n, 7)` uint8 (n = 0 when every genome is already known).
    fn ask<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u8>>> {
        guard(|| genomes_array(py, &self.evo()?.ask()))
    }

    /// The fitness of `genomes` under this run's settings (`evaluate_genomes`): the
    /// evaluations dict that `tell` takes.
    #[pyo3(signature = (genomes, *, threads=None))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        genomes: &Bound<'py, PyAny>,
        threads: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let (g, threads) = (genomes_from(genomes)?, threads_arg(threads)?);
            let settings = *self.evo()?.settings();
            evaluate_under(py, &g, settings, threads)
        })
    }

    /// Takes the evaluations (the dict of `genomes`, `fitness`, `successes`, `failures`,
    /// `timeouts` and `steps` that `evaluate_genomes` returns, or several merged) of exactly
    /// the genomes of `ask()`, in any order; breeds the next generation and returns this
    /// one's row of `generations.csv` as a dict. `seconds` is the generation's wall time.
    #[pyo3(signature = (evaluations, *, seconds=None))]
    fn tell<'py>(
        &self,
        py: Python<'py>,
        evaluations: &Bound<'py, PyAny>,
        seconds: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let evaluations = evaluations_from(evaluations)?;
            let seconds = given("seconds", seconds, 0.0, real)?;
            let row = self.evo()?.tell(evaluations, seconds).py_err()?.clone();
            row_dict(py, &row)
        })
    }

    /// Runs every generation left: the loop of the `evolve` binary, with the GIL released
    /// while the native code works.
    ///
    /// Each generation's genomes not known yet are learned here, on `threads` threads, or,
    /// with `evaluate`, by `evaluate(genomes, generation)`: it gets them as `ask()` gives
    /// them and returns their evaluations dict (any order; e.g. `evaluate_genomes`, or
    /// several batches merged by `merge_evaluations`). After each generation the run folder
    /// `run_dir` (if any) is saved, as `RunDir.save_generation` saves it, pending signals
    /// are acted on (Ctrl-C raises `KeyboardInterrupt` there), `log` (if any) gets the
    /// generation's log line as `evolve` prints it, and `on_generation(row)` gets its row
    /// of `generations.csv`; returning `False` stops the run. The run is busy meanwhile:
    /// the callbacks get what they need as arguments. An exception of a callback propagates
    /// unchanged, the run and its folder as after the last generation done.
    #[pyo3(signature = (evaluate=None, *, run_dir=None, on_generation=None, log=None))]
    fn run(
        &self,
        py: Python<'_>,
        evaluate: Option<&Bound<'_, PyAny>>,
        run_dir: Option<&Bound<'_, PyAny>>,
        on_generation: Option<&Bound<'_, PyAny>>,
        log: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        guard(|| {
            let own = |name, f: Option<&Bound<'_, PyAny>>| {
                f.map(|f| callable(name, f).map(|f| f.clone().unbind()))
                    .transpose()
            };
            let (evaluate, on_generation, log) = (
                own("evaluate", evaluate)?,
                own("on_generation", on_generation)?,
                own("log", log)?,
            );
            let run = run_dir
                .map(|v| native::<PyRunDir>("run_dir", v, "RunDir")?.get().run())
                .transpose()?;
            let mut held = self.evo()?;
            if let Some(run) = &run {
                // Another run's folder is refused before a generation is learned for it.
                run.check_run(&held)
                    .map_err(|e| run_err(e, Kind::Parameter))?;
            }
            let total = held.settings().ga.generations;
            let evo = &mut *held;
            let mut elsewhere = |generation: usize, genomes: &[Genome]| {
                Python::attach(|py| {
                    let f = evaluate.as_ref().expect("called only when given");
                    let found = f
                        .bind(py)
                        .call1((genomes_array(py, genomes)?, generation))?;
                    evaluations_from(&found)
                })
                .map_err(CoreError)
            };
            let mut after = |evo: &Evolution| {
                if let Some(run) = &run {
                    run.save_generation(evo)
                        .map_err(|e| CoreError(run_err(e, Kind::Root)))?;
                }
                Python::attach(|py| {
                    py.check_signals()?;
                    let last = evo.history().last().expect("a generation is done");
                    if let Some(f) = &log {
                        f.bind(py).call1((last.log_line(total),))?;
                    }
                    if let Some(f) = &on_generation {
                        // Only an explicit False stops; None (no return value) goes on.
                        let go = f.bind(py).call1((row_dict(py, last)?,))?.extract::<bool>();
                        if go.is_ok_and(|go| !go) {
                            return Ok(ControlFlow::Break(()));
                        }
                    }
                    Ok(ControlFlow::Continue(()))
                })
                .map_err(CoreError)
            };
            let given = evaluate.is_some();
            Ok(py.detach(|| {
                let elsewhere = given.then_some(&mut elsewhere as &mut Evaluate<'_, CoreError>);
                evo.run(elsewhere, &mut after)
            })?)
        })
    }

    /// Evaluates the current generation here (GIL released, `threads` threads) and breeds
    /// the next; returns the generation's row, as the `evolve` binary's step.
    fn step<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let mut held = self.evo()?;
            let evo = &mut *held;
            let row = py.detach(|| evo.step().cloned()).py_err()?;
            row_dict(py, &row)
        })
    }

    /// The state to continue from: the JSON text of `checkpoint.json`.
    fn checkpoint(&self) -> PyResult<String> {
        guard(|| Ok(output::checkpoint_json(&self.evo()?.checkpoint())))
    }

    /// The run's settings as the text of its `config.toml` (what `evaluate_genomes` takes).
    #[getter]
    fn settings_toml(&self) -> PyResult<String> {
        Ok(output::settings_toml(self.evo()?.settings()))
    }

    /// The generation to evaluate next, from 1.
    #[getter]
    fn generation(&self) -> PyResult<usize> {
        Ok(self.evo()?.ga().generation())
    }

    /// Generations of the run in all.
    #[getter]
    fn generations(&self) -> PyResult<usize> {
        Ok(self.evo()?.settings().ga.generations)
    }

    /// Individuals per generation.
    #[getter]
    fn population_size(&self) -> PyResult<usize> {
        Ok(self.evo()?.settings().ga.population)
    }

    /// Trials per learning run.
    #[getter]
    fn trials(&self) -> PyResult<u32> {
        Ok(self.evo()?.settings().learning.trials)
    }

    /// The run's seed.
    #[getter]
    fn seed(&self) -> PyResult<u64> {
        Ok(self.evo()?.settings().seed)
    }

    /// Whether every generation is done.
    #[getter]
    fn finished(&self) -> PyResult<bool> {
        Ok(self.evo()?.finished())
    }

    /// Worker threads of `step` and `run`.
    #[getter]
    fn threads(&self) -> PyResult<usize> {
        Ok(self.evo()?.threads())
    }

    /// Genomes evaluated so far in the run (the cache).
    #[getter]
    fn known(&self) -> PyResult<usize> {
        Ok(self.evo()?.evaluator().known().len())
    }

    /// The current generation's genomes, `(population, 7)` uint8.
    fn population<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u8>>> {
        guard(|| genomes_array(py, self.evo()?.ga().population()))
    }

    /// The rows of the generations done, as dicts with the columns of `generations.csv`.
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        guard(|| {
            self.evo()?
                .history()
                .iter()
                .map(|r| row_dict(py, r))
                .collect()
        })
    }

    /// The best individual of the last generation done (`genome`, `fitness`, `successes`,
    /// `failures`, `timeouts`, `steps`), or None before the first.
    fn best<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        guard(|| {
            self.evo()?
                .best()
                .map(|(g, e)| figures_dict(py, &GenomeSummary::new(g, &e), g))
                .transpose()
        })
    }
}

/// The run folder of `evolve` (see the README): `config.toml` and the first
/// `checkpoint.json` when created, `checkpoint.json` and `generations.csv` after every
/// generation, and `best.json`, `response.csv`, `response.png` and `fitness.png` at the end
/// — written by the binary's own code, so the files are the same byte for byte (but for the
/// wall-time column), each replaced atomically.
///
/// A `RunDir` holds the folder's lock: no other process (and no other `RunDir`) can create,
/// open or write the folder until `close()` (or the end of a `with` block, or of the
/// process). It holds one run: an `Evolution` of other settings, or with fewer or other
/// generations than the folder has, is refused (`InvalidParameterError`), nothing written.
#[pyclass(module = "twolink_ve._core", name = "RunDir", frozen)]
pub struct PyRunDir {
    /// None once closed. A write works on its own handle (a clone sharing the lock), so a
    /// `close()` meanwhile lets the write end and the lock go with it.
    run: Mutex<Option<RunDir>>,
    /// The folder.
    #[pyo3(get)]
    path: std::path::PathBuf,
}

impl PyRunDir {
    /// The handle, or None once closed. Setting or cloning it cannot leave it half-done, so
    /// a lock poisoned by a panic elsewhere is read as it is.
    fn held(&self) -> MutexGuard<'_, Option<RunDir>> {
        self.run
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    fn run(&self) -> PyResult<RunDir> {
        self.held().clone().ok_or_else(|| {
            error!(
                Kind::Root,
                "the run folder `{}` is closed: open it again to write it",
                self.path.display()
            )
        })
    }

    fn of(run: RunDir) -> Self {
        Self {
            path: run.path().to_owned(),
            run: Mutex::new(Some(run)),
        }
    }
}

#[pymethods]
impl PyRunDir {
    /// Creates the folder (it must not exist, or be empty), its `config.toml` and its first
    /// checkpoint, for `evolution`'s run (with the generations it has done, if any). With
    /// `unique`, `path` is a base name: the folder is the first of `path`, `path-2`,
    /// `path-3`, … that no other run has taken.
    #[staticmethod]
    #[pyo3(signature = (path, evolution, *, unique=None))]
    fn create(
        path: &Bound<'_, PyAny>,
        evolution: &Bound<'_, PyAny>,
        unique: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        guard(|| {
            let dir = crate::config::path("path", path)?;
            let evo = evolution_arg(evolution)?.get().evo()?;
            let run = if unique.map(|v| flag("unique", v)).transpose()? == Some(true) {
                RunDir::create_unique(&dir, evo.settings())
            } else {
                RunDir::create(&dir, evo.settings())
            }
            .map_err(|e| run_err(e, Kind::Parameter))?;
            // A run that has begun is the folder's from the start: its generations so far.
            if !evo.history().is_empty() {
                run.save_generation(&evo)
                    .map_err(|e| run_err(e, Kind::Root))?;
            }
            Ok(Self::of(run))
        })
    }

    /// Refuses, creating nothing, a `path` that `create` would refuse: a file (or a folder
    /// below one), a folder that holds a run, or one that is not empty. A run checks it
    /// before a slow start, such as a Ray cluster's; `create` checks again.
    #[staticmethod]
    fn check(path: &Bound<'_, PyAny>) -> PyResult<()> {
        guard(|| {
            let dir = crate::config::path("path", path)?;
            RunDir::check_new(&dir).map_err(|e| run_err(e, Kind::Parameter))
        })
    }

    /// Opens a run folder and continues its run from `checkpoint.json`, after checking it
    /// against the folder's `config.toml` and making `generations.csv` agree with it
    /// (whatever point a kill hit). Returns the folder and the run.
    #[staticmethod]
    #[pyo3(signature = (path, *, threads=None))]
    fn open(
        py: Python<'_>,
        path: &Bound<'_, PyAny>,
        threads: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<(Self, PyEvolution)> {
        guard(|| {
            let (dir, threads) = (crate::config::path("path", path)?, threads_arg(threads)?);
            let (run, evo) = py
                .detach(|| RunDir::resume(&dir, threads))
                .map_err(|e| run_err(e, Kind::Parameter))?;
            Ok((Self::of(run), PyEvolution::of(Ok(evo))?))
        })
    }

    /// Whether `close()` was called.
    #[getter]
    fn closed(&self) -> bool {
        self.held().is_none()
    }

    /// Releases the folder's lock; this object writes nothing more. A `run()` given the
    /// folder holds a handle of its own: it saves its generations and releases the lock
    /// when it returns.
    fn close(&self) {
        *self.held() = None;
    }

    fn __enter__(slf: Bound<'_, Self>) -> Bound<'_, Self> {
        slf
    }

    #[pyo3(signature = (*_exc))]
    fn __exit__(&self, _exc: &Bound<'_, pyo3::types::PyTuple>) {
        self.close();
    }

    /// Writes the checkpoint and `generations.csv` of `evolution`, each atomically.
    fn save_generation(&self, py: Python<'_>, evolution: &Bound<'_, PyAny>) -> PyResult<()> {
        guard(|| {
            let (run, evolution) = (self.run()?, evolution_arg(evolution)?);
            let held = evolution.get().evo()?;
            let evo = &*held;
            py.detach(|| run.save_generation(evo))
                .map_err(|e| run_err(e, Kind::Root))
        })
    }

    /// Writes the final files of the generations done so far (the best genome of the last
    /// one is learned once more, keeping its last trial) and returns the figures of
    /// `best.json`; a run that goes on replaces them when it finishes again.
    fn finish<'py>(
        &self,
        py: Python<'py>,
        evolution: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let (run, evolution) = (self.run()?, evolution_arg(evolution)?);
            let held = evolution.get().evo()?;
            let evo = &*held;
            let best = py
                .detach(|| run.finish(evo))
                .map_err(|e| run_err(e, Kind::Root))?;
            figures_dict(py, &best, best.summary.genome)
        })
    }
}

/// The GA's fitness of many genomes under a run's settings (`settings` is the TOML text of
/// its `config.toml`, e.g. `Evolution.settings_toml`): each genome learned once, on
/// `threads` threads (0: every core) with the GIL released, exactly as `evolve` computes
/// it. Returns the evaluations dict (`genomes` (n, 7), then `fitness`, `successes`,
/// `failures`, `timeouts`, `steps`, one int64 per genome each), in the order of `genomes`:
/// what `Evolution.tell` takes.
#[pyfunction]
#[pyo3(signature = (genomes, settings, *, threads=None))]
pub fn evaluate_genomes<'py>(
    py: Python<'py>,
    genomes: &Bound<'py, PyAny>,
    settings: &Bound<'py, PyAny>,
    threads: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let g = genomes_from(genomes)?;
        let (s, threads) = (settings_arg(settings)?, threads_arg(threads)?);
        evaluate_under(py, &g, s, threads)
    })
}

/// One evaluations dict of several (`parts`, e.g. the batches of one generation), in the
/// order given; each part read as `tell` reads evaluations (genomes in any form, one
/// integer per genome of each figure) and named in the message of a bad one.
#[pyfunction]
pub fn merge_evaluations<'py>(
    py: Python<'py>,
    parts: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let what = (
            Kind::Parameter,
            "evaluations",
            "a sequence of evaluations dicts",
        );
        let parts = items(parts, |_| true, what)?;
        let (mut genomes, mut evals) = (Vec::new(), Vec::new());
        for (i, part) in parts.iter().enumerate() {
            let read = evaluations_from(part).map_err(|e| {
                let message = format!("evaluations[{i}]: {}", e.value(py));
                PyErr::from_type(e.get_type(py), message)
            })?;
            for (g, e) in read {
                genomes.push(g);
                evals.push(e);
            }
        }
        evaluations_dict(py, &genomes, &evals)
    })
}

/// Adds the classes and functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEvolution>()?;
    m.add_class::<PyRunDir>()?;
    m.add_function(wrap_pyfunction!(evaluate_genomes, m)?)?;
    m.add_function(wrap_pyfunction!(merge_evaluations, m)?)?;
    m.add("EVALUATION_KEYS", EVALUATION_KEYS.to_vec())?;
    Ok(())
}
