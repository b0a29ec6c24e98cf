//! The files of a run folder: tables, summaries, settings and checkpoints, each written
//! atomically (a temporary file renamed into place) so a killed run never leaves one
//! half-written.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use serde::Serialize;
use thiserror::Error;

use crate::evolution::{Checkpoint, EvolveSettings, GenerationRecord};
use crate::fitness::Evaluation;
use crate::genome::Genome;
use crate::qlearning::Sample;

/// Failure to read or write a run's files.
#[derive(Debug, Error)]
pub enum OutputError {
    /// The file system refused.
    #[error("cannot {action} `{path}`: {cause}")]
    Io {
        /// What was attempted.
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The cause, in the message (not a `source()`, which would print it twice in
        /// an error chain).
        cause: std::io::Error,
    },
    /// A file exists but its content is not what it should be.
    #[error("`{path}` is not a valid {what}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What it should have been.
        what: &'static str,
        /// The parser's words.
        message: String,
    },
    /// A figure could not be drawn.
    #[error("cannot draw `{path}`: {message}")]
    Plot {
        /// The image file.
        path: PathBuf,
        /// The drawing library's words.
        message: String,
    },
}

fn io<'a>(action: &'static str, path: &'a Path) -> impl FnOnce(std::io::Error) -> OutputError + 'a {
    move |cause| OutputError::Io {
        action,
        path: path.to_owned(),
        cause,
    }
}

/// Writes `contents` to `path` through a temporary file in the same folder and a rename.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), OutputError> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("file");
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    fs::write(&tmp, contents).map_err(io("write", &tmp))?;
    fs::rename(&tmp, path).map_err(io("rename into place", path))
}

/// Creates a new, empty run folder. A folder that exists and is not empty is refused, so a
/// run never mixes its files with another's.
pub fn create_run_dir(dir: &Path) -> Result<(), OutputError> {
    if dir.exists() {
        let mut entries = fs::read_dir(dir).map_err(io("read", dir))?;
        if entries.next().is_some() {
            return Err(OutputError::Io {
                action: "use",
                path: dir.to_owned(),
                cause: std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    "the folder exists and is not empty; choose a new --out or --resume it",
                ),
            });
        }
        return Ok(());
    }
    fs::create_dir_all(dir).map_err(io("create", dir))
}

/// `generations.csv`: one row per generation.
pub fn generations_csv(history: &[GenerationRecord]) -> String {
    let mut s = String::from(
        "generation,mean_fitness,best_fitness,min_fitness,best_genome,learners,unique_genomes,evaluations,learning_runs,steps,seconds\n",
    );
    for r in history {
        let g = &r.stats;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{:.3}",
            g.generation,
            g.mean_fitness,
            g.best_fitness,
            g.min_fitness,
            g.best_genome,
            g.learners,
            g.unique_genomes,
            r.evaluations,
            r.learning_runs,
            r.steps,
            r.seconds
        );
    }
    s
}

/// The phenotype in the shape of the paper's Table 7.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table7 {
    /// Whether q1, q2 are part of the learner's state.
    pub q1_q2: &'static str,
    /// Whether q̇1, q̇2 are part of the learner's state.
    pub dq1_dq2: &'static str,
    /// Whether τ1, τ2 are actions.
    pub tau1_tau2: &'static str,
    /// Joint-1 damping (N·m·s/rad).
    pub c1: f64,
    /// Joint-2 damping (N·m·s/rad).
    pub c2: f64,
    /// Joint-1 stiffness (N·m/rad).
    pub k1: f64,
    /// Joint-2 stiffness (N·m/rad).
    pub k2: f64,
}

impl Table7 {
    /// The Table 7 view of `genome`.
    pub fn of(genome: &Genome) -> Self {
        let p = genome.phenotype();
        let state = |b: bool| {
            if b {
                "used as state"
            } else {
                "not used as state"
            }
        };
        Self {
            q1_q2: state(p.observed.angles),
            dq1_dq2: state(p.observed.rates),
            tau1_tau2: if genome.learns() {
                "used as action"
            } else {
                "not used as action"
            },
            c1: p.body.c1,
            c2: p.body.c2,
            k1: p.body.k1,
            k2: p.body.k2,
        }
    }
}

/// The summary of one genome's learning run (`best.json`, `evolve eval --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GenomeSummary {
    /// The seven genes.
    pub genome: Genome,
    /// Σ rewards.
    pub fitness: i64,
    /// Successful trials.
    pub successes: u32,
    /// Failed trials.
    pub failures: u32,
    /// Truncated trials.
    pub timeouts: u32,
    /// Integration steps simulated.
    pub steps: u64,
    /// The phenotype (Table 7).
    pub phenotype: Table7,
}

impl GenomeSummary {
    /// The summary of `genome` with its figures.
    pub fn new(genome: Genome, e: &Evaluation) -> Self {
        Self {
            genome,
            fitness: e.fitness,
            successes: e.successes,
            failures: e.failures,
            timeouts: e.timeouts,
            steps: e.steps,
            phenotype: Table7::of(&genome),
        }
    }
}

/// `response.csv`: the first row is the start state; each further row is the state at the
/// end of a step and the torques held during it.
pub fn response_csv(start: [f64; 4], samples: &[Sample]) -> String {
    let mut s = String::from("t,q1,q2,dq1,dq2,tau1,tau2\n");
    let _ = writeln!(
        s,
        "0,{},{},{},{},0,0",
        start[0], start[1], start[2], start[3]
    );
    for x in samples {
        let _ = writeln!(
            s,
            "{:.3},{},{},{},{},{},{}",
            x.t, x.state.q1, x.state.q2, x.state.dq1, x.state.dq2, x.tau[0], x.tau[1]
        );
    }
    s
}

/// `success_rate.csv`: success rate per window of trials.
pub fn success_rate_csv(rates: &[(usize, f64)]) -> String {
    let mut s = String::from("trials_end,success_rate\n");
    for (end, rate) in rates {
        let _ = writeln!(s, "{end},{rate}");
    }
    s
}

/// Writes a value as pretty JSON with a final newline.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<(), OutputError> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| OutputError::Invalid {
        path: path.to_owned(),
        what: "JSON value",
        message: e.to_string(),
    })?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// The settings as TOML, with a header saying what the file is.
pub fn settings_toml(settings: &EvolveSettings) -> String {
    let body = toml::to_string(settings).expect("settings are plain data");
    format!("# Settings of this evolve run; `evolve --config` accepts this file as it is.\n{body}")
}

/// Reads settings from a TOML file; unknown keys and out-of-range values are errors.
pub fn read_settings(path: &Path) -> Result<EvolveSettings, OutputError> {
    let text = fs::read_to_string(path).map_err(io("read", path))?;
    parse_settings(&text).map_err(|message| OutputError::Invalid {
        path: path.to_owned(),
        what: "evolve config",
        message,
    })
}

/// Parses and validates settings from TOML text.
pub fn parse_settings(text: &str) -> Result<EvolveSettings, String> {
    let s: EvolveSettings = toml::from_str(text).map_err(|e| e.to_string())?;
    s.validate().map_err(|e| e.to_string())?;
    Ok(s)
}

/// Name of the checkpoint file inside a run folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.json";

/// A checkpoint as the JSON text of `checkpoint.json`.
pub fn checkpoint_json(cp: &Checkpoint) -> String {
    serde_json::to_string(cp).expect("checkpoint is plain data")
}

/// Parses the JSON text of a checkpoint (the parser's words on failure).
pub fn parse_checkpoint(text: &[u8]) -> Result<Checkpoint, String> {
    serde_json::from_slice(text).map_err(|e| e.to_string())
}

/// Saves a checkpoint atomically.
pub fn write_checkpoint(dir: &Path, cp: &Checkpoint) -> Result<(), OutputError> {
    write_atomic(&dir.join(CHECKPOINT_FILE), checkpoint_json(cp).as_bytes())
}

/// Loads the checkpoint of a run folder.
pub fn read_checkpoint(dir: &Path) -> Result<Checkpoint, OutputError> {
    let path = dir.join(CHECKPOINT_FILE);
    let text = fs::read(&path).map_err(io("read", &path))?;
    parse_checkpoint(&text).map_err(|message| OutputError::Invalid {
        path,
        what: "evolve checkpoint",
        message,
    })
}
