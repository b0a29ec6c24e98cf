//! A run folder of `evolve`: created empty, a checkpoint and `generations.csv` after every
//! generation, and the final files (best individual, its response, the fitness figure).
//! The binary and the Python bindings both drive runs through this type, so a run looks the
//! same whoever started it.

use std::io::ErrorKind;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use serde::Serialize;
use thiserror::Error;
use twolink_trainers::{
    Checkpoint, Evolution, EvolveSettings, GenerationRecord, TrainError, evaluate_genome,
};

use crate::output::{self, DirLock, GenomeSummary, OutputError, refused};
use crate::{plots, run_figures};

/// `runs/<kind>__seed<S>__<unix time>` (without `__seed<S>` when there is no seed): the
/// default folder's name, to which `-2`, `-3`, … are appended when runs started in the same
/// second took it (each name is taken by creating its folder, so that a default never
/// collides with another run's).
pub fn default_base(kind: &str, seed: Option<u64>) -> PathBuf {
    let seed = seed.map_or(String::new(), |s| format!("__seed{s}"));
    let time = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    PathBuf::from(format!("runs/{kind}{seed}__{time}"))
}

/// Failure of a run: bad settings or a file that could not be written.
#[derive(Debug, Error)]
pub enum RunError {
    /// Settings or learning failed.
    #[error(transparent)]
    Train(#[from] TrainError),
    /// A file could not be read or written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The state given is not the folder's run: other settings, or fewer or other
    /// generations than the folder holds. Nothing was written.
    #[error("`{dir}` holds another run: {problem}; nothing was written")]
    OtherRun {
        /// The folder.
        dir: PathBuf,
        /// How the state given differs from the folder's run.
        problem: String,
    },
    /// The folder to create is not empty: it holds a run, which can be continued.
    #[error(
        "cannot use `{dir}`: the folder is not empty, it holds a run; choose another, or continue the run with --resume {dir} (RunDir.open from Python)"
    )]
    HoldsRun {
        /// The folder.
        dir: PathBuf,
    },
}

/// The folder of one run, and its lock: while a `RunDir` (or a clone of it) lives, no other
/// process can create, resume or write the folder through this type.
///
/// What a folder guarantees: every file is replaced atomically (never seen half-written);
/// one writer at a time; after a kill at any point, [`RunDir::resume`] makes every file
/// agree with the checkpoint and continues, so the folder ends as an uninterrupted run's.
///
/// A folder holds one run: writing it with the state of another (other settings, fewer or
/// other generations than it holds) is refused with [`RunError::OtherRun`].
#[derive(Debug, Clone)]
pub struct RunDir {
    dir: PathBuf,
    held: Arc<Held>,
}

/// What every clone of a [`RunDir`] shares: the lock and the run the folder holds.
#[derive(Debug)]
struct Held {
    _lock: DirLock,
    settings: EvolveSettings,
    /// The rows of `generations.csv` as last written or read.
    saved: Mutex<Vec<GenerationRecord>>,
}

/// `best.json`: the best individual of the last generation.
#[derive(Debug, Clone, Serialize)]
pub struct BestFile {
    /// Its figures and phenotype.
    #[serde(flatten)]
    pub summary: GenomeSummary,
    /// The generation it belongs to.
    pub generation: usize,
    /// The run's seed.
    pub seed: u64,
}

const CONFIG_FILE: &str = "config.toml";

impl RunDir {
    /// Creates the folder (it must not exist, or be empty), takes its lock, and writes
    /// `config.toml`, then the checkpoint of generation 1 (so a run killed in its first
    /// generation resumes).
    pub fn create(dir: &Path, settings: &EvolveSettings) -> Result<Self, RunError> {
        settings.validate()?;
        output::create_run_dir(dir).map_err(|e| Self::taken(dir, e))?;
        Self::start(dir, settings)
    }

    /// Refuses, creating nothing, a folder that [`RunDir::create`] would refuse (see
    /// [`output::check_run_dir`]).
    pub fn check_new(dir: &Path) -> Result<(), RunError> {
        output::check_run_dir(dir).map_err(|e| Self::taken(dir, e))
    }

    /// Why `dir` cannot take a new run: it holds one (to resume), or `e`.
    fn taken(dir: &Path, e: OutputError) -> RunError {
        if dir.join(CONFIG_FILE).exists() {
            RunError::HoldsRun {
                dir: dir.to_owned(),
            }
        } else {
            e.into()
        }
    }

    /// [`RunDir::create`] in a new folder named `base`, or `base-2`, `base-3`, … if that is
    /// taken: runs started at the same moment with the same default name get a folder each.
    pub fn create_unique(base: &Path, settings: &EvolveSettings) -> Result<Self, RunError> {
        settings.validate()?;
        let dir = output::create_unique_dir(base)?;
        Self::start(&dir, settings)
    }

    fn start(dir: &Path, settings: &EvolveSettings) -> Result<Self, RunError> {
        let lock = output::lock_empty(dir)?;
        output::remove_temporaries(dir)?;
        let run = Self::holding(dir, lock, *settings, Vec::new());
        output::write_atomic(&dir.join(CONFIG_FILE), output::settings_toml(settings))?;
        output::write_checkpoint(dir, &Checkpoint::initial(*settings)?)?;
        Ok(run)
    }

    /// Opens an existing run folder, takes its lock, removes what writers killed before a
    /// rename left, and reads its checkpoint, checked against `config.toml`. A folder killed
    /// before its first checkpoint was written starts from its `config.toml`.
    pub fn open(dir: &Path) -> Result<(Self, Checkpoint), RunError> {
        let checkpoint = dir.join(output::CHECKPOINT_FILE);
        let not_found = |message| refused("read", &checkpoint, ErrorKind::NotFound, message);
        if !dir.is_dir() {
            return Err(not_found("no such run folder").into());
        }
        let lock = output::lock_dir(dir)?;
        output::remove_temporaries(dir)?;
        let config = dir.join(CONFIG_FILE);
        let has_config = config.exists();
        let cp = if checkpoint.exists() || !has_config {
            if !checkpoint.exists() && output::ensure_empty(dir).is_ok() {
                return Err(not_found(
                    "the run was stopped before it wrote any file; start it again in the same folder \
                     (`evolve --out DIR`, or `RunDir.create` from Python)",
                )
                .into());
            }
            output::read_checkpoint(dir)?
        } else {
            Checkpoint::initial(output::read_run_settings(&config)?)?
        };
        if has_config {
            let settings = output::read_run_settings(&config)?;
            if let Some((key, mine, theirs)) = output::settings_difference(&settings, &cp.settings)
            {
                return Err(TrainError::Checkpoint {
                    field: format!("settings.{key}"),
                    problem: format!(
                        "is {theirs} where config.toml says {mine}: a checkpoint continues the run of its folder's config.toml"
                    ),
                }
                .into());
            }
        }
        Ok((
            Self::holding(dir, lock, cp.settings, cp.history.clone()),
            cp,
        ))
    }

    fn holding(
        dir: &Path,
        lock: DirLock,
        settings: EvolveSettings,
        saved: Vec<GenerationRecord>,
    ) -> Self {
        Self {
            dir: dir.to_owned(),
            held: Arc::new(Held {
                _lock: lock,
                settings,
                saved: Mutex::new(saved),
            }),
        }
    }

    /// The rows saved so far. They are replaced whole, so a lock poisoned by a panic
    /// elsewhere still holds whole rows and is read as it is.
    fn saved(&self) -> std::sync::MutexGuard<'_, Vec<GenerationRecord>> {
        self.held
            .saved
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// `Ok` when `evo` is the folder's run: its settings, and every generation the folder
    /// holds among its own. Every write checks it; a driver checks it before a run, too.
    pub fn check_run(&self, evo: &Evolution) -> Result<(), RunError> {
        let other = |problem: String| RunError::OtherRun {
            dir: self.dir.clone(),
            problem,
        };
        if let Some((key, mine, theirs)) =
            output::settings_difference(&self.held.settings, evo.settings())
        {
            return Err(other(format!(
                "the state given has `{key}` = {theirs} where the folder's run has {mine}"
            )));
        }
        let (saved, given) = (self.saved(), evo.history());
        // A row without its wall time, which two runs of the same settings may differ in.
        let results = |r: &GenerationRecord| GenerationRecord {
            seconds: 0.0,
            ..r.clone()
        };
        if given.len() < saved.len() {
            return Err(other(format!(
                "it has {} generations done and the state given {}; writing it would lose \
                 generations",
                saved.len(),
                given.len()
            )));
        }
        if let Some(g) = (0..saved.len()).find(|&i| results(&saved[i]) != results(&given[i])) {
            return Err(other(format!(
                "generation {} of the state given differs from the folder's",
                g + 1
            )));
        }
        Ok(())
    }

    /// Opens the run folder `dir` ([`RunDir::open`]), continues its run from the checkpoint
    /// on `threads` threads, and makes every file the checkpoint determines agree with it
    /// (`config.toml`, `generations.csv`), whatever point a kill hit. The final files of a
    /// finished run are the caller's to write again, with [`RunDir::finish`].
    pub fn resume(dir: &Path, threads: usize) -> Result<(Self, Evolution), RunError> {
        let (run, cp) = Self::open(dir)?;
        let evo = Evolution::resume(cp, threads)?;
        run.repair(&evo)?;
        Ok((run, evo))
    }

    /// Makes the files that `evo`'s state determines agree with it: `generations.csv`
    /// rewritten where it differs (e.g. after a kill between the checkpoint's rename and the
    /// table's), `config.toml` written if it is missing ([`RunDir::open`] has checked one
    /// that is there).
    pub fn repair(&self, evo: &Evolution) -> Result<(), RunError> {
        self.check_run(evo)?;
        let config = self.dir.join(CONFIG_FILE);
        if !config.exists() {
            output::write_atomic(&config, output::settings_toml(evo.settings()))?;
        }
        let table = self.dir.join("generations.csv");
        let text = output::generations_csv(evo.history());
        if std::fs::read(&table).ok().as_deref() != Some(text.as_bytes()) {
            output::write_atomic(&table, text)?;
        }
        *self.saved() = evo.history().to_vec();
        Ok(())
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// After a generation: the checkpoint and `generations.csv`, each replaced atomically.
    pub fn save_generation(&self, evo: &Evolution) -> Result<(), RunError> {
        self.check_run(evo)?;
        output::write_checkpoint(&self.dir, &evo.checkpoint())?;
        output::write_atomic(
            &self.dir.join("generations.csv"),
            output::generations_csv(evo.history()),
        )?;
        *self.saved() = evo.history().to_vec();
        run_figures::write_genes(&self.dir, evo)?;
        Ok(())
    }

    /// The final files: `best.json`, `response.csv` / `.png` / `.gif` of the best
    /// individual's last trial, and `fitness.png`. The best genome is learned once more
    /// with its own seed — the same run, this time keeping its last trial. Generations of
    /// `evo` the folder does not hold yet are saved first, so that its files agree.
    pub fn finish(&self, evo: &Evolution) -> Result<BestFile, RunError> {
        self.check_run(evo)?;
        if self.saved().len() != evo.history().len() {
            self.save_generation(evo)?;
        }
        let s = evo.settings();
        let Some((best, _)) = evo.best() else {
            return Err(TrainError::InvalidSetting {
                name: "generations",
                value: "0 done".into(),
                expected: "at least one evaluated generation",
            }
            .into());
        };
        let report = evaluate_genome(&best, &s.learning, s.seed, true)?;
        let file = BestFile {
            summary: GenomeSummary::new(best, &report.figures),
            generation: evo.history().len(),
            seed: s.seed,
        };
        output::write_json(&self.dir.join("best.json"), &file)?;
        run_figures::write_response(
            &self.dir,
            &best.phenotype().body,
            &report,
            &s.learning.task,
            &format!("Response of the best individual {best}, its last trial (cf. Fig. 6)"),
            &run_figures::genome_caption(&best),
        )?;
        plots::fitness_png(
            &self.dir.join("fitness.png"),
            evo.history(),
            s.learning.trials,
        )?;
        run_figures::write_genes(&self.dir, evo)?;
        Ok(file)
    }
}
