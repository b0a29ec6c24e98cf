//! The files of a run folder that show the run rather than store it: `genes.csv` and
//! `genes.png` (the population's genes per generation) and `response.csv`, `response.png`
//! and `response.gif` (a trial, e.g. the best individual's last).
//! [`RunDir`](crate::run_dir::RunDir) writes them after every generation and when the run
//! finishes (also when a finished run is resumed).

use std::path::Path;

use twolink_env_core::{ArmParams, TaskParams};
use twolink_trainers::genes::{gene_rows, genes_csv, replay_populations};
use twolink_trainers::{Evolution, Genome, LearnReport};

use crate::output::{self, OutputError};
use crate::plots;
use crate::response_gif::response_gif;
use crate::run_dir::RunError;

/// `genes.csv` and `genes.png` of the generations done so far, from the run's own seed and
/// fitness (see [`twolink_trainers::genes`]).
pub fn write_genes(dir: &Path, evo: &Evolution) -> Result<(), RunError> {
    let s = evo.settings();
    let populations = replay_populations(s, evo.history(), Some(evo.ga().population()), |g| {
        evo.evaluator().get(g).map(|e| e.fitness)
    })?;
    let rows = gene_rows(&populations);
    output::write_atomic(&dir.join("genes.csv"), genes_csv(&rows))?;
    let title = format!(
        "Genes per generation: seed {}, {} individuals, {} trials per learning run, learning {}",
        s.seed, s.ga.population, s.learning.trials, s.ga.learning
    );
    plots::genes_png(&dir.join("genes.png"), &rows, &title)?;
    Ok(())
}

/// `response.csv`, `response.png` (under `title`) and `response.gif` (over `caption`) in
/// `dir`: the recorded last trial of `report`, the arm of `body` started from `task.start`
/// (no animation is written when the report holds no trial).
pub fn write_response(
    dir: &Path,
    body: &ArmParams,
    report: &LearnReport,
    task: &TaskParams,
    title: &str,
    caption: &str,
) -> Result<(), OutputError> {
    let start = task.start.to_array();
    let samples = report.last_trial.as_deref().unwrap_or_default();
    let csv = output::response_csv(start, samples);
    output::write_atomic(&dir.join("response.csv"), csv)?;
    plots::response_png(&dir.join("response.png"), title, start, samples)?;
    match &report.last_trial {
        Some(samples) => response_gif(&dir.join("response.gif"), body, task, samples, caption),
        None => Ok(()),
    }
}

/// The caption of a genome's animation: its genes and what they build.
pub fn genome_caption(genome: &Genome) -> String {
    let b = genome.phenotype().body;
    format!(
        "{genome}: c = ({}, {}) N·m·s/rad, k = ({}, {}) N·m/rad, {}",
        b.c1,
        b.c2,
        b.k1,
        b.k2,
        if genome.learns() {
            "learned"
        } else {
            "no learning"
        }
    )
}
