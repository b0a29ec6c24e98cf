//! A whole evolution run: settings, the generation loop with its cache, and checkpoints.

use std::ops::ControlFlow;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::error::TrainError;
use crate::fitness::{BatchCost, Evaluation, Evaluator};
use crate::ga::{Ga, GaConfig, GenerationStats};
use crate::genome::Genome;
use crate::qlearning::LearnConfig;
use twolink_env_core::EnvError;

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
        if self.seed > crate::ga::MAX_SETTING {
            return Err(TrainError::InvalidSetting {
                name: "seed",
                value: self.seed.to_string(),
                expected: "a whole number from 0 to 9223372036854775807 (the largest integer a \
                           TOML file holds)",
            });
        }
        self.ga.validate()?;
        self.learning.validate()?;
        crate::fitness::check_trials(self.learning.trials)?;
        // The start must be one the env accepts (inside the allowed box): the env's own check.
        twolink_env_core::Env::check_start(&self.learning.task.start)?;
        // Every body the GA can build must take a step of `dt`: checked on the stiffest and
        // most damped (every gain 0.9), which bounds them all, before a run begins rather
        // than at the first genome that cannot.
        let stiffest = Genome::new([1, 1, 1, 9, 9, 9, 9])
            .expect("a valid genome")
            .phenotype()
            .body;
        twolink_env_core::Arm::new(stiffest, self.learning.task, self.learning.integrator)
            .map_err(|e| match e {
                EnvError::StepTooLong { .. } => TrainError::StepTooLongForGenes(e),
                e => e.into(),
            })?;
        Ok(())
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

impl GenerationRecord {
    /// The columns of `generations.csv`, in order: the one statement of its schema, which
    /// the CSV writer and the checks of a resumed run read. Python's rows are the record's
    /// serde form, whose keys a test holds to these.
    pub const COLUMNS: [&'static str; 11] = [
        "generation",
        "mean_fitness",
        "best_fitness",
        "min_fitness",
        "best_genome",
        "learners",
        "unique_genomes",
        "evaluations",
        "learning_runs",
        "steps",
        "seconds",
    ];

    /// What a progress display shows of the generation: mean and best fitness, the best
    /// genome, learners and learning runs.
    pub fn summary(&self) -> String {
        let s = &self.stats;
        format!(
            "mean {:.0}  best {} ({})  learners {}  learning runs {}",
            s.mean_fitness, s.best_fitness, s.best_genome, s.learners, self.learning_runs
        )
    }

    /// The generation's log line, of a run of `total` generations.
    pub fn log_line(&self, total: usize) -> String {
        format!(
            "generation {}/{total}: {}  ({:.2} s)",
            self.stats.generation,
            self.summary(),
            self.seconds
        )
    }

    /// The row's values as `generations.csv` writes them, in the order of
    /// [`GenerationRecord::COLUMNS`]: numbers and the genome as Rust prints them, the wall
    /// time to the millisecond.
    pub fn values(&self) -> [String; 11] {
        let s = &self.stats;
        [
            s.generation.to_string(),
            s.mean_fitness.to_string(),
            s.best_fitness.to_string(),
            s.min_fitness.to_string(),
            s.best_genome.to_string(),
            s.learners.to_string(),
            s.unique_genomes.to_string(),
            self.evaluations.to_string(),
            self.learning_runs.to_string(),
            self.steps.to_string(),
            format!("{:.3}", self.seconds),
        ]
    }
}

/// Everything needed to continue a run exactly where it stopped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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

fn inconsistent(field: impl Into<String>, problem: impl Into<String>) -> TrainError {
    TrainError::Checkpoint {
        field: field.into(),
        problem: problem.into(),
    }
}

/// `Ok` when `ok`; else the checkpoint's `field` is inconsistent, as `problem` says.
fn ensure(
    ok: bool,
    field: impl Into<String>,
    problem: impl FnOnce() -> String,
) -> Result<(), TrainError> {
    ok.then_some(())
        .ok_or_else(|| inconsistent(field, problem()))
}

/// Checks that an evaluation's figures fit a learning run of `cfg`: the outcomes add up to
/// the trials, the fitness is 100·(successes − failures), equation (4), and the steps are
/// no more than the trials can take.
fn check_counts(e: &Evaluation, cfg: &LearnConfig) -> Result<(), &'static str> {
    let total = u64::from(e.successes) + u64::from(e.failures) + u64::from(e.timeouts);
    if total != u64::from(cfg.trials) {
        return Err("successes + failures + timeouts equal to the run's trials");
    }
    if e.fitness != 100 * (i64::from(e.successes) - i64::from(e.failures)) {
        return Err("a fitness of 100 × (successes − failures)");
    }
    if e.steps > u64::from(cfg.trials) * u64::from(cfg.task.max_steps) {
        return Err("`steps` of at most trials × max_steps (a trial ends at max_steps)");
    }
    Ok(())
}

impl Checkpoint {
    /// The checkpoint of a run before its first generation, written with its folder so
    /// that a run killed in generation 1 can be resumed.
    pub fn initial(settings: EvolveSettings) -> Result<Self, TrainError> {
        settings.validate()?;
        let ga = Ga::new(settings.ga, settings.seed)?;
        Ok(Self {
            version: CHECKPOINT_VERSION,
            settings,
            generation: 1,
            population: ga.population().to_vec(),
            history: Vec::new(),
            known: Vec::new(),
        })
    }

    /// Checks that the parts agree with each other: the format, the settings, the
    /// generation against the history and the settings, each history row against its place
    /// and the known evaluations, and each known evaluation against its counts. The error
    /// names the first field that does not.
    pub fn check(&self) -> Result<(), TrainError> {
        if self.version != CHECKPOINT_VERSION {
            return Err(TrainError::InvalidSetting {
                name: "version",
                value: self.version.to_string(),
                expected: "checkpoint format 1",
            });
        }
        self.settings.validate()?;
        let ga = &self.settings.ga;
        let trials = self.settings.learning.trials;
        let done = self.history.len();
        ensure(self.generation == done + 1, "generation", || {
            format!(
                "is {} after {done} generations in the history: expected one more than those",
                self.generation
            )
        })?;
        ensure(done <= ga.generations, "history", || {
            format!("holds {done} generations of a run of {}", ga.generations)
        })?;
        ensure(self.population.len() == ga.population, "population", || {
            format!(
                "holds {} genomes: expected the {} of settings.ga.population",
                self.population.len(),
                ga.population
            )
        })?;
        let mut known = std::collections::HashMap::with_capacity(self.known.len());
        for (i, (g, e)) in self.known.iter().enumerate() {
            ensure(
                known.insert(*g, *e).is_none(),
                format!("known[{i}]"),
                || format!("repeats genome {g}: expected each genome once"),
            )?;
            check_counts(e, &self.settings.learning).map_err(|expected| {
                inconsistent(
                    format!("known[{i}]"),
                    format!(
                        "(genome {g}: fitness {}, {} successes, {} failures, {} timeouts over {trials} trials): expected {expected}",
                        e.fitness, e.successes, e.failures, e.timeouts
                    ),
                )
            })?;
        }
        let (mut evaluations, mut learning_runs) = (0usize, 0usize);
        for (i, r) in self.history.iter().enumerate() {
            let s = &r.stats;
            let row = |field: &str| format!("history[{i}].{field}");
            ensure(s.generation == i + 1, row("generation"), || {
                format!("is {}: expected {} (rows in order)", s.generation, i + 1)
            })?;
            let best = known.get(&s.best_genome).ok_or_else(|| {
                inconsistent(
                    row("best_genome"),
                    format!("{} is not among the known evaluations", s.best_genome),
                )
            })?;
            ensure(best.fitness == s.best_fitness, row("best_fitness"), || {
                format!(
                    "is {}: its genome {} has fitness {}",
                    s.best_fitness, s.best_genome, best.fitness
                )
            })?;
            let ordered =
                (s.min_fitness as f64) <= s.mean_fitness && s.mean_fitness <= s.best_fitness as f64;
            ensure(ordered, row("mean_fitness"), || {
                format!(
                    "is {}: expected a value from min_fitness {} to best_fitness {}",
                    s.mean_fitness, s.min_fitness, s.best_fitness
                )
            })?;
            for (field, n) in [
                ("learners", s.learners),
                ("unique_genomes", s.unique_genomes),
                ("evaluations", r.evaluations),
            ] {
                ensure(n <= ga.population, row(field), || {
                    format!("is {n}: expected at most the population, {}", ga.population)
                })?;
            }
            ensure(
                r.learning_runs <= r.evaluations,
                row("learning_runs"),
                || format!("is {}: expected at most its evaluations", r.learning_runs),
            )?;
            ensure(
                r.seconds.is_finite() && r.seconds >= 0.0,
                row("seconds"),
                || format!("is {}: expected a wall time of 0 s or more", r.seconds),
            )?;
            evaluations += r.evaluations;
            learning_runs += r.learning_runs;
        }
        ensure(evaluations == self.known.len(), "known", || {
            format!(
                "holds {} evaluations where the history counts {evaluations}",
                self.known.len()
            )
        })?;
        let learners = self.known.iter().filter(|(g, _)| g.learns()).count();
        ensure(learning_runs == learners, "known", || {
            format!(
                "holds {learners} learners where the history counts {learning_runs} learning runs"
            )
        })?;
        // The populations must be those the run's seed breeds from the known fitness: an
        // edited genome, figure or seed replays to other ones.
        crate::genes::replay_populations(
            &self.settings,
            &self.history,
            Some(&self.population),
            |g| known.get(g).map(|e| e.fitness),
        )?;
        Ok(())
    }
}

fn bad_evaluation(genome: Genome, expected: &'static str) -> TrainError {
    TrainError::InvalidSetting {
        name: "evaluations",
        value: format!("with genome {genome}"),
        expected,
    }
}

/// The fitness of a generation computed by the caller of [`Evolution::run`] (e.g. in tasks
/// on a cluster): given the generation's number and the genomes of [`Evolution::ask`], the
/// evaluations of exactly those genomes, in any order, each once.
pub type Evaluate<'a, E> = dyn FnMut(usize, &[Genome]) -> Result<Vec<(Genome, Evaluation)>, E> + 'a;

/// A run of the GA with its evaluator.
pub struct Evolution {
    settings: EvolveSettings,
    ga: Ga,
    evaluator: Evaluator,
    history: Vec<GenerationRecord>,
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
        })
    }

    /// Continues a run from its checkpoint; the result is that of an uninterrupted run.
    /// The checkpoint is checked first ([`Checkpoint::check`]).
    pub fn resume(cp: Checkpoint, threads: usize) -> Result<Self, TrainError> {
        cp.check()?;
        let mut evaluator = Evaluator::new(cp.settings.learning, cp.settings.seed, threads)?;
        evaluator.preload(cp.known);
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
        self.step_with([], BatchCost::default())
    }

    /// Like [`Evolution::step`] with fitness computed elsewhere (e.g. on a cluster): `known`
    /// holds the evaluations of every genome of the population not yet in the cache.
    pub fn step_with(
        &mut self,
        known: impl IntoIterator<Item = (Genome, Evaluation)>,
        cost: BatchCost,
    ) -> Result<&GenerationRecord, TrainError> {
        self.check_not_finished()?;
        let start = Instant::now();
        self.evaluator.preload(known);
        let (fitness, extra) = self.evaluator.evaluate(self.ga.population())?;
        let stats = self.ga.tell(&fitness)?;
        self.history.push(GenerationRecord {
            stats,
            evaluations: cost.evaluations + extra.evaluations,
            learning_runs: cost.learning_runs + extra.learning_runs,
            steps: cost.steps + extra.steps,
            seconds: start.elapsed().as_secs_f64(),
        });
        Ok(self.history.last().expect("just pushed"))
    }

    /// The genomes of the current generation whose fitness is not known yet, each once,
    /// learners first: what a driver evaluating elsewhere must compute before
    /// [`Evolution::tell`]. Empty when every genome is in the cache, or the run is finished.
    pub fn ask(&self) -> Vec<Genome> {
        if self.finished() {
            return Vec::new();
        }
        self.evaluator.pending(self.ga.population())
    }

    /// The strict form of [`Evolution::step_with`] for drivers: `evaluations` must hold
    /// exactly the genomes of [`Evolution::ask`], in any order, each once, with figures that
    /// add up to the run's trials. `seconds` is the generation's wall time as the driver
    /// measured it (it is the row's `seconds`): finite, 0 or more.
    pub fn tell(
        &mut self,
        evaluations: Vec<(Genome, Evaluation)>,
        seconds: f64,
    ) -> Result<&GenerationRecord, TrainError> {
        self.check_not_finished()?;
        if !(seconds.is_finite() && seconds >= 0.0) {
            return Err(TrainError::InvalidSetting {
                name: "seconds",
                value: seconds.to_string(),
                expected: "a wall time in seconds, finite and 0 or more",
            });
        }
        let mut asked = self.ask();
        asked.sort_unstable();
        let mut given: Vec<Genome> = evaluations.iter().map(|(g, _)| *g).collect();
        given.sort_unstable();
        if let Some(pair) = given.windows(2).find(|p| p[0] == p[1]) {
            return Err(bad_evaluation(pair[0], "each asked genome once"));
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
        for (g, e) in &evaluations {
            check_counts(e, &self.settings.learning)
                .map_err(|expected| bad_evaluation(*g, expected))?;
        }
        let cost = BatchCost::of(&evaluations);
        self.step_with(evaluations, cost)?;
        let row = self.history.last_mut().expect("step_with pushed a row");
        row.seconds = seconds;
        Ok(row)
    }

    /// Runs the generations left: the one generation loop of every driver (the `evolve`
    /// binary, the Python `Evolution.run` and its cluster driver). Each generation is
    /// evaluated here, on this run's threads, when `evaluate` is `None`, or else by
    /// `evaluate` with the genomes not known yet (not called when there are none; the row's
    /// `seconds` then spans asking, evaluating and telling); then `on_generation` sees the
    /// run with the generation's row last in [`Evolution::history`] and says whether to go
    /// on. The first error of either callback, or of the run, stops the loop and is
    /// returned as it is: the run is then as after the last generation done.
    pub fn run<E: From<TrainError>>(
        &mut self,
        mut evaluate: Option<&mut Evaluate<'_, E>>,
        mut on_generation: impl FnMut(&Self) -> Result<ControlFlow<()>, E>,
    ) -> Result<(), E> {
        while !self.finished() {
            match evaluate.as_deref_mut() {
                None => {
                    self.step()?;
                }
                Some(evaluate) => {
                    let start = Instant::now();
                    let genomes = self.ask();
                    let found = if genomes.is_empty() {
                        Vec::new()
                    } else {
                        evaluate(self.ga.generation(), &genomes)?
                    };
                    self.tell(found, start.elapsed().as_secs_f64())?;
                }
            }
            if on_generation(self)?.is_break() {
                break;
            }
        }
        Ok(())
    }

    fn check_not_finished(&self) -> Result<(), TrainError> {
        if self.finished() {
            return Err(TrainError::RunFinished {
                generations: self.settings.ga.generations,
            });
        }
        Ok(())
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
