//! Tabular Q-learning of the paper's equation (3), one update per sampling step
//! (docs/MODEL.md, "Q-learning").

use rand::{Rng, RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};
use twolink_env_core::{
    ActionSet, Arm, ArmParams, ArmState, Integrator, Observed, Outcome, Reading, Step, TaskParams,
};

use twolink_env_core::simd::{self, Isa, Kernel, Path};

use crate::error::{TrainError, in_range};
use crate::fitness::Evaluation;
use crate::qtable::{BLOCK_LEN, MAX_ACTIONS, QTable};

/// Settings of one learning run (Table 2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LearnConfig {
    /// Learning rate α (default: 0.5).
    pub alpha: f64,
    /// Discount γ per step (default: 0.9999).
    pub gamma: f64,
    /// Exploration probability ε of ε-greedy (default: 0.01).
    pub epsilon: f64,
    /// Trials N of one learning run; the Q-table persists over all of them (default: 20 000).
    pub trials: u32,
    /// Sampling time, trial length and start state.
    #[serde(flatten)]
    pub task: TaskParams,
    /// Integrator of the arm (default: semi-implicit Euler).
    pub integrator: Integrator,
}

impl Default for LearnConfig {
    fn default() -> Self {
        Self {
            alpha: 0.5,
            gamma: 0.9999,
            epsilon: 0.01,
            trials: 20_000,
            task: TaskParams::default(),
            integrator: Integrator::default(),
        }
    }
}

impl LearnConfig {
    /// Checks α in (0, 1], γ and ε in [0, 1], trials ≥ 1 and the task.
    pub fn validate(&self) -> Result<(), TrainError> {
        in_range(
            "alpha",
            self.alpha,
            f64::MIN_POSITIVE,
            1.0,
            "a number in (0, 1]",
        )?;
        in_range("gamma", self.gamma, 0.0, 1.0, "a number in [0, 1]")?;
        in_range("epsilon", self.epsilon, 0.0, 1.0, "a number in [0, 1]")?;
        if self.trials == 0 {
            return Err(TrainError::InvalidSetting {
                name: "trials",
                value: "0".into(),
                expected: "an integer >= 1",
            });
        }
        self.task.validate()?;
        Ok(())
    }
}

/// What a learner works with: the body, what it observes and how it may act.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Learner {
    /// The arm.
    pub body: ArmParams,
    /// Observed variables; they fix the number of tabular states.
    pub observed: Observed,
    /// The discrete action set.
    pub actions: ActionSet,
}

impl Learner {
    /// The paper's comparison learner (section VII-4): the bare arm, all four variables,
    /// the nine actions of Table 8.
    pub fn paper_comparison() -> Self {
        Self {
            body: ArmParams::default(),
            observed: Observed::ALL,
            actions: ActionSet::Table8,
        }
    }
}

/// One sample of a recorded trial: the state after a step and the torque that led to it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time at the end of the step (s).
    pub t: f64,
    /// State after the step.
    pub state: ArmState,
    /// Torques held during the step (N·m).
    pub tau: [f64; 2],
}

/// The summary of a learning run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearnReport {
    /// The run's fitness, equation (4), its trials by ending and the integration steps
    /// actually simulated: the report's serde form, field by field.
    #[serde(flatten)]
    pub figures: Evaluation,
    /// Outcome of each trial, in order (`Running` marks a timeout).
    #[serde(skip)]
    pub outcomes: Vec<Outcome>,
    /// Length of each trial in steps, in the order of `outcomes`.
    #[serde(skip)]
    pub lengths: Vec<u32>,
    /// The last trial, step by step (present when recording was asked for).
    #[serde(skip)]
    pub last_trial: Option<Vec<Sample>>,
    /// The greedy trials of a run given [`Budget::greedy_every`], in order.
    #[serde(skip)]
    pub greedy: Vec<GreedyTrial>,
}

/// A trial of the learned table with no exploration and no learning (ε = 0, greedy ties to
/// the lowest action index), from the start state: the table's deterministic policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GreedyTrial {
    /// Env steps the learner had taken when the table was tried.
    pub env_steps: u64,
    /// How the trial ended (`Running` marks a timeout).
    pub outcome: Outcome,
    /// Its length in steps.
    pub steps: u32,
}

/// An env-step budget for a learning run, as deep-RL libraries give one: the run stops after
/// exactly `steps` env steps, in the middle of a trial if it falls there (that trial has no
/// outcome). With `greedy_every`, the table is tried greedily each time that many more
/// steps have been taken, and once more at the end (as SB3's evaluation callback does).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    /// Env steps the run may take, at least 1.
    pub steps: u64,
    /// Env steps between greedy trials of the table, at least 1; `None` for none.
    pub greedy_every: Option<u64>,
}

impl LearnReport {
    /// The report of trials with these `outcomes` and `lengths`, of which `steps` were
    /// simulated (less than their sum when one trial stands for many identical ones).
    pub(crate) fn tally(
        outcomes: Vec<Outcome>,
        lengths: Vec<u32>,
        steps: u64,
        last_trial: Option<Vec<Sample>>,
    ) -> Self {
        debug_assert_eq!(outcomes.len(), lengths.len());
        let count = |o: Outcome| outcomes.iter().filter(|&&x| x == o).count() as u32;
        let (successes, failures) = (count(Outcome::Success), count(Outcome::Failure));
        Self {
            figures: Evaluation {
                fitness: 100 * (i64::from(successes) - i64::from(failures)),
                successes,
                failures,
                timeouts: outcomes.len() as u32 - successes - failures,
                steps,
            },
            outcomes,
            lengths,
            last_trial,
            greedy: Vec::new(),
        }
    }

    /// Success rate per window of `window` trials: `(trials_end, rate)` pairs. The last
    /// window may be shorter.
    pub fn success_rate(&self, window: usize) -> Vec<(usize, f64)> {
        let window = window.max(1);
        self.outcomes
            .chunks(window)
            .enumerate()
            .map(|(i, c)| {
                let ok = c.iter().filter(|&&o| o == Outcome::Success).count();
                (i * window + c.len(), ok as f64 / c.len() as f64)
            })
            .collect()
    }
}

/// The ε threshold on a uniform `u64`: explore when a draw is below it.
pub(crate) fn epsilon_threshold(epsilon: f64) -> u64 {
    if epsilon >= 1.0 {
        u64::MAX
    } else {
        // Exact to 2⁻⁶⁴: P(draw < t) = t / 2⁶⁴.
        (epsilon * 18_446_744_073_709_551_616.0) as u64
    }
}

/// Runs `cfg.trials` trials of Q-learning from an empty table with the RNG seeded by `seed`.
///
/// Each step: choose ε-greedily (greedy ties broken uniformly), integrate one `dt`,
/// observe, update Q(s, a) towards `r` at a success or failure and towards
/// `r + γ·max Q(s′, ·)` otherwise (a truncation bootstraps as usual). With `record`, the
/// last trial is kept step by step. More than [`MAX_TRIALS`](crate::MAX_TRIALS) trials are
/// refused: the report keeps an outcome and a length per trial.
pub fn learn(
    learner: &Learner,
    cfg: &LearnConfig,
    seed: u64,
    record: bool,
) -> Result<LearnReport, TrainError> {
    crate::fitness::check_trials(cfg.trials)?;
    learn_on_path(simd::chosen(), learner, cfg, seed, record)
}

/// [`learn`] on the instruction path `path` (the portable one if this CPU cannot run
/// it): the same report on every path.
pub(crate) fn learn_on_path(
    path: Path,
    learner: &Learner,
    cfg: &LearnConfig,
    seed: u64,
    record: bool,
) -> Result<LearnReport, TrainError> {
    simd::run_on(
        path,
        Learn {
            learner,
            cfg,
            seed,
            record,
        },
    )
}

/// A whole learning run, as one kernel: every trial runs on one instruction path.
struct Learn<'a> {
    learner: &'a Learner,
    cfg: &'a LearnConfig,
    seed: u64,
    record: bool,
}

impl Kernel for Learn<'_> {
    type Output = Result<LearnReport, TrainError>;

    #[inline(always)]
    fn run<S: Isa>(self, isa: S) -> Self::Output {
        // The row shapes of the action sets (9 and 100 actions) are compiled apart, so that
        // addresses in the table and its one-block case are constants; any other size reads
        // the shape from the table.
        match row_shape(self.learner) {
            1 => learn_trials::<1, S>(isa, self.learner, self.cfg, self.seed, self.record),
            7 => learn_trials::<7, S>(isa, self.learner, self.cfg, self.seed, self.record),
            _ => learn_trials::<0, S>(isa, self.learner, self.cfg, self.seed, self.record),
        }
    }
}

/// The Q-table row shape a learner's loop is compiled for: 1 or 7 blocks (the nine actions
/// of Table 8 and the hundred of Table 5), or 0 for any other size (read from the table).
pub(crate) fn row_shape(learner: &Learner) -> usize {
    match learner.actions.len().div_ceil(BLOCK_LEN) {
        b @ (1 | 7) => b,
        _ => 0,
    }
}

/// [`learn`] with the Q-table's blocks per row fixed at `B` (0: read from the table), on
/// the instructions of `isa`.
#[inline(always)]
fn learn_trials<const B: usize, S: Isa>(
    isa: S,
    learner: &Learner,
    cfg: &LearnConfig,
    seed: u64,
    record: bool,
) -> Result<LearnReport, TrainError> {
    let (mut run, mut arm) = Run::<B>::new(learner, cfg, seed)?;
    let n = cfg.trials as usize;
    let mut outcomes = Vec::with_capacity(n);
    let mut lengths = Vec::with_capacity(n);
    let mut steps = 0u64;
    for _ in 0..n - 1 {
        let (o, k) = run.trial::<false, S>(isa, &mut arm, &mut Vec::new());
        outcomes.push(o);
        lengths.push(k);
        steps += u64::from(k);
    }
    let mut samples = Vec::new();
    let (o, k) = if record {
        run.trial::<true, S>(isa, &mut arm, &mut samples)
    } else {
        run.trial::<false, S>(isa, &mut arm, &mut samples)
    };
    outcomes.push(o);
    lengths.push(k);
    steps += u64::from(k);
    Ok(LearnReport::tally(
        outcomes,
        lengths,
        steps,
        record.then_some(samples),
    ))
}

/// [`learn`] on an env-step [`Budget`] instead of a trial count: trials run until
/// `budget.steps` env steps have been taken (at most `cfg.trials` of them finish), with the
/// greedy trials the budget asks for. The report counts the finished trials; `steps` is the
/// env steps taken. The learning itself is that of [`learn`] with the same seed: its
/// finished trials are the first trials of a run of [`learn`].
pub fn learn_for(
    learner: &Learner,
    cfg: &LearnConfig,
    seed: u64,
    budget: &Budget,
) -> Result<LearnReport, TrainError> {
    budget.validate()?;
    simd::dispatch(LearnFor {
        learner,
        cfg,
        seed,
        budget,
    })
}

impl Budget {
    /// Checks that the budget and the greedy interval are at least one step.
    pub fn validate(&self) -> Result<(), TrainError> {
        for (name, steps) in [
            ("budget", Some(self.steps)),
            ("greedy_every", self.greedy_every),
        ] {
            if steps == Some(0) {
                return Err(TrainError::InvalidSetting {
                    name,
                    value: "0".into(),
                    expected: "an integer of at least 1 (env steps)",
                });
            }
        }
        Ok(())
    }
}

/// A learning run on a budget, as one kernel.
struct LearnFor<'a> {
    learner: &'a Learner,
    cfg: &'a LearnConfig,
    seed: u64,
    budget: &'a Budget,
}

impl Kernel for LearnFor<'_> {
    type Output = Result<LearnReport, TrainError>;

    #[inline(always)]
    fn run<S: Isa>(self, isa: S) -> Self::Output {
        match row_shape(self.learner) {
            1 => learn_budget::<1, S>(isa, self.learner, self.cfg, self.seed, self.budget),
            7 => learn_budget::<7, S>(isa, self.learner, self.cfg, self.seed, self.budget),
            _ => learn_budget::<0, S>(isa, self.learner, self.cfg, self.seed, self.budget),
        }
    }
}

/// [`learn_for`] with the row shape fixed, on `isa`.
#[inline(always)]
fn learn_budget<const B: usize, S: Isa>(
    isa: S,
    learner: &Learner,
    cfg: &LearnConfig,
    seed: u64,
    budget: &Budget,
) -> Result<LearnReport, TrainError> {
    let (mut run, mut arm) = Run::<B>::new(learner, cfg, seed)?;
    let mut probe = arm.clone();
    let n = cfg.trials as usize;
    let (mut outcomes, mut lengths) = (Vec::new(), Vec::new());
    let mut greedy = Vec::new();
    let every = budget.greedy_every.unwrap_or(u64::MAX);
    let mut next_greedy = every;
    // The one check in the loop: the next env-step count at which something happens.
    let mut next_event = next_greedy.min(budget.steps);
    let mut taken = 0u64;
    'run: while outcomes.len() < n {
        arm.reset();
        let mut s = run.index(isa, &arm);
        loop {
            let (step, s2) = run.step::<false, S>(isa, &mut arm, s, &mut Vec::new());
            taken += 1;
            if step.done() {
                outcomes.push(step.outcome);
                lengths.push(arm.steps());
            }
            if taken == next_event {
                if taken == next_greedy {
                    greedy.push(run.greedy_trial(isa, &mut probe, taken));
                    next_greedy = next_greedy.saturating_add(every);
                }
                if taken == budget.steps {
                    break 'run;
                }
                next_event = next_greedy.min(budget.steps);
            }
            if step.done() {
                break;
            }
            s = s2;
        }
    }
    if budget.greedy_every.is_some()
        && greedy.last().map(|g: &GreedyTrial| g.env_steps) != Some(taken)
    {
        greedy.push(run.greedy_trial(isa, &mut probe, taken));
    }
    let mut report = LearnReport::tally(outcomes, lengths, taken, None);
    report.greedy = greedy;
    Ok(report)
}

/// `pairs` followed by zero torques up to [`MAX_ACTIONS`].
fn padded(pairs: &[[f64; 2]]) -> [[f64; 2]; MAX_ACTIONS] {
    let mut out = [[0.0; 2]; MAX_ACTIONS];
    out[..pairs.len()].copy_from_slice(pairs);
    out
}

/// A learning run whose Q-table rows have `B` blocks (0: as many as the table says).
pub(crate) struct Run<const B: usize> {
    table: QTable,
    rng: Pcg64Mcg,
    /// Place values of the observed variables' bins in the state index.
    weights: [u64; 4],
    n_actions: usize,
    /// The action set's torques (N·m), padded to [`MAX_ACTIONS`] so that a chosen action
    /// indexes them without a bounds check.
    pairs: [[f64; 2]; MAX_ACTIONS],
    alpha: f64,
    /// 1 − α.
    keep: f64,
    gamma: f64,
    explore_below: u64,
}

impl<const B: usize> Run<B> {
    /// A learner with an empty table and its arm at the start state.
    pub(crate) fn new(
        learner: &Learner,
        cfg: &LearnConfig,
        seed: u64,
    ) -> Result<(Self, Arm), TrainError> {
        cfg.validate()?;
        let arm = Arm::new(learner.body, cfg.task, cfg.integrator)?;
        let run = Run {
            table: QTable::new(learner.observed.n_states(), learner.actions.len()),
            rng: Pcg64Mcg::seed_from_u64(seed),
            weights: learner.observed.weights(),
            n_actions: learner.actions.len(),
            pairs: padded(learner.actions.pairs()),
            alpha: cfg.alpha,
            keep: 1.0 - cfg.alpha,
            gamma: cfg.gamma,
            explore_below: epsilon_threshold(cfg.epsilon),
        };
        Ok((run, arm))
    }

    /// An ε-greedy action in state `s`, greedy ties broken uniformly.
    #[inline(always)]
    pub(crate) fn choose<S: Isa>(&mut self, isa: S, s: usize) -> usize {
        let n = self.n_actions;
        if self.rng.next_u64() < self.explore_below {
            return self.rng.random_range(0..n);
        }
        let ties = self.table.ties(s);
        if ties == 1 {
            self.table.first_greedy(s)
        } else {
            let r = self.rng.random_range(0..ties);
            self.table.tied_in::<B, S>(isa, s, r)
        }
    }

    /// The torques of action `a` (N·m).
    #[inline(always)]
    pub(crate) fn torques(&self, a: usize) -> [f64; 2] {
        self.pairs[a % MAX_ACTIONS]
    }

    /// Equation (3) for action `a` taken in state `s`, which led to `step` and the state
    /// `s2`: Q(s, a) moves towards `r` at a success or failure and towards
    /// `r + γ·max Q(s2, ·)` otherwise.
    #[inline(always)]
    pub(crate) fn update<S: Isa>(&mut self, isa: S, s: usize, a: usize, step: &Step, s2: usize) {
        let target = if step.outcome.is_terminal() {
            step.reward
        } else {
            step.reward + self.gamma * self.table.max(s2)
        };
        let q = self.table.get_in::<B>(s, a);
        self.table
            .set_in::<B, S>(isa, s, a, self.keep * q + self.alpha * target);
    }

    /// The state index of `reading`.
    #[inline(always)]
    pub(crate) fn index_of<S: Isa>(&self, isa: S, reading: &Reading) -> usize {
        reading.index_on(isa, self.weights)
    }

    /// The state index of the arm's current state.
    #[inline(always)]
    fn index<S: Isa>(&self, isa: S, arm: &Arm) -> usize {
        Reading::of_on(isa, arm.state()).index_on(isa, self.weights)
    }

    /// One learning step from state index `s`: choose, integrate, observe, update. Returns
    /// the step and the new state's index.
    #[inline(always)]
    fn step<const RECORD: bool, S: Isa>(
        &mut self,
        isa: S,
        arm: &mut Arm,
        s: usize,
        samples: &mut Vec<Sample>,
    ) -> (Step, usize) {
        let a = self.choose(isa, s);
        let tau = self.torques(a);
        let (step, reading) = arm.step_read_on(isa, tau);
        let s2 = reading.index_on(isa, self.weights);
        self.update(isa, s, a, &step, s2);
        if RECORD {
            samples.push(Sample {
                t: arm.time(),
                state: *arm.state(),
                tau,
            });
        }
        (step, s2)
    }

    /// A greedy trial of the table on `arm` (its own arm, not the learner's): no
    /// exploration, no update, greedy ties to the lowest action index.
    fn greedy_trial<S: Isa>(&self, isa: S, arm: &mut Arm, env_steps: u64) -> GreedyTrial {
        arm.reset();
        let mut s = self.index(isa, arm);
        loop {
            let tau = self.torques(self.table.first_greedy(s));
            let (step, reading) = arm.step_read_on(isa, tau);
            if step.done() {
                return GreedyTrial {
                    env_steps,
                    outcome: step.outcome,
                    steps: arm.steps(),
                };
            }
            s = reading.index_on(isa, self.weights);
        }
    }

    /// One trial from the task's start; returns its outcome and length in steps.
    #[inline(always)]
    fn trial<const RECORD: bool, S: Isa>(
        &mut self,
        isa: S,
        arm: &mut Arm,
        samples: &mut Vec<Sample>,
    ) -> (Outcome, u32) {
        arm.reset();
        let mut s = self.index(isa, arm);
        loop {
            let (step, s2) = self.step::<RECORD, S>(isa, arm, s, samples);
            if step.done() {
                return (step.outcome, arm.steps());
            }
            s = s2;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_machine_code_learns_the_same() {
        // The AVX2 path changes the instructions, not the arithmetic: the whole report, each
        // trial's outcome and the last trial step by step (its trajectory), is the same.
        let body = ArmParams::default()
            .with_dampers(0.7, 0.8)
            .with_springs(0.4, 0.5);
        let learners = [
            Learner::paper_comparison(),
            Learner {
                body,
                observed: Observed::ALL,
                actions: ActionSet::Table5,
            },
            Learner {
                body: ArmParams::default().with_springs(0.9, 0.6),
                observed: Observed::NONE,
                actions: ActionSet::Table5,
            },
        ];
        let cfg = LearnConfig {
            trials: 300,
            ..LearnConfig::default()
        };
        for learner in &learners {
            let chosen = learn(learner, &cfg, 7, true).unwrap();
            assert!(chosen.figures.steps > 0);
            // Every path the CPU runs: the same report.
            for path in simd::available() {
                let r = learn_on_path(path, learner, &cfg, 7, true).unwrap();
                assert_eq!(r, chosen, "{learner:?} {path:?}");
            }
        }
    }
}
