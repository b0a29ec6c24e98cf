//! A whole evolution run: settings, the generation loop with its cache, and checkpoints.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::error::TrainError;
use crate::fitness::{BatchCost, Evaluation, Evaluator};
use crate::ga::{Ga, GaConfig, GenerationStats};
use crate::genome::Genome;
use crate::qlearning::LearnConfig;

/// Every setting that shapes a run's results (the `config.toml` of a run folder).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct EvolveSettings {
    /// Seed of the GA and of every learning run (default: 0).
    pub seed: u64,
    /// GA settings (Table 6).
    pub ga: GaConfig,
    /// Learning settings of each fitness evaluation (Table 2).
    pub learning: LearnConfig,
}

impl EvolveSettings {
    /// Checks every section.
    pub fn validate(&self) -> Result<(), TrainError> {
        self.ga.validate()?;
        self.learning.validate()
    }
}

/// A row of `generations.csv`: the GA's figures plus what the generation cost.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GenerationRecord {
    /// Fitness figures of the population.
    #[serde(flatten)]
    pub stats: GenerationStats,
    /// Genomes evaluated in this generation (not already known).
    pub evaluations: usize,
    /// Of those, real learning runs.
    pub learning_runs: usize,
    /// Integration steps simulated in this generation.
    pub steps: u64,
    /// Wall time of the generation (s). The only field that varies between identical runs.
    pub seconds: f64,
}

/// Everything needed to continue a run exactly where it stopped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Format version of this file.
    pub version: u32,
    /// The run's settings.
    pub settings: EvolveSettings,
    /// The generation to evaluate next, from 1.
    pub generation: usize,
    /// Its population.
    pub population: Vec<Genome>,
    /// Rows of the generations done.
    pub history: Vec<GenerationRecord>,
    /// Every genome evaluated so far.
    pub known: Vec<(Genome, Evaluation)>,
}

/// The current checkpoint format.
pub const CHECKPOINT_VERSION: u32 = 1;

fn bad_evaluation(genome: Genome, expected: &'static str) -> TrainError {
    TrainError::InvalidSetting {
        name: "evaluations",
        value: format!("with genome {genome}"),
        expected,
    }
}

/// A run of the GA with its evaluator.
pub struct Evolution {
    settings: EvolveSettings,
    ga: Ga,
    evaluator: Evaluator,
    history: Vec<GenerationRecord>,
    last_fitness: Vec<i64>,
    last_population: Vec<Genome>,
}

impl Evolution {
    /// A new run on `threads` threads (0: one per core).
    pub fn new(settings: EvolveSettings, threads: usize) -> Result<Self, TrainError> {
        settings.validate()?;
        Ok(Self {
            ga: Ga::new(settings.ga, settings.seed)?,
            evaluator: Evaluator::new(settings.learning, settings.seed, threads)?,
            settings,
            history: Vec::new(),
            last_fitness: Vec::new(),
            last_population: Vec::new(),
        })
    }

    /// Continues a run from its checkpoint; the result is that of an uninterrupted run.
    pub fn resume(cp: Checkpoint, threads: usize) -> Result<Self, TrainError> {
        if cp.version != CHECKPOINT_VERSION {
            return Err(TrainError::InvalidSetting {
                name: "version",
                value: cp.version.to_string(),
                expected: "checkpoint format 1",
            });
        }
        cp.settings.validate()?;
        let mut evaluator = Evaluator::new(cp.settings.learning, cp.settings.seed, threads)?;
        evaluator.preload(cp.known);
        if cp.history.len() + 1 != cp.generation {
            return Err(TrainError::InvalidSetting {
                name: "generation",
                value: cp.generation.to_string(),
                expected: "one more than the number of generations in the history",
            });
        }
        Ok(Self {
            ga: Ga::from_parts(
                cp.settings.ga,
                cp.settings.seed,
                cp.generation,
                cp.population,
            )?,
            evaluator,
            settings: cp.settings,
            history: cp.history,
            last_fitness: Vec::new(),
            last_population: Vec::new(),
        })
    }

    /// The settings.
    pub const fn settings(&self) -> &EvolveSettings {
        &self.settings
    }

    /// Whether every generation is done.
    pub fn finished(&self) -> bool {
        self.ga.finished()
    }

    /// The rows of the generations done so far.
    pub fn history(&self) -> &[GenerationRecord] {
        &self.history
    }

    /// The GA (current generation and population).
    pub const fn ga(&self) -> &Ga {
        &self.ga
    }

    /// The evaluator and its cache.
    pub const fn evaluator(&self) -> &Evaluator {
        &self.evaluator
    }

    /// Worker threads.
    pub fn threads(&self) -> usize {
        self.evaluator.threads()
    }

    /// Evaluates the current generation and breeds the next; returns the generation's row.
    pub fn step(&mut self) -> Result<&GenerationRecord, TrainError> {
        let start = Instant::now();
        let population = self.ga.population().to_vec();
        let (fitness, cost) = self.evaluator.evaluate(&population)?;
        self.record(population, fitness, cost, start)
    }

    /// Like [`Evolution::step`] with fitness computed elsewhere (e.g. on a cluster): `known`
    /// holds the evaluations of every genome of the population not yet in the cache.
    pub fn step_with(
        &mut self,
        known: impl IntoIterator<Item = (Genome, Evaluation)>,
        cost: BatchCost,
    ) -> Result<&GenerationRecord, TrainError> {
        let start = Instant::now();
        self.evaluator.preload(known);
        let population = self.ga.population().to_vec();
        let (fitness, extra) = self.evaluator.evaluate(&population)?;
        let cost = BatchCost {
            evaluations: cost.evaluations + extra.evaluations,
            learning_runs: cost.learning_runs + extra.learning_runs,
            steps: cost.steps + extra.steps,
        };
        self.record(population, fitness, cost, start)
    }

    /// The genomes of the current generation whose fitness is not known yet, each once,
    /// learners first: what a driver evaluating elsewhere must compute before
    /// [`Evolution::tell`]. Empty when every genome is in the cache.
    pub fn ask(&self) -> Vec<Genome> {
        self.evaluator.pending(self.ga.population())
    }

    /// The strict form of [`Evolution::step_with`] for drivers: `evaluations` must hold
    /// exactly the genomes of [`Evolution::ask`], in any order, each once, with figures that
    /// add up to the run's trials. `seconds` is the generation's wall time as the driver
    /// measured it (it is the row's `seconds`).
    pub fn tell(
        &mut self,
        evaluations: Vec<(Genome, Evaluation)>,
        seconds: f64,
    ) -> Result<&GenerationRecord, TrainError> {
        let mut asked = self.ask();
        asked.sort_unstable();
        let mut given: Vec<Genome> = evaluations.iter().map(|(g, _)| *g).collect();
        given.sort_unstable();
        for pair in given.windows(2) {
            if pair[0] == pair[1] {
                return Err(bad_evaluation(pair[0], "each asked genome once"));
            }
        }
        if let Some(g) = given.iter().find(|g| asked.binary_search(g).is_err()) {
            return Err(bad_evaluation(*g, "only genomes that ask() returned"));
        }
        if let Some(g) = asked.iter().find(|g| given.binary_search(g).is_err()) {
            return Err(TrainError::InvalidSetting {
                name: "evaluations",
                value: format!("without genome {g}"),
                expected: "an evaluation of every genome that ask() returned",
            });
        }
        let trials = u64::from(self.settings.learning.trials);
        if let Some((g, _)) = evaluations.iter().find(|(_, e)| {
            u64::from(e.successes) + u64::from(e.failures) + u64::from(e.timeouts) != trials
        }) {
            return Err(bad_evaluation(
                *g,
                "successes + failures + timeouts equal to the run's trials",
            ));
        }
        let cost = BatchCost::of(&evaluations);
        self.step_with(evaluations, cost)?;
        let row = self.history.last_mut().expect("step_with pushed a row");
        row.seconds = seconds;
        Ok(row)
    }

    fn record(
        &mut self,
        population: Vec<Genome>,
        fitness: Vec<i64>,
        cost: BatchCost,
        start: Instant,
    ) -> Result<&GenerationRecord, TrainError> {
        let stats = self.ga.tell(&fitness)?;
        self.history.push(GenerationRecord {
            stats,
            evaluations: cost.evaluations,
            learning_runs: cost.learning_runs,
            steps: cost.steps,
            seconds: start.elapsed().as_secs_f64(),
        });
        self.last_fitness = fitness;
        self.last_population = population;
        Ok(self.history.last().expect("just pushed"))
    }

    /// The best individual of the last evaluated generation and its figures.
    pub fn best(&self) -> Option<(Genome, Evaluation)> {
        let last = self.history.last()?;
        let g = last.stats.best_genome;
        self.evaluator.get(&g).map(|e| (g, *e))
    }

    /// The state to save after a generation.
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            version: CHECKPOINT_VERSION,
            settings: self.settings,
            generation: self.ga.generation(),
            population: self.ga.population().to_vec(),
            history: self.history.clone(),
            known: self.evaluator.known(),
        }
    }
}
