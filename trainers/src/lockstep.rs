//! Learning runs four at a time on one thread, their arms stepped in lockstep.
//!
//! One learning run is a long chain: each step's action waits for the last step's state,
//! and the next state for that action. A thread that holds four runs steps their four arms
//! as one [`Arms4`] (one vector instruction per operation of the physics) and then does
//! each run's ε-greedy choice and update, so the four runs' chains overlap. When a run
//! ends, its lane takes the next run of the shared queue; a lane with nothing left idles
//! until the others end.
//!
//! Each run is computed exactly as [`learn`](crate::learn) computes it alone: its own
//! generator, its own table, the same choices and updates in the same order, and an arm
//! whose every step is bit for bit an [`Arm`](twolink_env_core::Arm)'s. So its report does
//! not depend on which lane or thread ran it, or beside which other runs (tested).

use std::sync::atomic::{AtomicUsize, Ordering};

use twolink_env_core::{ARM_LANES, ArmParams, Arms4, Integrator, Outcome, Reading};

use crate::error::TrainError;
use crate::qlearning::{LearnConfig, LearnReport, Learner, Run};
use crate::qtable::LANES;

/// One learning run to do: who learns, and the seed of its generator.
pub type Job = (Learner, u64);

/// A finished run: its index in the jobs, and its report or why it could not start.
pub(crate) type Done = (usize, Result<LearnReport, TrainError>);

/// Whether the runs of `cfg` can be stepped in lockstep: [`Arms4`] integrates by
/// semi-implicit Euler only.
pub(crate) fn supports(cfg: &LearnConfig) -> bool {
    cfg.integrator == Integrator::SemiImplicitEuler
}

/// Learns every `(learner, seed)` of `jobs` on the calling thread, each for `cfg.trials`
/// trials, and reports them in order: the reports [`learn`](crate::learn) gives each alone
/// (without the recorded last trial), computed four at a time in lockstep (see the
/// module's text). With an integrator other than semi-implicit Euler, one at a time.
///
/// ```
/// use twolink_trainers::{Genome, LearnConfig, Learner, learn, learn_all};
/// let p = "1117845".parse::<Genome>().unwrap().phenotype();
/// let learner = Learner { body: p.body, observed: p.observed, actions: p.actions };
/// let cfg = LearnConfig { trials: 50, ..LearnConfig::default() };
/// let jobs: Vec<_> = (0..5).map(|seed| (learner, seed)).collect();
/// let reports = learn_all(&jobs, &cfg);
/// assert_eq!(reports[3], learn(&learner, &cfg, 3, false));
/// ```
pub fn learn_all(jobs: &[Job], cfg: &LearnConfig) -> Vec<Result<LearnReport, TrainError>> {
    if let Err(e) = cfg.validate() {
        return vec![Err(e); jobs.len()];
    }
    if !supports(cfg) {
        return jobs
            .iter()
            .map(|(l, seed)| crate::learn(l, cfg, *seed, false))
            .collect();
    }
    let mut out: Vec<Option<Result<LearnReport, TrainError>>> = vec![None; jobs.len()];
    // Runs of each row shape go through the lanes together.
    for blocks in [1, 7, 0] {
        let (idx, group): (Vec<usize>, Vec<Job>) = jobs
            .iter()
            .enumerate()
            .filter(|(_, (l, _))| shape(l) == blocks)
            .map(|(i, j)| (i, *j))
            .unzip();
        for (k, r) in learn_queue(&group, cfg, &AtomicUsize::new(0)) {
            out[idx[k]] = Some(r);
        }
    }
    // Every job has one of the three shapes, so every entry is filled.
    out.into_iter().flatten().collect()
}

/// The Q-table row shape a run is compiled for: 1 or 7 blocks (Tables 8 and 5), or 0 for
/// any other (read from the table).
fn shape(l: &Learner) -> usize {
    match l.actions.len().div_ceil(LANES) {
        b @ (1 | 7) => b,
        _ => 0,
    }
}

/// Takes jobs from `jobs` (the next index is `next`, shared with other threads) and learns
/// them on this thread, up to four at a time, until none are left. Every run's action set
/// must have the same row [`shape`].
pub(crate) fn learn_queue(jobs: &[Job], cfg: &LearnConfig, next: &AtomicUsize) -> Vec<Done> {
    debug_assert!(supports(cfg));
    let blocks = jobs.first().map_or(0, |(l, _)| shape(l));
    debug_assert!(jobs.iter().all(|(l, _)| shape(l) == blocks));
    // The row shapes of the two action sets are compiled apart, as in `learn`.
    match blocks {
        1 => Lanes::<1>::work(jobs, cfg, next),
        7 => Lanes::<7>::work(jobs, cfg, next),
        _ => Lanes::<0>::work(jobs, cfg, next),
    }
}

/// A run in a lane.
struct Slot<const B: usize> {
    /// Its index in the jobs.
    job: usize,
    run: Run<B, true>,
    /// The state index the arm is in.
    s: usize,
    /// The action chosen there, which the next step takes.
    a: usize,
    outcomes: Vec<Outcome>,
    steps: u64,
}

/// Four lanes of runs whose Q-table rows have `B` blocks.
struct Lanes<'a, const B: usize> {
    jobs: &'a [Job],
    cfg: &'a LearnConfig,
    next: &'a AtomicUsize,
    arms: Arms4,
    /// The place values of each variable, lane by lane (0 in an idle lane).
    weights: [[u64; ARM_LANES]; 4],
    /// The torques of each lane's chosen action (N·m; 0 in an idle lane).
    tau: [[f64; 2]; ARM_LANES],
    slots: [Option<Slot<B>>; ARM_LANES],
    /// Lanes holding a run.
    busy: usize,
    done: Vec<Done>,
}

impl<'a, const B: usize> Lanes<'a, B> {
    fn work(jobs: &'a [Job], cfg: &'a LearnConfig, next: &'a AtomicUsize) -> Vec<Done> {
        let arms = match Arms4::new(&[ArmParams::default(); ARM_LANES], cfg.task) {
            Ok(arms) => arms,
            Err(e) => return drain(jobs, next, &TrainError::from(e)),
        };
        let mut lanes = Lanes::<B> {
            jobs,
            cfg,
            next,
            arms,
            weights: [[0; ARM_LANES]; 4],
            tau: [[0.0; 2]; ARM_LANES],
            slots: std::array::from_fn(|_| None),
            busy: 0,
            done: Vec::new(),
        };
        for lane in 0..ARM_LANES {
            lanes.fill(lane);
        }
        while lanes.busy > 0 {
            lanes.step();
        }
        lanes.done
    }

    /// Starts the next job of the queue in `lane` and chooses its first action, or leaves
    /// the lane empty if there is none.
    fn fill(&mut self, lane: usize) {
        self.tau[lane] = [0.0; 2];
        while let Some(job) = take(self.jobs, self.next) {
            let (learner, seed) = &self.jobs[job];
            let started = Run::<B, true>::new(learner, self.cfg, *seed).and_then(|(run, _)| {
                self.arms.set_body(lane, &learner.body)?;
                Ok(run)
            });
            match started {
                Ok(mut run) => {
                    self.arms.reset(lane);
                    for (v, w) in learner.observed.weights().into_iter().enumerate() {
                        self.weights[v][lane] = w;
                    }
                    let s = run.index_of(&Reading::of(&self.cfg.task.start));
                    let a = run.choose(s);
                    self.tau[lane] = run.torques(a);
                    self.slots[lane] = Some(Slot {
                        job,
                        run,
                        s,
                        a,
                        outcomes: Vec::with_capacity(self.cfg.trials as usize),
                        steps: 0,
                    });
                    self.busy += 1;
                    return;
                }
                Err(e) => self.done.push((job, Err(e))),
            }
        }
    }

    /// One learning step of every run: step the four arms with the chosen actions, then
    /// in each lane observe, update and choose the next action. A run whose trial ended
    /// starts the next trial, or hands its lane on after its last.
    #[inline(always)]
    fn step(&mut self) {
        let (steps, index) = self.arms.step_index(self.tau, &self.weights);
        for lane in 0..ARM_LANES {
            let Some(slot) = &mut self.slots[lane] else {
                // Keep an idle arm at the start, far from the polynomials' range.
                self.arms.reset(lane);
                continue;
            };
            let (step, s2) = (&steps[lane], index[lane]);
            slot.run.update(slot.s, slot.a, step, s2);
            slot.s = s2;
            if step.done() {
                slot.outcomes.push(step.outcome);
                slot.steps += u64::from(self.arms.steps(lane));
                self.arms.reset(lane);
                slot.s = slot.run.index_of(&Reading::of(&self.cfg.task.start));
                if slot.outcomes.len() == self.cfg.trials as usize {
                    self.finish(lane);
                    continue;
                }
            }
            slot.a = slot.run.choose(slot.s);
            self.tau[lane] = slot.run.torques(slot.a);
        }
    }

    /// Reports the run of `lane`, which has done its last trial, and refills the lane.
    #[cold]
    fn finish(&mut self, lane: usize) {
        if let Some(slot) = self.slots[lane].take() {
            self.busy -= 1;
            let report = LearnReport::tally(slot.outcomes, slot.steps, None);
            self.done.push((slot.job, Ok(report)));
        }
        self.fill(lane);
    }
}

/// The next job's index, if any are left.
fn take(jobs: &[Job], next: &AtomicUsize) -> Option<usize> {
    let i = next.fetch_add(1, Ordering::Relaxed);
    (i < jobs.len()).then_some(i)
}

/// Every job left in the queue, failed with `e`.
fn drain(jobs: &[Job], next: &AtomicUsize, e: &TrainError) -> Vec<Done> {
    std::iter::from_fn(|| take(jobs, next))
        .map(|i| (i, Err(e.clone())))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::genome::Genome;
    use crate::learn;
    use twolink_env_core::{ActionSet, Observed};

    /// The jobs' reports by lockstep on one thread, in job order.
    fn by_lockstep(jobs: &[Job], cfg: &LearnConfig) -> Vec<Result<LearnReport, TrainError>> {
        let mut done = learn_queue(jobs, cfg, &AtomicUsize::new(0));
        done.sort_by_key(|(i, _)| *i);
        assert_eq!(done.len(), jobs.len());
        done.into_iter().map(|(_, r)| r).collect()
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
            let p = Genome::new(*g).unwrap().phenotype();
            let learner = Learner {
                body: p.body,
                observed: p.observed,
                actions: p.actions,
            };
            (learner, 1000 + i as u64)
        })
        .collect();
        let got = by_lockstep(&jobs, &cfg);
        for ((learner, seed), report) in jobs.iter().zip(got) {
            let alone = learn(learner, &cfg, *seed, false).unwrap();
            assert!(alone.steps > 0);
            assert_eq!(report.unwrap(), alone, "{learner:?}");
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
