//! Learning runs four at a time on one thread, their arms stepped in lockstep.
//!
//! One learning run is a long chain: each step's action waits for the last step's state,
//! and the next state for that action. A thread that holds four runs steps their four arms
//! as one [`Arms4`] (one vector instruction per operation of the physics) and then does
//! each run's ε-greedy choice and update, so the four runs' chains overlap. When a run
//! ends, its lane takes the next run of the shared queue; a lane with nothing left idles
//! until the others end, and a thread with nothing left takes runs over from a busy one
//! (see [`queue`]).
//!
//! Each run is computed exactly as [`learn`](crate::learn) computes it alone: its own
//! generator, its own table, the same choices and updates in the same order, and an arm
//! whose every step is bit for bit an [`Arm`](twolink_env_core::Arm)'s. So its report does
//! not depend on which lane or thread ran it, or beside which other runs (tested).

mod queue;

use twolink_env_core::simd::{self, ARM_LANES, Arms4, Isa, Kernel, Path};
use twolink_env_core::{ArmParams, ArmState, Integrator, Outcome, Reading};

use queue::{HandedRun, Queue};

use crate::error::TrainError;
use crate::qlearning::{self, LearnConfig, LearnReport, Learner, Run, row_shape};

/// One learning run to do: who learns, and the seed of its generator.
pub type Job = (Learner, u64);

/// A finished run: its index in the jobs, and its report or why it could not start.
pub(crate) type Done = (usize, Result<LearnReport, TrainError>);

/// Learns every `(learner, seed)` of `jobs` on the calling thread, each for `cfg.trials`
/// trials, and reports them in order: the reports [`learn`](crate::learn) gives each alone
/// (without the recorded last trial), computed four at a time in lockstep (see the
/// module's text). With an integrator other than semi-implicit Euler, one at a time.
///
/// ```
/// use twolink_trainers::{Genome, LearnConfig, learn, learn_all};
/// let learner = "1117845".parse::<Genome>().unwrap().phenotype();
/// let cfg = LearnConfig { trials: 50, ..LearnConfig::default() };
/// let jobs: Vec<_> = (0..5).map(|seed| (learner, seed)).collect();
/// let reports = learn_all(&jobs, &cfg);
/// assert_eq!(reports[3], learn(&learner, &cfg, 3, false));
/// ```
pub fn learn_all(jobs: &[Job], cfg: &LearnConfig) -> Vec<Result<LearnReport, TrainError>> {
    learn_jobs(simd::chosen(), None, jobs, cfg)
        .into_iter()
        .map(|(_, r)| r)
        .collect()
}

/// [`learn_all`] on the instruction path `path` (the portable one if this CPU cannot run
/// it: the same reports on every path) and on every thread of `pool` (on the calling
/// thread without one), each report with its job's index, in job order.
pub(crate) fn learn_jobs(
    path: Path,
    pool: Option<&rayon::ThreadPool>,
    jobs: &[Job],
    cfg: &LearnConfig,
) -> Vec<Done> {
    if let Err(e) = cfg.validate() {
        return (0..jobs.len()).map(|i| (i, Err(e.clone()))).collect();
    }
    // [`Arms4`] integrates by semi-implicit Euler only: runs of another integrator go alone.
    if cfg.integrator != Integrator::SemiImplicitEuler {
        let alone = |(i, (l, seed)): (usize, &Job)| {
            (i, qlearning::learn_on_path(path, l, cfg, *seed, false))
        };
        return match pool {
            Some(pool) => pool.install(|| {
                use rayon::prelude::*;
                jobs.par_iter()
                    .enumerate()
                    .with_max_len(1)
                    .map(alone)
                    .collect()
            }),
            None => jobs.iter().enumerate().map(alone).collect(),
        };
    }
    let mut out = Vec::with_capacity(jobs.len());
    // Runs of each row shape go through the lanes together.
    for blocks in [1, 7, 0] {
        let (idx, group): (Vec<usize>, Vec<Job>) = jobs
            .iter()
            .enumerate()
            .filter(|(_, (l, _))| row_shape(l) == blocks)
            .map(|(i, j)| (i, *j))
            .unzip();
        if group.is_empty() {
            continue;
        }
        let done = match blocks {
            1 => learn_row_shape::<1>(path, pool, &group, cfg),
            7 => learn_row_shape::<7>(path, pool, &group, cfg),
            _ => learn_row_shape::<0>(path, pool, &group, cfg),
        };
        out.extend(done.into_iter().map(|(k, r)| (idx[k], r)));
    }
    out.sort_by_key(|(i, _)| *i);
    out
}

/// A learning run in a lane, with what it has tallied so far.
struct LaneRun<const B: usize> {
    /// Its index in the jobs.
    job: usize,
    run: Run<B>,
    /// The state index the arm is in.
    s: usize,
    /// The action chosen there, which the next step takes.
    a: usize,
    outcomes: Vec<Outcome>,
    lengths: Vec<u32>,
    steps: u64,
}

/// Steps between two looks at whether another thread waits for a run.
const LOOK_EVERY: u32 = 4096;

/// Four lanes of runs whose Q-table rows have `B` blocks, on one thread, on the
/// instructions of `S`.
struct Lanes<'q, 'a, const B: usize, S: Isa> {
    isa: S,
    queue: &'q Queue<'a, B>,
    cfg: &'q LearnConfig,
    arms: Arms4,
    /// The place values of each variable, lane by lane (0 in an idle lane).
    weights: [[u64; ARM_LANES]; 4],
    /// The torques of each lane's chosen action (N·m; 0 in an idle lane).
    tau: [[f64; 2]; ARM_LANES],
    slots: [Option<LaneRun<B>>; ARM_LANES],
    /// Lanes holding a run.
    busy: usize,
    done: Vec<Done>,
}

/// Learns `jobs`, whose Q-table rows have `B` blocks, on every thread of `pool` (or on
/// this thread) and on the instruction path `path`, the runs handed between threads at the
/// end so that none waits while another holds several.
fn learn_row_shape<const B: usize>(
    path: Path,
    pool: Option<&rayon::ThreadPool>,
    jobs: &[Job],
    cfg: &LearnConfig,
) -> Vec<Done> {
    let queue = Queue::<B>::new(jobs);
    let work = || simd::run_on(path, Work { queue: &queue, cfg });
    match pool {
        Some(pool) => pool.broadcast(|_| work()).into_iter().flatten().collect(),
        None => work(),
    }
}

/// One thread's share of an evaluation in lockstep, as a kernel: its whole loop runs on
/// one instruction path.
struct Work<'q, 'a, const B: usize> {
    queue: &'q Queue<'a, B>,
    cfg: &'q LearnConfig,
}

impl<const B: usize> Kernel for Work<'_, '_, B> {
    type Output = Vec<Done>;
    #[inline(always)]
    fn run<S: Isa>(self, isa: S) -> Vec<Done> {
        Lanes::<B, S>::work(isa, self.queue, self.cfg)
    }
}

impl<'q, 'a, const B: usize, S: Isa> Lanes<'q, 'a, B, S> {
    /// Takes runs from `queue` until every run is finished; returns those this thread
    /// finished.
    #[inline(always)]
    fn work(isa: S, queue: &'q Queue<'a, B>, cfg: &'q LearnConfig) -> Vec<Done> {
        let arms = match Arms4::new(&[ArmParams::default(); ARM_LANES], cfg.task) {
            Ok(arms) => arms,
            Err(e) => {
                let e = TrainError::from(e);
                return std::iter::from_fn(|| queue.take())
                    .map(|i| {
                        queue.finished();
                        (i, Err(e.clone()))
                    })
                    .collect();
            }
        };
        let mut lanes = Lanes {
            isa,
            queue,
            cfg,
            arms,
            weights: [[0; ARM_LANES]; 4],
            tau: [[0.0; 2]; ARM_LANES],
            slots: std::array::from_fn(|_| None),
            busy: 0,
            done: Vec::new(),
        };
        loop {
            for lane in 0..ARM_LANES {
                lanes.fill(lane);
            }
            let mut count = 0u32;
            while lanes.busy > 0 {
                lanes.step();
                count = count.wrapping_add(1);
                if count.is_multiple_of(LOOK_EVERY) && queue.wants(lanes.busy) {
                    lanes.hand_over();
                }
            }
            let runs = queue.wait_for_run(ARM_LANES);
            if runs.is_empty() {
                return lanes.done;
            }
            // Runs handed over by another thread continue here.
            for (lane, handed) in runs.into_iter().enumerate() {
                lanes.place(lane, handed.run, handed.state, handed.steps);
            }
        }
    }

    /// Starts the next job of the queue in `lane` if it is empty, and chooses its first
    /// action; leaves it empty if no job is left.
    fn fill(&mut self, lane: usize) {
        if self.slots[lane].is_some() {
            return;
        }
        self.tau[lane] = [0.0; 2];
        while let Some(job) = self.queue.take() {
            let (learner, seed) = &self.queue.jobs[job];
            match Run::<B>::new(learner, self.cfg, *seed) {
                Ok((mut run, _)) => {
                    let s = run.index_of(self.isa, &Reading::of(&self.cfg.task.start));
                    let a = run.choose(self.isa, s);
                    let slot = LaneRun {
                        job,
                        run,
                        s,
                        a,
                        outcomes: Vec::with_capacity(self.cfg.trials as usize),
                        lengths: Vec::with_capacity(self.cfg.trials as usize),
                        steps: 0,
                    };
                    let start = self.cfg.task.start;
                    self.place(lane, slot, start, 0);
                    return;
                }
                Err(e) => {
                    self.queue.finished();
                    self.done.push((job, Err(e)));
                }
            }
        }
    }

    /// Puts `slot` into `lane`, its arm in `state` at step `steps`.
    fn place(&mut self, lane: usize, slot: LaneRun<B>, state: ArmState, steps: u32) {
        let learner = &self.queue.jobs[slot.job].0;
        // The body was validated when the run started (`Run::new` builds its arm).
        if let Err(e) = self.arms.set_body(lane, &learner.body) {
            self.queue.finished();
            self.done.push((slot.job, Err(e.into())));
            return;
        }
        self.arms.set_state(lane, state, steps);
        for (v, w) in learner.observed.weights().into_iter().enumerate() {
            self.weights[v][lane] = w;
        }
        self.tau[lane] = slot.run.torques(slot.a);
        self.slots[lane] = Some(slot);
        self.busy += 1;
    }

    /// Hands half of this thread's runs to the queue for a waiting thread.
    #[cold]
    fn hand_over(&mut self) {
        let mut runs = Vec::new();
        for lane in 0..ARM_LANES {
            if runs.len() == self.busy / 2 {
                break;
            }
            if let Some(slot) = self.slots[lane].take() {
                self.busy -= 1;
                self.tau[lane] = [0.0; 2];
                let (state, steps) = (self.arms.state(lane), self.arms.steps(lane));
                self.arms.reset(lane);
                runs.push(HandedRun {
                    run: slot,
                    state,
                    steps,
                });
            }
        }
        self.queue.hand_over(runs);
    }

    /// One learning step of every run: step the four arms with the chosen actions, then
    /// in each lane observe, update and choose the next action. A run whose trial ended
    /// starts the next trial, or hands its lane on after its last.
    #[inline(always)]
    fn step(&mut self) {
        let isa = self.isa;
        let (steps, index) = self.arms.step_index_on(isa, self.tau, &self.weights);
        for lane in 0..ARM_LANES {
            let Some(slot) = &mut self.slots[lane] else {
                // Keep an idle arm at the start, far from the polynomials' range.
                self.arms.reset(lane);
                continue;
            };
            let (step, s2) = (&steps[lane], index[lane]);
            slot.run.update(isa, slot.s, slot.a, step, s2);
            slot.s = s2;
            if step.done() {
                slot.outcomes.push(step.outcome);
                slot.lengths.push(self.arms.steps(lane));
                slot.steps += u64::from(self.arms.steps(lane));
                self.arms.reset(lane);
                slot.s = slot.run.index_of(isa, &Reading::of(&self.cfg.task.start));
                if slot.outcomes.len() == self.cfg.trials as usize {
                    self.finish(lane);
                    continue;
                }
            }
            slot.a = slot.run.choose(isa, slot.s);
            self.tau[lane] = slot.run.torques(slot.a);
        }
    }

    /// Reports the run of `lane`, which has done its last trial, and refills the lane.
    #[cold]
    fn finish(&mut self, lane: usize) {
        if let Some(slot) = self.slots[lane].take() {
            self.busy -= 1;
            self.queue.finished();
            let report = LearnReport::tally(slot.outcomes, slot.lengths, slot.steps, None);
            self.done.push((slot.job, Ok(report)));
        }
        self.fill(lane);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::genome::Genome;
    use crate::learn;
    use twolink_env_core::{ActionSet, Observed};

    /// One thread's share of `queue`, on the chosen path.
    fn on_chosen<const B: usize>(queue: &Queue<'_, B>, cfg: &LearnConfig) -> Vec<Done> {
        simd::dispatch(Work { queue, cfg })
    }

    /// The jobs' reports by lockstep on one thread, in job order.
    fn by_lockstep(jobs: &[Job], cfg: &LearnConfig) -> Vec<Result<LearnReport, TrainError>> {
        let got = learn_all(jobs, cfg);
        assert_eq!(got.len(), jobs.len());
        got
    }

    #[test]
    fn each_run_learns_what_it_learns_alone() {
        // Seven learners of the GA's kind, so that lanes are refilled at different times and
        // the last runs finish beside idle lanes: bodies, observed variables and seeds differ.
        let cfg = LearnConfig {
            trials: 150,
            ..LearnConfig::default()
        };
        let jobs: Vec<Job> = [
            [1, 1, 1, 7, 8, 4, 5],
            [0, 0, 1, 0, 0, 0, 0],
            [0, 1, 1, 3, 2, 9, 1],
            [1, 0, 1, 7, 8, 4, 5],
            [0, 0, 1, 9, 9, 9, 9],
            [1, 1, 1, 0, 5, 2, 7],
            [0, 0, 1, 7, 8, 4, 5],
        ]
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let learner = Genome::new(*g).unwrap().phenotype();
            (learner, 1000 + i as u64)
        })
        .collect();
        let alone: Vec<_> = jobs
            .iter()
            .map(|(learner, seed)| learn(learner, &cfg, *seed, false).unwrap())
            .collect();
        assert!(alone.iter().all(|r| r.figures.steps > 0));
        let got = by_lockstep(&jobs, &cfg);
        for (report, alone) in got.into_iter().zip(&alone) {
            assert_eq!(&report.unwrap(), alone);
        }
        // On every instruction path the CPU can run, the same reports.
        for path in simd::available() {
            let got = learn_jobs(path, None, &jobs, &cfg);
            for ((_, report), alone) in got.into_iter().zip(&alone) {
                assert_eq!(&report.unwrap(), alone, "{path:?}");
            }
        }
    }

    #[test]
    fn runs_handed_to_another_thread_learn_as_alone() {
        // The second thread starts only once the first has taken every job, so it waits
        // and the first hands two of its four runs over, mid-trial.
        let cfg = LearnConfig {
            trials: 300,
            ..LearnConfig::default()
        };
        let jobs: Vec<Job> = [[1, 1, 1, 7, 8, 4, 5], [0, 1, 1, 3, 2, 9, 1]]
            .iter()
            .flat_map(|g| {
                let learner = Genome::new(*g).unwrap().phenotype();
                [(learner, 1), (learner, 2)]
            })
            .collect();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let queue = Queue::<7>::new(&jobs);
        let mut done: Vec<Done> = pool
            .broadcast(|ctx| {
                while ctx.index() == 1 && !queue.all_started() {
                    std::thread::yield_now();
                }
                on_chosen(&queue, &cfg)
            })
            .into_iter()
            .flatten()
            .collect();
        assert!(queue.handovers() > 0);
        done.sort_by_key(|(i, _)| *i);
        assert_eq!(done.len(), jobs.len());
        for ((learner, seed), (_, report)) in jobs.iter().zip(done) {
            assert_eq!(report.unwrap(), learn(learner, &cfg, *seed, false).unwrap());
        }
    }

    #[test]
    fn nine_actions_learn_as_alone_too() {
        let cfg = LearnConfig {
            trials: 200,
            ..LearnConfig::default()
        };
        let jobs: Vec<Job> = (0..3)
            .map(|i| {
                let learner = Learner {
                    observed: Observed::ALL,
                    actions: ActionSet::Table8,
                    ..Learner::paper_comparison()
                };
                (learner, 7 + i)
            })
            .collect();
        for ((learner, seed), report) in jobs.iter().zip(by_lockstep(&jobs, &cfg)) {
            assert_eq!(report.unwrap(), learn(learner, &cfg, *seed, false).unwrap());
        }
    }

    #[test]
    fn a_bad_body_fails_its_own_run_only() {
        let cfg = LearnConfig {
            trials: 20,
            ..LearnConfig::default()
        };
        let good = Learner {
            actions: ActionSet::Table5,
            ..Learner::paper_comparison()
        };
        let mut bad = good;
        bad.body.c2 = -1.0;
        let jobs = vec![(good, 1), (bad, 2), (good, 3)];
        let got = by_lockstep(&jobs, &cfg);
        assert_eq!(
            got[0].as_ref().unwrap(),
            &learn(&good, &cfg, 1, false).unwrap()
        );
        let e = got[1].as_ref().unwrap_err().to_string();
        assert!(e.contains("c2"), "{e}");
        assert_eq!(
            got[2].as_ref().unwrap(),
            &learn(&good, &cfg, 3, false).unwrap()
        );
    }
}
