//! Fitness of a genome (equation 4): one full learning run from an empty Q-table, with the
//! exact short-cut for genomes that cannot act, and a cache so that a genome is learned at
//! most once per run.

use std::collections::HashMap;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use twolink_env_core::{Arm, simd};

use crate::error::TrainError;
use crate::genome::Genome;
use crate::lockstep::{self, Job};
use crate::qlearning::{LearnConfig, LearnReport, Sample, learn};
use crate::seeds::mix;

/// The most trials a learning run of the GA takes (10^7): each run keeps one outcome per
/// trial in memory, and several run at once on every thread.
pub const MAX_TRIALS: u32 = 10_000_000;

/// The most worker threads an evaluator starts (0 means one per core).
pub const MAX_THREADS: usize = 1024;

/// Refuses a trial count above [`MAX_TRIALS`] (a count of 0 is the learner's to refuse).
pub fn check_trials(trials: u32) -> Result<(), TrainError> {
    if trials > MAX_TRIALS {
        return Err(TrainError::InvalidSetting {
            name: "trials",
            value: trials.to_string(),
            expected: "a whole number from 1 to 10000000 (each learning run keeps one outcome per trial in memory)",
        });
    }
    Ok(())
}

/// A pool of `threads` worker threads (0: one per core), a count above [`MAX_THREADS`]
/// refused before any thread starts.
pub(crate) fn thread_pool(threads: usize) -> Result<rayon::ThreadPool, TrainError> {
    if threads > MAX_THREADS {
        return Err(TrainError::InvalidSetting {
            name: "threads",
            value: threads.to_string(),
            expected: "a whole number from 0 to 1024 (0: one per core)",
        });
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| TrainError::InvalidSetting {
            name: "threads",
            value: format!("{threads} ({e})"),
            expected: "a thread count the system can start",
        })
}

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
    check_trials(cfg.trials)?;
    let p = genome.phenotype();
    if genome.learns() {
        return learn(&p, cfg, genome_seed(run_seed, genome), record);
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
    // Every trial of a body that does not learn is this one.
    let outcomes = vec![outcome; cfg.trials as usize];
    let lengths = vec![arm.steps(); cfg.trials as usize];
    Ok(LearnReport::tally(
        outcomes,
        lengths,
        u64::from(arm.steps()),
        record.then_some(samples),
    ))
}

/// The figures of one learning run (a [`LearnReport`]'s), as a genome's are cached and
/// checkpointed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Σ rewards over the trials, equation (4): 100·(successes − failures).
    pub fitness: i64,
    /// Trials that reached the target.
    pub successes: u32,
    /// Trials that left the allowed region.
    pub failures: u32,
    /// Trials truncated at `max_steps`.
    pub timeouts: u32,
    /// Integration steps actually simulated (less than the trials' lengths add up to when
    /// one trial stands for many identical ones).
    pub steps: u64,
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
        check_trials(cfg.trials)?;
        Ok(Self {
            cfg,
            seed,
            cache: HashMap::new(),
            pool: thread_pool(threads)?,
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
    /// computed: learners first, the longest expected first (see
    /// [`Evaluator::expected_steps`]), so that the threads and lanes stay busy to the end;
    /// then the rest, sorted. The order changes no result.
    pub fn pending(&self, genomes: &[Genome]) -> Vec<Genome> {
        let mut todo: Vec<Genome> = genomes
            .iter()
            .filter(|g| !self.cache.contains_key(g))
            .copied()
            .collect();
        todo.sort_unstable();
        todo.dedup();
        todo.sort_by_cached_key(|g| {
            let steps = g.learns().then(|| self.expected_steps(g));
            (!g.learns(), std::cmp::Reverse(steps), *g)
        });
        todo
    }

    /// The steps a learning run of `genome` is expected to take, for ordering the runs:
    /// the mean of the learners already evaluated that differ from it in one gene (most
    /// share its body), or of all learners evaluated if none does; 0 before any.
    pub fn expected_steps(&self, genome: &Genome) -> u64 {
        let genes = genome.genes();
        let (mut near, mut n_near, mut all, mut n_all) = (0u64, 0u64, 0u64, 0u64);
        for (g, e) in &self.cache {
            if !g.learns() {
                continue;
            }
            all += e.steps;
            n_all += 1;
            let differ = g
                .genes()
                .iter()
                .zip(genes)
                .filter(|(a, b)| **a != *b)
                .count();
            if differ == 1 {
                near += e.steps;
                n_near += 1;
            }
        }
        match (n_near, n_all) {
            (0, 0) => 0,
            (0, n) => all / n,
            (n, _) => near / n,
        }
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
            .map(|g| (g.phenotype(), genome_seed(seed, g)))
            .collect();
        let learned = lockstep::learn_jobs(simd::chosen(), Some(&self.pool), &jobs, &cfg);
        let others: Vec<Result<(Genome, Evaluation), TrainError>> = self.pool.install(|| {
            rest.par_iter()
                .with_max_len(1)
                .map(|g| evaluate_genome(g, &cfg, seed, false).map(|r| (*g, r.figures)))
                .collect()
        });
        let fresh = learned
            .into_iter()
            .map(|(i, r)| r.map(|r| (learners[i], r.figures)))
            .chain(others)
            .collect::<Result<Vec<_>, _>>()?;
        let cost = BatchCost::of(&fresh);
        self.cache.extend(fresh);
        let fitness = genomes.iter().map(|g| self.cache[g].fitness).collect();
        Ok((fitness, cost))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn genome(code: &str) -> Genome {
        code.parse().unwrap()
    }

    fn steps(steps: u64) -> Evaluation {
        Evaluation {
            fitness: 0,
            successes: 0,
            failures: 0,
            timeouts: 0,
            steps,
        }
    }

    #[test]
    fn pending_learners_come_longest_expected_first() {
        let mut ev = Evaluator::new(LearnConfig::default(), 0, 1).unwrap();
        ev.preload([
            // Neighbours (one gene apart) of 1117845 and of 0012345.
            (genome("1117846"), steps(900)),
            (genome("0117845"), steps(700)),
            (genome("0012346"), steps(100)),
            // A non-learner, which says nothing about learners' lengths.
            (genome("1107845"), steps(5_000)),
        ]);
        assert_eq!(ev.expected_steps(&genome("1117845")), 800);
        assert_eq!(ev.expected_steps(&genome("0012345")), 100);
        // No neighbour: the mean of every learner known.
        assert_eq!(ev.expected_steps(&genome("0019999")), 1700 / 3);
        let asked = ["0012345", "1009999", "1117845", "0019999", "1117845"].map(genome);
        let order: Vec<String> = ev.pending(&asked).iter().map(|g| g.to_string()).collect();
        assert_eq!(order, ["1117845", "0019999", "0012345", "1009999"]);
        // Nothing known yet: learners in genome order.
        let fresh = Evaluator::new(LearnConfig::default(), 0, 1).unwrap();
        let order: Vec<String> = fresh
            .pending(&asked)
            .iter()
            .map(|g| g.to_string())
            .collect();
        assert_eq!(order, ["0012345", "0019999", "1117845", "1009999"]);
    }
}
