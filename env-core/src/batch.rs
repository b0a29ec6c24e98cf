//! A [`Batch`] of [`Env`]s stepped in one call, writing into caller-owned buffers with
//! Gymnasium 1.x next-step autoreset; the native vector env is a thin wrapper over it.

mod bodies;
mod kernel;
mod parallel;

use std::fmt;

use thiserror::Error;

use crate::actions::clip_torque;
use crate::error::{EnvError, Result};
use crate::params::ArmParams;
use crate::rng::SplitMix64;
use crate::state::ArmState;

use crate::env::{Env, write_float_obs, write_int_obs};
use crate::modes::{ActionMode, EnvConfig, ObsMode};

use bodies::Bodies;
use kernel::{Chunk, Hot, ObsChunk, Rules, step_chunk};
use parallel::Workers;

/// Actions for every sub-env of a [`Batch`], in sub-env order.
#[derive(Debug, Clone, Copy)]
pub enum Actions<'a> {
    /// One discrete action per sub-env.
    Discrete(&'a [i64]),
    /// Two torques per sub-env (N·m), `f64`.
    Continuous(&'a [f64]),
    /// Two torques per sub-env (N·m), `f32`.
    Continuous32(&'a [f32]),
}

impl Actions<'_> {
    fn len(&self) -> usize {
        match self {
            Actions::Discrete(a) => a.len(),
            Actions::Continuous(a) => a.len() / 2,
            Actions::Continuous32(a) => a.len() / 2,
        }
    }
}

/// The observation buffer of a batch: integers or floats, `obs_width` values per sub-env.
#[derive(Debug)]
pub enum ObsBuf<'a> {
    /// `Discrete` and `Index` modes.
    Int(&'a mut [i64]),
    /// `Continuous` mode.
    Float(&'a mut [f32]),
}

/// Caller-owned output buffers of [`Batch::step`], one entry per sub-env (`obs_width`
/// entries for `obs`).
#[derive(Debug)]
pub struct Outputs<'a> {
    /// Observations.
    pub obs: ObsBuf<'a>,
    /// Rewards.
    pub reward: &'a mut [f64],
    /// Ended by success or failure.
    pub terminated: &'a mut [bool],
    /// Ended by the time limit.
    pub truncated: &'a mut [bool],
}

/// An error of one sub-env of a batch. Nothing was stepped when it is returned.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("sub-env {index}: {source}")]
pub struct BatchError {
    /// Index of the sub-env.
    pub index: usize,
    /// What was wrong.
    #[source]
    pub source: EnvError,
}

/// Batches smaller than this run on the calling thread: below it, sharing a step with a
/// second thread costs more than it saves.
pub const PARALLEL_MIN: usize = 2048;

/// Many [`Env`]s stepped together with Gymnasium 1.x next-step autoreset: a sub-env whose
/// trial ended is reset by the following `step` call, which ignores its action and reports
/// the new start with reward 0, not terminated, not truncated.
///
/// Every sub-env has its own body, seed and noise generator, so results are the same on any
/// number of threads. A step moves each sub-env exactly as [`Env::step`] would.
pub struct Batch {
    /// Each sub-env's configuration; its state, step count and noise generator are not kept
    /// up to date (see [`Batch::env`]).
    envs: Vec<Env>,
    /// What a step touches of each sub-env: the truth for state, step count and noise.
    hot: Vec<Hot>,
    /// The distinct bodies of the sub-envs, which their [`Hot`] records name.
    bodies: Bodies,
    rules: Rules,
    obs_mode: ObsMode,
    action_mode: ActionMode,
    threads: usize,
    /// `threads − 1` workers: the calling thread does its share too.
    workers: Option<Workers>,
}

impl fmt::Debug for Batch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Batch")
            .field("num_envs", &self.hot.len())
            .field("obs_mode", &self.obs_mode)
            .field("action_mode", &self.action_mode)
            .field("threads", &self.threads())
            .finish()
    }
}

fn invalid(name: &'static str, value: f64, expected: &'static str) -> EnvError {
    EnvError::InvalidParameter {
        name,
        value,
        expected,
    }
}

/// Sub-env `index`'s record, its body entered in `bodies`.
fn hot_of(index: usize, env: &Env, bodies: &mut Bodies) -> Result<Hot, BatchError> {
    let (state, steps, rng) = env.snapshot();
    let body = bodies
        .acquire(env.arm().params(), env.arm().dynamics())
        .ok_or(BatchError {
            index,
            source: invalid("num_envs", index as f64, "at most 2^32 distinct bodies"),
        })?;
    Ok(Hot {
        state,
        rng,
        steps,
        body,
        pending: false,
    })
}

impl Batch {
    /// `configs.len()` sub-envs (at least one) that differ in their bodies only: the same
    /// observation and action modes, observed variables, task (time step, time limit, start),
    /// integrator, frame skip and start noise; each has its own noise generator (see
    /// [`Batch::reset`]). `threads` is the number of threads for batches of at least
    /// [`PARALLEL_MIN`] (1: always serial).
    pub fn new(configs: &[EnvConfig], threads: usize) -> Result<Self, BatchError> {
        let first = configs.first().ok_or(BatchError {
            index: 0,
            source: invalid("num_envs", 0.0, "an integer >= 1"),
        })?;
        if threads == 0 {
            return Err(BatchError {
                index: 0,
                source: invalid("threads", 0.0, "an integer >= 1"),
            });
        }
        let mut envs = Vec::with_capacity(configs.len());
        for (index, c) in configs.iter().enumerate() {
            let same = c.obs_mode == first.obs_mode
                && c.observed == first.observed
                && c.action_mode == first.action_mode
                && c.integrator == first.integrator
                && c.task == first.task
                && c.frame_skip == first.frame_skip
                && c.start_noise == first.start_noise;
            if !same {
                return Err(BatchError {
                    index,
                    source: EnvError::UnknownName {
                        what: "sub-env configuration",
                        given: format!(
                            "obs_mode {}, actions {}, integrator {}, dt {}, max_steps {}, \
                             start {:?}, frame_skip {}, start_noise {}",
                            c.obs_mode,
                            c.action_mode,
                            c.integrator,
                            c.task.dt,
                            c.task.max_steps,
                            c.task.start.to_array(),
                            c.frame_skip,
                            c.start_noise
                        ),
                        expected: "the observation and action modes, observed variables, \
                                   task, integrator, frame_skip and start_noise of sub-env 0",
                    },
                });
            }
            envs.push(Env::new(*c).map_err(|source| BatchError { index, source })?);
        }
        let workers = if threads > 1 {
            Some(Workers::new(threads).map_err(|_| BatchError {
                index: 0,
                source: invalid("threads", threads as f64, "a thread count the OS grants"),
            })?)
        } else {
            None
        };
        let e0 = &envs[0];
        let rules = Rules {
            integrator: first.integrator,
            dt: first.task.dt,
            max_steps: first.task.max_steps,
            frame_skip: e0.frame_skip(),
            start: first.task.start,
            start_noise: e0.start_noise(),
            layout: e0.cfg.layout,
            width: first.obs_width(),
            observed: e0.observed(),
            pairs: match first.action_mode {
                ActionMode::Discrete(set) => set.pairs(),
                ActionMode::Continuous => &[],
            },
        };
        let mut bodies = Bodies::default();
        let hot = (envs.iter().enumerate())
            .map(|(i, e)| hot_of(i, e, &mut bodies))
            .collect::<Result<_, _>>()?;
        Ok(Self {
            hot,
            bodies,
            rules,
            obs_mode: first.obs_mode,
            action_mode: first.action_mode,
            envs,
            threads,
            workers,
        })
    }

    /// Number of sub-envs.
    pub fn len(&self) -> usize {
        self.hot.len()
    }

    /// Always false: a batch has at least one sub-env.
    pub fn is_empty(&self) -> bool {
        self.hot.is_empty()
    }

    /// Threads used for large batches, the calling thread included.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Values per observation.
    pub const fn obs_width(&self) -> usize {
        self.rules.width
    }

    /// The state of every sub-env, in order.
    pub fn states(&self) -> impl ExactSizeIterator<Item = &ArmState> + '_ {
        self.hot.iter().map(|h| &h.state)
    }

    /// Simulated time of every sub-env since its trial began (s).
    pub fn times(&self) -> impl ExactSizeIterator<Item = f64> + '_ {
        let dt = self.rules.dt;
        self.hot.iter().map(move |h| f64::from(h.steps) * dt)
    }

    /// The configuration of every sub-env (its body as it is now).
    pub fn configs(&self) -> impl ExactSizeIterator<Item = EnvConfig> + '_ {
        self.envs.iter().map(Env::config)
    }

    /// Sub-env `index` as an [`Env`] in its current state (a copy), or `None` past the end.
    pub fn env(&self, index: usize) -> Option<Env> {
        let (env, h) = (self.envs.get(index)?, self.hot.get(index)?);
        let mut e = env.clone();
        // The state came from a checked start and the physics: finite, so this cannot fail.
        e.restore(h.state, h.steps, h.rng).ok()?;
        Some(e)
    }

    fn index_err(index: usize) -> BatchError {
        BatchError {
            index,
            source: invalid("index", index as f64, "a sub-env index below num_envs"),
        }
    }

    /// Replaces the body of sub-env `index`, keeping its state.
    pub fn set_params(&mut self, index: usize, params: ArmParams) -> Result<(), BatchError> {
        let (env, h) = match (self.envs.get_mut(index), self.hot.get_mut(index)) {
            (Some(e), Some(h)) => (e, h),
            _ => return Err(Self::index_err(index)),
        };
        let old = *env.arm().params();
        env.set_params(params)
            .map_err(|source| BatchError { index, source })?;
        // Entered before the old one is released, so that re-setting a body keeps its entry.
        let Some(body) = self
            .bodies
            .acquire(env.arm().params(), env.arm().dynamics())
        else {
            // Nothing changes: the old body was valid.
            let _ = env.set_params(old);
            return Err(BatchError {
                index,
                source: invalid("params", index as f64, "at most 2^32 distinct bodies"),
            });
        };
        self.bodies.release(h.body);
        h.body = body;
        Ok(())
    }

    fn check_obs(&self, obs: &ObsBuf<'_>) -> Result<(), BatchError> {
        let want = self.len() * self.rules.width;
        let ok = match obs {
            ObsBuf::Int(o) => self.obs_mode.is_integer() && o.len() == want,
            ObsBuf::Float(o) => !self.obs_mode.is_integer() && o.len() == want,
        };
        if ok {
            Ok(())
        } else {
            Err(BatchError {
                index: 0,
                source: invalid(
                    "obs buffer",
                    want as f64,
                    "num_envs * obs_width values of the observation mode's type",
                ),
            })
        }
    }

    /// Reseeds every sub-env (`seeds.len()` = `len()`, as [`Env::seed`]) and resets them
    /// all (as [`Env::reset`]), writing the start observations.
    pub fn reset(&mut self, seeds: Option<&[u64]>, obs: ObsBuf<'_>) -> Result<(), BatchError> {
        self.check_obs(&obs)?;
        if let Some(seeds) = seeds {
            if seeds.len() != self.len() {
                return Err(BatchError {
                    index: 0,
                    source: invalid("seeds", seeds.len() as f64, "one seed per sub-env"),
                });
            }
            for (h, &s) in self.hot.iter_mut().zip(seeds) {
                h.rng = SplitMix64::new(s);
            }
        }
        for h in &mut self.hot {
            h.reset(&self.rules);
        }
        self.observe(obs)
    }

    /// Writes every sub-env's current observation without stepping (e.g. after
    /// [`Batch::reset_to`]).
    pub fn observe(&self, obs: ObsBuf<'_>) -> Result<(), BatchError> {
        self.check_obs(&obs)?;
        let (w, layout, observed) = (self.rules.width, self.rules.layout, self.rules.observed);
        match obs {
            ObsBuf::Int(o) => {
                for (h, o) in self.hot.iter().zip(o.chunks_exact_mut(w)) {
                    write_int_obs(layout, observed, &h.state, o);
                }
            }
            ObsBuf::Float(o) => {
                for (h, o) in self.hot.iter().zip(o.chunks_exact_mut(w)) {
                    write_float_obs(layout, &h.state, o);
                }
            }
        }
        Ok(())
    }

    /// Starts sub-env `index` from `state` (see [`Env::reset_to`]); its pending autoreset,
    /// if any, is cancelled. The caller reads the new observation from the next step.
    pub fn reset_to(&mut self, index: usize, state: ArmState) -> Result<(), BatchError> {
        let (env, h) = match (self.envs.get_mut(index), self.hot.get_mut(index)) {
            (Some(e), Some(h)) => (e, h),
            _ => return Err(Self::index_err(index)),
        };
        env.reset_to(state)
            .map_err(|source| BatchError { index, source })?;
        h.state = *env.arm().state();
        h.steps = 0;
        h.pending = false;
        Ok(())
    }

    /// Checks every action before anything moves: the right count, in range, finite.
    fn check_actions(&self, actions: &Actions<'_>) -> Result<(), BatchError> {
        let bad_len = |given: usize| BatchError {
            index: 0,
            source: invalid(
                "actions",
                given as f64,
                "one action per sub-env (two torques each when continuous)",
            ),
        };
        match (actions, self.action_mode) {
            (Actions::Discrete(a), ActionMode::Discrete(set)) => {
                if a.len() != self.len() {
                    return Err(bad_len(a.len()));
                }
                let n = set.len() as u64;
                // A branch-free scan first (it vectorises); the search only on failure.
                if a.iter().fold(false, |bad, &x| bad | (x as u64 >= n)) {
                    let index = a.iter().position(|&x| x as u64 >= n).unwrap_or(0);
                    let source = set.torque(a[index]).unwrap_err();
                    return Err(BatchError { index, source });
                }
            }
            (Actions::Continuous(a), ActionMode::Continuous) => {
                if a.len() != 2 * self.len() {
                    return Err(bad_len(a.len()));
                }
                if !a.iter().fold(true, |ok, x| ok & x.is_finite()) {
                    let index = a.iter().position(|x| !x.is_finite()).unwrap_or(0) / 2;
                    let source = clip_torque([a[2 * index], a[2 * index + 1]]).unwrap_err();
                    return Err(BatchError { index, source });
                }
            }
            (Actions::Continuous32(a), ActionMode::Continuous) => {
                if a.len() != 2 * self.len() {
                    return Err(bad_len(a.len()));
                }
                if !a.iter().fold(true, |ok, x| ok & x.is_finite()) {
                    let index = a.iter().position(|x| !x.is_finite()).unwrap_or(0) / 2;
                    let pair = [f64::from(a[2 * index]), f64::from(a[2 * index + 1])];
                    let source = clip_torque(pair).unwrap_err();
                    return Err(BatchError { index, source });
                }
            }
            _ => {
                return Err(BatchError {
                    index: 0,
                    source: EnvError::UnknownName {
                        what: "action kind",
                        given: match actions {
                            Actions::Discrete(_) => "discrete actions".to_owned(),
                            _ => "continuous torques".to_owned(),
                        },
                        expected: "actions of the batch's action mode",
                    },
                });
            }
        }
        Ok(())
    }

    /// Steps every sub-env once (autoresetting those whose trial ended at the previous call)
    /// and writes observations, rewards and end flags. Bad input is reported before any
    /// sub-env moves.
    pub fn step(&mut self, actions: Actions<'_>, out: Outputs<'_>) -> Result<(), BatchError> {
        let n = self.len();
        debug_assert_eq!(actions.len(), n);
        self.check_actions(&actions)?;
        self.check_obs(&out.obs)?;
        if out.reward.len() != n || out.terminated.len() != n || out.truncated.len() != n {
            return Err(BatchError {
                index: 0,
                source: invalid("output buffers", n as f64, "num_envs entries each"),
            });
        }
        let Outputs {
            obs,
            reward,
            terminated,
            truncated,
        } = out;
        let all = Chunk {
            hot: &mut self.hot,
            bodies: self.bodies.dynamics(),
            reward,
            terminated,
            truncated,
            obs: match obs {
                ObsBuf::Int(o) => ObsChunk::Int(o),
                ObsBuf::Float(o) => ObsChunk::Float(o),
            },
            offset: 0,
        };
        match &mut self.workers {
            Some(workers) if n >= PARALLEL_MIN => {
                workers.step(all, self.rules.width, &self.rules, &actions);
            }
            _ => step_chunk(all, &self.rules, &actions),
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Step;
    use crate::actions::ActionSet;
    use crate::observation::Observed;
    use crate::task::Outcome;

    fn passive() -> EnvConfig {
        EnvConfig {
            params: ArmParams::default()
                .with_dampers(0.7, 0.8)
                .with_springs(0.4, 0.5),
            action_mode: ActionMode::Discrete(ActionSet::None),
            obs_mode: ObsMode::Index,
            ..EnvConfig::default()
        }
    }

    #[test]
    fn frame_skip_sums_rewards_and_stops_at_the_end() {
        let mut one = Env::new(passive()).unwrap();
        let mut skip = Env::new(EnvConfig {
            frame_skip: 7,
            ..passive()
        })
        .unwrap();
        one.reset();
        skip.reset();
        let mut n = 0;
        let last = loop {
            let s = skip.step([0.0, 0.0]);
            n += 1;
            if s.done() {
                break s;
            }
        };
        // The evolved body succeeds at step 2 800 (SPEC §7); 2 800 = 7·400.
        assert_eq!(n, 400);
        assert_eq!(skip.arm().steps(), 2800);
        assert_eq!(last.outcome, Outcome::Success);
        assert_eq!(last.reward, 100.0);
        loop {
            if one.step([0.0, 0.0]).done() {
                break;
            }
        }
        assert_eq!(one.arm().state(), skip.arm().state());
    }

    #[test]
    fn start_noise_is_seeded_and_bounded() {
        let cfg = EnvConfig {
            start_noise: 0.05,
            ..EnvConfig::default()
        };
        let (mut a, mut b) = (Env::new(cfg).unwrap(), Env::new(cfg).unwrap());
        a.seed(7);
        b.seed(7);
        for _ in 0..10 {
            let (sa, sb) = (*a.reset(), *b.reset());
            assert_eq!(sa, sb);
            for (x, x0) in sa.to_array().iter().zip(ArmState::PAPER_START.to_array()) {
                assert!((x - x0).abs() <= 0.05);
            }
        }
        b.seed(8);
        assert_ne!(a.reset(), b.reset());
    }

    #[test]
    fn a_snapshot_continues_exactly() {
        let cfg = EnvConfig {
            start_noise: 0.01,
            ..EnvConfig::default()
        };
        let mut a = Env::new(cfg).unwrap();
        a.seed(3);
        a.reset();
        for _ in 0..100 {
            a.step([0.3, -0.3]);
        }
        let (s, n, rng) = a.snapshot();
        let mut b = Env::new(cfg).unwrap();
        b.restore(s, n, rng).unwrap();
        for _ in 0..50 {
            assert_eq!(a.step([0.0, 0.3]), b.step([0.0, 0.3]));
        }
        assert_eq!(a.reset(), b.reset());
        assert_eq!(a.arm().steps(), 0);
    }

    #[test]
    fn observations_stay_within_their_bounds() {
        // Full torque in the worst directions from many starts: every observation, the
        // terminal ones included, lies within the bounds.
        for (k, c) in [(0.0, 0.0), (0.9, 0.9), (0.4, 0.0)] {
            let cfg = EnvConfig {
                params: ArmParams::default().with_springs(k, k).with_dampers(c, c),
                obs_mode: ObsMode::Continuous,
                action_mode: ActionMode::Continuous,
                start_noise: 0.15,
                ..EnvConfig::default()
            };
            let bounds = cfg.obs_bounds().unwrap();
            let mut e = Env::new(cfg).unwrap();
            e.seed(1);
            for trial in 0..200 {
                e.reset();
                let tau = [[0.5, 0.5], [-0.5, 0.5], [0.5, -0.5], [-0.5, -0.5]][trial % 4];
                loop {
                    let st = e.step(tau);
                    for (x, &(lo, hi)) in e.arm().state().to_array().iter().zip(&bounds) {
                        assert!(lo <= *x && *x <= hi, "{x} outside [{lo}, {hi}]");
                    }
                    if st.done() {
                        break;
                    }
                }
            }
            assert!(bounds[2].0 > -5.0 && bounds[2].1 < 5.0, "{bounds:?}");
        }
    }

    #[test]
    fn reset_to_rejects_a_start_outside_the_box() {
        let mut e = Env::new(EnvConfig::default()).unwrap();
        assert!(
            e.reset_to(ArmState::from_array([0.0, 0.7, 0.0, 0.0]))
                .is_err()
        );
        assert!(
            e.reset_to(ArmState::from_array([0.0, f64::NAN, 0.0, 0.0]))
                .is_err()
        );
        assert!(
            e.reset_to(ArmState::from_array([0.0, 0.1, -0.9, 0.0]))
                .is_ok()
        );
    }

    #[test]
    fn observations_follow_the_mode() {
        let s = ArmState::from_array([0.0, 0.2, -0.5, 0.69]);
        let mut obs = [0i64; 4];
        for (obs_mode, observed, want) in [
            (ObsMode::Discrete, Observed::ALL, vec![5, 6, 3, 8]),
            (ObsMode::Index, Observed::ALL, vec![5638]),
            (ObsMode::Discrete, Observed::NONE, vec![0]),
            (
                ObsMode::Discrete,
                Observed {
                    angles: false,
                    rates: true,
                },
                vec![3, 8],
            ),
        ] {
            let mut e = Env::new(EnvConfig {
                obs_mode,
                observed,
                ..EnvConfig::default()
            })
            .unwrap();
            e.reset_to(s).unwrap();
            let w = e.config().obs_width();
            e.write_int_obs(&mut obs[..w]);
            assert_eq!(&obs[..w], &want[..]);
        }
        let mut e = Env::new(EnvConfig {
            obs_mode: ObsMode::Continuous,
            ..EnvConfig::default()
        })
        .unwrap();
        e.reset_to(s).unwrap();
        let mut f = [0f32; 4];
        e.write_float_obs(&mut f);
        assert_eq!(f, [0.0, 0.2, -0.5, 0.69]);
    }

    /// Integer observations and the per-sub-env outputs of a batch's steps.
    struct IntOut {
        obs: Vec<i64>,
        r: Vec<f64>,
        te: Vec<bool>,
        tr: Vec<bool>,
    }

    impl IntOut {
        /// Buffers for the sub-envs of `b`, filled by a reset of it.
        fn reset(b: &mut Batch, seeds: Option<&[u64]>) -> Self {
            let n = b.len();
            let mut out = Self {
                obs: vec![0; n * b.obs_width()],
                r: vec![0.0; n],
                te: vec![false; n],
                tr: vec![false; n],
            };
            b.reset(seeds, ObsBuf::Int(&mut out.obs)).unwrap();
            out
        }

        /// One step of `b` under discrete actions.
        fn step(&mut self, b: &mut Batch, acts: &[i64]) {
            b.step(
                Actions::Discrete(acts),
                Outputs {
                    obs: ObsBuf::Int(&mut self.obs),
                    reward: &mut self.r,
                    terminated: &mut self.te,
                    truncated: &mut self.tr,
                },
            )
            .unwrap();
        }

        /// What sub-env `i` reported: reward, terminated, truncated.
        fn of(&self, i: usize) -> (f64, bool, bool) {
            (self.r[i], self.te[i], self.tr[i])
        }
    }

    fn run_batch(n: usize, threads: usize, steps: usize) -> (Vec<i64>, Vec<f64>, Vec<bool>) {
        let cfgs: Vec<EnvConfig> = (0..n)
            .map(|i| EnvConfig {
                params: ArmParams::default()
                    .with_springs(0.1 * (i % 10) as f64, 0.5)
                    .with_dampers(0.8, 0.1 * (i % 7) as f64),
                start_noise: 0.02,
                ..EnvConfig::default()
            })
            .collect();
        let mut b = Batch::new(&cfgs, threads).unwrap();
        let seeds: Vec<u64> = (0..n as u64).collect();
        let mut out = IntOut::reset(&mut b, Some(&seeds));
        let mut sum_r = vec![0.0; n];
        let mut ends = vec![false; n];
        for t in 0..steps {
            let acts: Vec<i64> = (0..n).map(|i| ((i + t / 50) % 9) as i64).collect();
            out.step(&mut b, &acts);
            for i in 0..n {
                sum_r[i] += out.r[i];
                ends[i] |= out.te[i];
            }
        }
        (out.obs, sum_r, ends)
    }

    #[test]
    fn batch_is_the_same_on_any_thread_count() {
        let n = PARALLEL_MIN + 37;
        let a = run_batch(n, 1, 600);
        let b = run_batch(n, 2, 600);
        assert_eq!(a, b);
        assert!(a.2.iter().any(|&e| e), "some sub-env should end");
    }

    /// The single env's side of one batch step of its sub-env, with next-step autoreset:
    /// a reset if its last trial ended (the batch then reports reward 0, neither
    /// terminated nor truncated), else a step under `tau`. Returns what the batch must
    /// report, and the step if there was one.
    fn single_side(
        e: &mut Env,
        pending: &mut bool,
        tau: impl FnOnce(&Env) -> [f64; 2],
    ) -> ((f64, bool, bool), Option<Step>) {
        if std::mem::take(pending) {
            e.reset();
            return ((0.0, false, false), None);
        }
        let s = e.step(tau(e));
        *pending = s.done();
        ((s.reward, s.outcome.is_terminal(), s.truncated), Some(s))
    }

    /// Steps a batch and the same sub-envs as single [`Env`]s side by side for `steps`
    /// steps of varied actions, checking that every output and state agree exactly.
    fn agree_with_single_envs(cfgs: &[EnvConfig], threads: usize, steps: usize) -> usize {
        let n = cfgs.len();
        let mut b = Batch::new(cfgs, threads).unwrap();
        let mut singles: Vec<Env> = cfgs.iter().map(|c| Env::new(*c).unwrap()).collect();
        let seeds: Vec<u64> = (0..n as u64).map(|i| 100 + i).collect();
        let w = b.obs_width();
        let int = cfgs[0].obs_mode.is_integer();
        let (mut oi, mut of) = (vec![0i64; n * w], vec![0f32; n * w]);
        if int {
            b.reset(Some(&seeds), ObsBuf::Int(&mut oi)).unwrap();
        } else {
            b.reset(Some(&seeds), ObsBuf::Float(&mut of)).unwrap();
        }
        for (e, &s) in singles.iter_mut().zip(&seeds) {
            e.seed(s);
            e.reset();
        }
        let (mut r, mut te, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
        let mut need_reset = vec![false; n];
        let mut ends = 0;
        let (mut want_i, mut want_f) = (vec![0i64; w], vec![0f32; w]);
        for t in 0..steps {
            let disc: Vec<i64> = (0..n)
                .map(|i| {
                    let k = b.rules.pairs.len().max(1);
                    ((i * 7 + t / 13) % k) as i64
                })
                .collect();
            let cont: Vec<f64> = (0..2 * n)
                .map(|j| 0.7 * (((j * 5 + t / 17) % 9) as f64 / 4.0 - 1.0))
                .collect();
            let actions = match cfgs[0].action_mode {
                ActionMode::Discrete(_) => Actions::Discrete(&disc),
                ActionMode::Continuous => Actions::Continuous(&cont),
            };
            let obs = if int {
                ObsBuf::Int(&mut oi)
            } else {
                ObsBuf::Float(&mut of)
            };
            b.step(
                actions,
                Outputs {
                    obs,
                    reward: &mut r,
                    terminated: &mut te,
                    truncated: &mut tr,
                },
            )
            .unwrap();
            for i in 0..n {
                let (want, step) = single_side(&mut singles[i], &mut need_reset[i], |e| match cfgs
                    [0]
                .action_mode
                {
                    ActionMode::Discrete(_) => e.discrete_torque(disc[i]).unwrap(),
                    ActionMode::Continuous => {
                        e.continuous_torque([cont[2 * i], cont[2 * i + 1]]).unwrap()
                    }
                });
                ends += usize::from(step.is_some_and(|s| s.done()));
                assert_eq!((r[i], te[i], tr[i]), want, "sub-env {i}, step {t}");
                let e = b.env(i).unwrap();
                assert_eq!(e.arm().state(), singles[i].arm().state());
                assert_eq!(e.arm().steps(), singles[i].arm().steps());
                if int {
                    singles[i].write_int_obs(&mut want_i);
                    assert_eq!(&oi[i * w..(i + 1) * w], &want_i[..]);
                } else {
                    singles[i].write_float_obs(&mut want_f);
                    assert_eq!(&of[i * w..(i + 1) * w], &want_f[..]);
                }
            }
        }
        ends
    }

    #[test]
    fn batch_matches_single_envs_in_every_mode() {
        use crate::integrator::Integrator;
        let observed = Observed::EVERY;
        let mut cases = Vec::new();
        for obs_mode in [ObsMode::Discrete, ObsMode::Index, ObsMode::Continuous] {
            for o in observed {
                cases.push((obs_mode, o, ActionMode::default(), Integrator::default(), 1));
            }
        }
        cases.push((
            ObsMode::Continuous,
            Observed::ALL,
            ActionMode::Continuous,
            Integrator::Rk4,
            1,
        ));
        cases.push((
            ObsMode::Index,
            Observed::ALL,
            ActionMode::Discrete(ActionSet::Table5),
            Integrator::default(),
            7,
        ));
        cases.push((
            ObsMode::Discrete,
            Observed::ALL,
            ActionMode::Discrete(ActionSet::None),
            Integrator::Rk4,
            3,
        ));
        for (obs_mode, observed, action_mode, integrator, frame_skip) in cases {
            let cfgs: Vec<EnvConfig> = (0..5)
                .map(|i| EnvConfig {
                    params: ArmParams::default()
                        .with_springs(0.2 * i as f64, 0.5)
                        .with_dampers(0.7, 0.15 * i as f64),
                    task: crate::task::TaskParams {
                        // Short trials: truncations happen too.
                        max_steps: 400,
                        ..Default::default()
                    },
                    integrator,
                    observed,
                    obs_mode,
                    action_mode,
                    frame_skip,
                    start_noise: 0.05,
                })
                .collect();
            let ends = agree_with_single_envs(&cfgs, 1, 1500);
            assert!(
                ends >= 5,
                "{obs_mode}/{action_mode}: only {ends} trials ended"
            );
        }
    }

    /// `n` sub-envs of short trials; body `body(i)` for sub-env `i`.
    fn bodies_cfgs(n: usize, body: impl Fn(usize) -> ArmParams) -> Vec<EnvConfig> {
        (0..n)
            .map(|i| EnvConfig {
                params: body(i),
                task: crate::task::TaskParams {
                    max_steps: 400,
                    ..Default::default()
                },
                start_noise: 0.05,
                ..EnvConfig::default()
            })
            .collect()
    }

    #[test]
    fn batch_matches_single_envs_with_many_distinct_bodies_or_one() {
        use crate::integrator::Integrator;
        // Up to 80 distinct bodies, repeated in a large batch; or one body for all.
        let distinct = |i: usize| {
            let x = (i % 80) as f64;
            ArmParams::default()
                .with_springs(0.013 * x, 0.9 - 0.011 * x)
                .with_dampers(0.2 + 0.007 * x, 0.017 * x)
        };
        let same = |_| ArmParams::default().with_springs(0.4, 0.5);
        for (n, threads) in [(61, 1), (PARALLEL_MIN + 7, 2)] {
            for (many, integrator) in [
                (true, Integrator::default()),
                (true, Integrator::Rk4),
                (false, Integrator::default()),
                (false, Integrator::Rk4),
            ] {
                let cfgs: Vec<EnvConfig> =
                    bodies_cfgs(n, |i| if many { distinct(i) } else { same(i) })
                        .into_iter()
                        .map(|c| EnvConfig { integrator, ..c })
                        .collect();
                let b = Batch::new(&cfgs, threads).unwrap();
                assert_eq!(b.bodies.entries(), if many { n.min(80) } else { 1 });
                let steps = if n > 100 { 450 } else { 1200 };
                let ends = agree_with_single_envs(&cfgs, threads, steps);
                assert!(ends >= n, "{n} sub-envs: only {ends} trials ended");
            }
        }
    }

    #[test]
    fn bodies_changed_between_steps_match_single_envs() {
        let n = 9;
        let cfgs = bodies_cfgs(n, |i| {
            ArmParams::default().with_springs(0.1 * (i % 3) as f64, 0.5)
        });
        let mut b = Batch::new(&cfgs, 1).unwrap();
        let mut singles: Vec<Env> = cfgs.iter().map(|c| Env::new(*c).unwrap()).collect();
        let seeds: Vec<u64> = (0..n as u64).collect();
        let mut out = IntOut::reset(&mut b, Some(&seeds));
        for (e, &s) in singles.iter_mut().zip(&seeds) {
            e.seed(s);
            e.reset();
        }
        let mut need_reset = vec![false; n];
        for t in 0..3000 {
            if t % 250 == 100 {
                // A new body for some, another sub-env's body for others, the same for one.
                for i in 0..n {
                    let p = match (i + t / 250) % 4 {
                        0 => ArmParams::default().with_dampers(0.01 * t as f64 / 250.0, 0.3),
                        1 => *singles[(i + 1) % n].arm().params(),
                        2 => *singles[i].arm().params(),
                        _ => continue,
                    };
                    b.set_params(i, p).unwrap();
                    singles[i].set_params(p).unwrap();
                }
                assert!(b.bodies.entries() <= n + 1, "{}", b.bodies.entries());
            }
            let acts: Vec<i64> = (0..n).map(|i| ((i + t / 40) % 9) as i64).collect();
            out.step(&mut b, &acts);
            for i in 0..n {
                let (want, _) = single_side(&mut singles[i], &mut need_reset[i], |e| {
                    e.discrete_torque(acts[i]).unwrap()
                });
                assert_eq!(out.of(i), want, "sub-env {i}, step {t}");
                assert_eq!(b.states().nth(i).unwrap(), singles[i].arm().state());
                assert_eq!(b.configs().nth(i).unwrap(), singles[i].config());
            }
        }
    }

    #[test]
    fn batch_matches_single_envs_with_next_step_autoreset() {
        let cfg = EnvConfig {
            start_noise: 0.03,
            ..passive()
        };
        let n = 3;
        let mut b = Batch::new(&[cfg; 3], 1).unwrap();
        let mut singles: Vec<Env> = (0..n).map(|_| Env::new(cfg).unwrap()).collect();
        let seeds = [11u64, 12, 13];
        let mut out = IntOut::reset(&mut b, Some(&seeds));
        for (e, &s) in singles.iter_mut().zip(&seeds) {
            e.seed(s);
            e.reset();
        }
        let mut need_reset = vec![false; n];
        let mut resets = 0;
        for _ in 0..7000 {
            out.step(&mut b, &[0, 0, 0]);
            for i in 0..n {
                let (want, step) = single_side(&mut singles[i], &mut need_reset[i], |_| [0.0; 2]);
                resets += usize::from(step.is_none());
                assert_eq!(out.of(i), want);
                assert_eq!(b.states().nth(i).unwrap(), singles[i].arm().state());
            }
        }
        assert!(resets >= 3);
    }

    #[test]
    fn sub_envs_must_share_their_step_settings() {
        let a = EnvConfig::default();
        for b in [
            EnvConfig { frame_skip: 2, ..a },
            EnvConfig {
                integrator: crate::integrator::Integrator::Rk4,
                ..a
            },
            EnvConfig {
                obs_mode: ObsMode::Index,
                ..a
            },
        ] {
            let err = Batch::new(&[a, a, b], 1).unwrap_err();
            assert_eq!(err.index, 2);
            assert!(err.to_string().contains("of sub-env 0"), "{err}");
        }
        let noisy = EnvConfig {
            start_noise: 0.1,
            ..a
        };
        assert_eq!(Batch::new(&[a, noisy], 1).unwrap_err().index, 1);
        // Bodies may differ.
        let b = EnvConfig {
            params: ArmParams::default().with_springs(0.3, 0.1),
            ..a
        };
        assert!(Batch::new(&[a, b], 1).is_ok());
    }

    #[test]
    fn bad_actions_are_reported_before_anything_moves() {
        let mut b = Batch::new(&[EnvConfig::default(); 2], 1).unwrap();
        let mut obs = vec![0i64; 8];
        b.reset(None, ObsBuf::Int(&mut obs)).unwrap();
        let (mut r, mut te, mut tr) = (vec![0.0; 2], vec![false; 2], vec![false; 2]);
        let err = b
            .step(
                Actions::Discrete(&[3, 9]),
                Outputs {
                    obs: ObsBuf::Int(&mut obs),
                    reward: &mut r,
                    terminated: &mut te,
                    truncated: &mut tr,
                },
            )
            .unwrap_err();
        assert_eq!(err.index, 1);
        assert_eq!(b.env(0).unwrap().arm().steps(), 0);
        let err = b
            .step(
                Actions::Continuous(&[0.0, 0.0, 0.0, 0.0]),
                Outputs {
                    obs: ObsBuf::Int(&mut obs),
                    reward: &mut r,
                    terminated: &mut te,
                    truncated: &mut tr,
                },
            )
            .unwrap_err();
        assert!(err.to_string().contains("action"));
    }

    #[test]
    fn names_parse() {
        assert_eq!("index".parse::<ObsMode>().unwrap(), ObsMode::Index);
        assert!("bins".parse::<ObsMode>().is_err());
        assert_eq!(
            "continuous".parse::<ActionMode>().unwrap(),
            ActionMode::Continuous
        );
        assert_eq!(
            "table5".parse::<ActionMode>().unwrap(),
            ActionMode::Discrete(ActionSet::Table5)
        );
        let e = "table9".parse::<ActionMode>().unwrap_err().to_string();
        assert!(e.contains("table9") && e.contains("continuous"), "{e}");
    }
}
