//! Errors of the trainers: each names the value that was wrong and what was expected.

use thiserror::Error;
use twolink_env_core::EnvError;

/// What can go wrong when configuring or running a learner or the GA.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrainError {
    /// A genome string or array that is not seven genes in range.
    #[error(transparent)]
    Genome(#[from] GenomeError),
    /// An invalid arm or task parameter.
    #[error(transparent)]
    Env(#[from] EnvError),
    /// A time step too long for a body the genes can make: the stiffest and most damped
    /// (every gain 0.9), on which a run checks `dt` before it begins.
    #[error(
        "{0} — the stiffest and most damped body the genes can make (every gain 0.9), on \
         which every run checks dt before it begins"
    )]
    StepTooLongForGenes(EnvError),
    /// A learning or GA setting out of its range.
    #[error("invalid setting `{name}` = {value}: expected {expected}")]
    InvalidSetting {
        /// The setting's name as in the config file.
        name: &'static str,
        /// The value given, as text.
        value: String,
        /// The allowed range in words.
        expected: &'static str,
    },
    /// A checkpoint whose parts contradict each other (or its run folder's `config.toml`):
    /// edited, or not written by this program.
    #[error("inconsistent checkpoint: `{field}` {problem}")]
    Checkpoint {
        /// The field, as a path into the checkpoint (e.g. `history[3].generation`).
        field: String,
        /// What is wrong with it.
        problem: String,
    },
    /// A population (e.g. a checkpoint's) whose size is not the `population` setting.
    #[error("a population of {got} genomes: expected {expected}, the `population` setting")]
    PopulationSize {
        /// Number of genomes given.
        got: usize,
        /// The `population` setting.
        expected: usize,
    },
    /// A generation asked of a run whose every generation is done.
    #[error("the run is finished: all {generations} generations are done")]
    RunFinished {
        /// Generations of the run.
        generations: usize,
    },
    /// `tell` got a fitness list that does not fit the population.
    #[error("got {got} fitness values for a population of {expected}")]
    FitnessCount {
        /// Number of values given.
        got: usize,
        /// Population size.
        expected: usize,
    },
}

/// Why a genome was rejected.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum GenomeError {
    /// Not seven genes.
    #[error("genome `{text}` has {len} genes: expected 7 (e.g. `0,0,0,7,8,4,5` or `0007845`)")]
    WrongLength {
        /// The input as given.
        text: String,
        /// Number of genes found.
        len: usize,
    },
    /// A gene outside its alleles.
    #[error("gene {position} = {value} is out of range: expected an integer from 0 to {max}")]
    GeneOutOfRange {
        /// 1-based gene position, as in the paper's Fig. 3.
        position: usize,
        /// The value given.
        value: i64,
        /// Largest allele of that gene (1 for flags, 9 for gains).
        max: u8,
    },
    /// A gene that is not an integer.
    #[error("gene {position} = `{text}` is not an integer")]
    NotAnInteger {
        /// 1-based gene position.
        position: usize,
        /// The text found.
        text: String,
    },
}

/// Checks a probability-like setting is finite and in `[lo, hi]`.
pub(crate) fn in_range(
    name: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    expected: &'static str,
) -> Result<f64, TrainError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(TrainError::InvalidSetting {
            name,
            value: value.to_string(),
            expected,
        })
    }
}
