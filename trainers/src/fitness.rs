//! Fitness of a genome (equation 4): one full learning run from an empty Q-table, with the
//! exact short-cut for genomes that cannot act, and a cache so that a genome is learned at
//! most once per run.

use std::collections::HashMap;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use twolink_env_core::Arm;

use crate::error::TrainError;
use crate::genome::Genome;
use crate::lockstep::{self, Job};
use crate::qlearning::{LearnConfig, LearnReport, Sample, learn};
use crate::seeds::mix;

/// The seed of a genome's learning run: a function of the run's seed and the genome only,
/// so a fitness never depends on the order or thread in which it was computed.
pub fn genome_seed(run_seed: u64, genome: &Genome) -> u64 {
    mix(run_seed, (1 << 32) | u64::from(genome.code()))
}

/// Learns `genome` for `cfg.trials` trials and reports it (F = Σ rewards).
///
/// A genome without actions (gene 3 = 0) has one action and nothing random, so every trial
/// is the same trajectory: one trial is simulated and its result counted `trials` times.
/// That is exact, not an approximation; `steps` counts only what was simulated.
pub fn evaluate_genome(
    genome: &Genome,
    cfg: &LearnConfig,
    run_seed: u64,
    record: bool,
) -> Result<LearnReport, TrainError> {
    cfg.validate()?;
    let p = genome.phenotype();
    if genome.learns() {
        let learner = p.learner();
        return learn(&learner, cfg, genome_seed(run_seed, genome), record);
    }
    let mut arm = Arm::new(p.body, cfg.task, cfg.integrator)?;
    let mut samples = Vec::new();
    let outcome = loop {
        let step = arm.step([0.0, 0.0]);
        if record {
            samples.push(Sample {
                t: arm.time(),
                state: *arm.state(),
                tau: [0.0, 0.0],
            });
        }
        if step.done() {
            break step.outcome;
        }
    };
    let outcomes = vec![outcome; cfg.trials as usize];
    Ok(LearnReport::tally(
        outcomes,
        u64::from(arm.steps()),
        record.then_some(samples),
    ))
}

/// The figures of one evaluated genome, as cached and checkpointed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Σ rewards over the trials.
    pub fitness: i64,
    /// Successful trials.
    pub successes: u32,
    /// Failed trials.
    pub failures: u32,
    /// Truncated trials.
    pub timeouts: u32,
    /// Integration steps simulated.
    pub steps: u64,
}

impl From<&LearnReport> for Evaluation {
    fn from(r: &LearnReport) -> Self {
        Self {
            fitness: r.fitness,
            successes: r.successes,
            failures: r.failures,
            timeouts: r.timeouts,
            steps: r.steps,
        }
    }
}

/// What one batch evaluation cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct BatchCost {
    /// Genomes evaluated now (not found in the cache).
    pub evaluations: usize,
    /// Of those, genomes that needed a real learning run (gene 3 = 1).
    pub learning_runs: usize,
    /// Integration steps simulated for them.
    pub steps: u64,
}

impl BatchCost {
    /// The cost of freshly evaluated genomes: how many, how many of them learned, and their
    /// steps.
    pub fn of<'a>(entries: impl IntoIterator<Item = &'a (Genome, Evaluation)>) -> Self {
        let mut cost = Self::default();
        for (g, e) in entries {
            cost.evaluations += 1;
            cost.learning_runs += usize::from(g.learns());
            cost.steps += e.steps;
        }
        cost
    }
}

/// Evaluates populations in parallel, remembering every genome's figures for the run.
pub struct Evaluator {
    cfg: LearnConfig,
    seed: u64,
    cache: HashMap<Genome, Evaluation>,
    pool: rayon::ThreadPool,
}

impl Evaluator {
    /// An evaluator on `threads` worker threads (0: one per core).
    pub fn new(cfg: LearnConfig, seed: u64, threads: usize) -> Result<Self, TrainError> {
        cfg.validate()?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| TrainError::InvalidSetting {
                name: "threads",
                value: format!("{threads} ({e})"),
                expected: "a thread count the system can start",
            })?;
        Ok(Self {
            cfg,
            seed,
            cache: HashMap::new(),
            pool,
        })
    }

    /// Number of worker threads.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Adds known results (e.g. from a checkpoint).
    pub fn preload(&mut self, entries: impl IntoIterator<Item = (Genome, Evaluation)>) {
        self.cache.extend(entries);
    }

    /// All results so far, sorted by genome.
    pub fn known(&self) -> Vec<(Genome, Evaluation)> {
        let mut v: Vec<_> = self.cache.iter().map(|(g, e)| (*g, *e)).collect();
        v.sort_unstable_by_key(|(g, _)| *g);
        v
    }

    /// The cached figures of `genome`, if it was evaluated.
    pub fn get(&self, genome: &Genome) -> Option<&Evaluation> {
        self.cache.get(genome)
    }

    /// The genomes of `genomes` not evaluated yet, each once, in the order they are best
    /// computed: learners first (they are the long tasks, so threads stay busy to the end),
    /// each group sorted.
    pub fn pending(&self, genomes: &[Genome]) -> Vec<Genome> {
        let mut todo: Vec<Genome> = genomes
            .iter()
            .filter(|g| !self.cache.contains_key(g))
            .copied()
            .collect();
        todo.sort_unstable();
        todo.dedup();
        todo.sort_by_key(|g| !g.learns());
        todo
    }

    /// Fitness of each genome (same order); new genomes are learned in parallel, each once.
    ///
    /// The learning runs go to the pool's threads four at a time in lockstep (see
    /// `lockstep`), which gives each run the report it would get alone; with an
    /// integrator other than semi-implicit Euler, one at a time.
    pub fn evaluate(&mut self, genomes: &[Genome]) -> Result<(Vec<i64>, BatchCost), TrainError> {
        let todo = self.pending(genomes);
        let (cfg, seed) = (self.cfg, self.seed);
        let (learners, rest): (Vec<Genome>, Vec<Genome>) = todo.iter().partition(|g| g.learns());
        let jobs: Vec<Job> = learners
            .iter()
            .map(|g| (g.phenotype().learner(), genome_seed(seed, g)))
            .collect();
        let learned = lockstep::learn_on(Some(&self.pool), &jobs, &cfg);
        let others: Vec<Result<(Genome, Evaluation), TrainError>> = self.pool.install(|| {
            rest.par_iter()
                .with_max_len(1)
                .map(|g| evaluate_genome(g, &cfg, seed, false).map(|r| (*g, Evaluation::from(&r))))
                .collect()
        });
        let fresh = learned
            .into_iter()
            .map(|(i, r)| r.map(|r| (learners[i], Evaluation::from(&r))))
            .chain(others)
            .collect::<Result<Vec<_>, _>>()?;
        let cost = BatchCost::of(&fresh);
        self.cache.extend(fresh);
        let fitness = genomes.iter().map(|g| self.cache[g].fitness).collect();
        Ok((fitness, cost))
    }
}
