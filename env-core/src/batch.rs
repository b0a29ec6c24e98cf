//! A [`Batch`] of [`Env`]s stepped in one call, writing into caller-owned buffers with
//! Gymnasium 1.x next-step autoreset; the native vector env is a thin wrapper over it.

use std::fmt;

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use thiserror::Error;

use crate::actions::{TORQUE_LIMIT, clip_torque};
use crate::error::{EnvError, Result};
use crate::params::ArmParams;
use crate::state::ArmState;
use crate::task::Outcome;

use crate::env::Env;
use crate::modes::{ActionMode, EnvConfig, ObsMode};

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

/// Batches smaller than this run on the calling thread: below it, waking a second thread
/// costs more than it saves.
pub const PARALLEL_MIN: usize = 2048;

/// Smallest piece of a parallel batch handed to one thread at a time.
const CHUNK_MIN: usize = 512;
/// Most pieces a parallel batch is cut into.
const MAX_CHUNKS: usize = 64;

/// Many [`Env`]s stepped together with Gymnasium 1.x next-step autoreset: a sub-env whose
/// trial ended is reset by the following `step` call, which ignores its action and reports
/// the new start with reward 0, not terminated, not truncated.
///
/// Every sub-env has its own body, seed and noise generator, so results are the same on any
/// number of threads.
pub struct Batch {
    envs: Vec<Env>,
    pending_reset: Vec<bool>,
    width: usize,
    obs_mode: ObsMode,
    action_mode: ActionMode,
    threads: usize,
    /// `threads − 1` workers: the calling thread does its share too.
    pool: Option<rayon::ThreadPool>,
    /// Counts parallel steps; a worker spinning after a step leaves when it changes.
    epoch: Arc<AtomicU64>,
}

impl fmt::Debug for Batch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Batch")
            .field("num_envs", &self.envs.len())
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

impl Batch {
    /// `configs.len()` sub-envs (at least one), all with the same observation and action
    /// modes and observed variables; bodies, tasks and noise may differ. `threads` is the
    /// number of worker threads for batches of at least [`PARALLEL_MIN`] (1: always serial).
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
                && c.action_mode == first.action_mode;
            if !same {
                return Err(BatchError {
                    index,
                    source: EnvError::UnknownName {
                        what: "sub-env configuration",
                        given: format!("{}/{}", c.obs_mode, c.action_mode),
                        expected: "the observation and action modes of sub-env 0",
                    },
                });
            }
            envs.push(Env::new(*c).map_err(|source| BatchError { index, source })?);
        }
        let pool = if threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads - 1)
                    .thread_name(|i| format!("twolink-batch-{i}"))
                    .build()
                    .map_err(|_| BatchError {
                        index: 0,
                        source: invalid("threads", threads as f64, "a thread count the OS grants"),
                    })?,
            )
        } else {
            None
        };
        Ok(Self {
            pending_reset: vec![false; envs.len()],
            width: first.obs_width(),
            obs_mode: first.obs_mode,
            action_mode: first.action_mode,
            envs,
            threads,
            pool,
            epoch: Arc::new(AtomicU64::new(0)),
        })
    }

    /// Number of sub-envs.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Always false: a batch has at least one sub-env.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Worker threads used for large batches.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Values per observation.
    pub const fn obs_width(&self) -> usize {
        self.width
    }

    /// The sub-envs.
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    /// Replaces the body of sub-env `index`, keeping its state.
    pub fn set_params(&mut self, index: usize, params: ArmParams) -> Result<(), BatchError> {
        let env = self.envs.get_mut(index).ok_or(BatchError {
            index,
            source: invalid("index", index as f64, "a sub-env index below num_envs"),
        })?;
        env.set_params(params)
            .map_err(|source| BatchError { index, source })
    }

    fn check_obs(&self, obs: &ObsBuf<'_>) -> Result<(), BatchError> {
        let want = self.len() * self.width;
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

    /// Reseeds every sub-env (`seeds.len()` = `len()`) and resets them all, writing the
    /// start observations.
    pub fn reset(&mut self, seeds: Option<&[u64]>, mut obs: ObsBuf<'_>) -> Result<(), BatchError> {
        self.check_obs(&obs)?;
        if let Some(seeds) = seeds {
            if seeds.len() != self.len() {
                return Err(BatchError {
                    index: 0,
                    source: invalid("seeds", seeds.len() as f64, "one seed per sub-env"),
                });
            }
            for (e, &s) in self.envs.iter_mut().zip(seeds) {
                e.seed(s);
            }
        }
        let w = self.width;
        for (i, e) in self.envs.iter_mut().enumerate() {
            e.reset();
            match &mut obs {
                ObsBuf::Int(o) => e.write_int_obs(&mut o[i * w..(i + 1) * w]),
                ObsBuf::Float(o) => e.write_float_obs(&mut o[i * w..(i + 1) * w]),
            }
        }
        self.pending_reset.fill(false);
        Ok(())
    }

    /// Writes every sub-env's current observation without stepping (e.g. after
    /// [`Batch::reset_to`]).
    pub fn observe(&self, mut obs: ObsBuf<'_>) -> Result<(), BatchError> {
        self.check_obs(&obs)?;
        let w = self.width;
        for (i, e) in self.envs.iter().enumerate() {
            match &mut obs {
                ObsBuf::Int(o) => e.write_int_obs(&mut o[i * w..(i + 1) * w]),
                ObsBuf::Float(o) => e.write_float_obs(&mut o[i * w..(i + 1) * w]),
            }
        }
        Ok(())
    }

    /// Starts sub-env `index` from `state` (see [`Env::reset_to`]); its pending autoreset,
    /// if any, is cancelled. The caller reads the new observation from the next step.
    pub fn reset_to(&mut self, index: usize, state: ArmState) -> Result<(), BatchError> {
        let env = self.envs.get_mut(index).ok_or(BatchError {
            index,
            source: invalid("index", index as f64, "a sub-env index below num_envs"),
        })?;
        env.reset_to(state)
            .map_err(|source| BatchError { index, source })?;
        self.pending_reset[index] = false;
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
                let n = set.len() as i64;
                if let Some(index) = a.iter().position(|&x| !(0..n).contains(&x)) {
                    let source = set.torque(a[index]).unwrap_err();
                    return Err(BatchError { index, source });
                }
            }
            (Actions::Continuous(a), ActionMode::Continuous) => {
                if a.len() != 2 * self.len() {
                    return Err(bad_len(a.len()));
                }
                if let Some(j) = a.iter().position(|x| !x.is_finite()) {
                    let index = j / 2;
                    let source = clip_torque([a[2 * index], a[2 * index + 1]]).unwrap_err();
                    return Err(BatchError { index, source });
                }
            }
            (Actions::Continuous32(a), ActionMode::Continuous) => {
                if a.len() != 2 * self.len() {
                    return Err(bad_len(a.len()));
                }
                if let Some(j) = a.iter().position(|x| !x.is_finite()) {
                    let index = j / 2;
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
        let w = self.width;
        let threads = self.threads();
        let Outputs {
            obs,
            reward,
            terminated,
            truncated,
        } = out;
        let obs = match obs {
            ObsBuf::Int(o) => ObsChunk::Int(o),
            ObsBuf::Float(o) => ObsChunk::Float(o),
        };
        let actions = &actions;
        match &self.pool {
            Some(pool) if n >= PARALLEL_MIN => {
                // Work sharing: the batch is cut into up to MAX_CHUNKS pieces that the calling
                // thread and the pool's workers take in turn, so a worker that wakes late
                // costs little.
                let pieces = (n / CHUNK_MIN).clamp(threads, MAX_CHUNKS);
                let size = n.div_ceil(pieces);
                let slots: [Mutex<Option<Work<'_>>>; MAX_CHUNKS] =
                    std::array::from_fn(|_| Mutex::new(None));
                let mut count = 0;
                let (mut envs, mut pend) = (&mut self.envs[..], &mut self.pending_reset[..]);
                let (mut rew, mut term, mut trunc, mut obs) = (reward, terminated, truncated, obs);
                while !envs.is_empty() {
                    let k = size.min(envs.len());
                    let (e, e_rest) = envs.split_at_mut(k);
                    let (p, p_rest) = pend.split_at_mut(k);
                    let (r, r_rest) = rew.split_at_mut(k);
                    let (te, te_rest) = term.split_at_mut(k);
                    let (tr, tr_rest) = trunc.split_at_mut(k);
                    let (o, o_rest) = obs.split_at(k * w);
                    if let Ok(mut slot) = slots[count].lock() {
                        *slot = Some(Work {
                            envs: e,
                            pending: p,
                            out: ChunkOut {
                                reward: r,
                                terminated: te,
                                truncated: tr,
                                obs: o,
                            },
                            offset: count * size,
                        });
                    }
                    count += 1;
                    (envs, pend, rew, term, trunc, obs) =
                        (e_rest, p_rest, r_rest, te_rest, tr_rest, o_rest);
                }
                let next = AtomicUsize::new(0);
                let run = || {
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= count {
                            break;
                        }
                        let work = slots[i].lock().ok().and_then(|mut s| s.take());
                        if let Some(wk) = work {
                            step_chunk(wk.envs, wk.pending, wk.out, w, actions, wk.offset);
                        }
                    }
                };
                // Wake any worker still spinning from the last step, then share the work.
                self.epoch.fetch_add(1, Ordering::Release);
                pool.in_place_scope(|s| {
                    for _ in 1..threads {
                        s.spawn(|_| run());
                    }
                    run();
                });
                // Keep the workers awake for a moment: an RL loop steps again within
                // microseconds, and waking a sleeping thread (in a VM especially) can cost
                // as much as a whole step of a few thousand sub-envs.
                let seen = self.epoch.load(Ordering::Acquire);
                for _ in 1..threads {
                    let epoch = Arc::clone(&self.epoch);
                    pool.spawn(move || spin_until_next_step(&epoch, seen));
                }
            }
            _ => {
                let out = ChunkOut {
                    reward,
                    terminated,
                    truncated,
                    obs,
                };
                step_chunk(&mut self.envs, &mut self.pending_reset, out, w, actions, 0);
            }
        }
        Ok(())
    }
}

/// How long a worker waits, spinning, for the next parallel step before it may sleep.
const SPIN: Duration = Duration::from_micros(500);

fn spin_until_next_step(epoch: &AtomicU64, seen: u64) {
    let start = Instant::now();
    loop {
        for _ in 0..64 {
            if epoch.load(Ordering::Acquire) != seen {
                return;
            }
            std::hint::spin_loop();
        }
        if start.elapsed() >= SPIN {
            return;
        }
    }
}

enum ObsChunk<'a> {
    Int(&'a mut [i64]),
    Float(&'a mut [f32]),
}

impl<'a> ObsChunk<'a> {
    fn split_at(self, mid: usize) -> (ObsChunk<'a>, ObsChunk<'a>) {
        match self {
            ObsChunk::Int(o) => {
                let (a, b) = o.split_at_mut(mid);
                (ObsChunk::Int(a), ObsChunk::Int(b))
            }
            ObsChunk::Float(o) => {
                let (a, b) = o.split_at_mut(mid);
                (ObsChunk::Float(a), ObsChunk::Float(b))
            }
        }
    }
}

struct Work<'a> {
    envs: &'a mut [Env],
    pending: &'a mut [bool],
    out: ChunkOut<'a>,
    offset: usize,
}

struct ChunkOut<'a> {
    reward: &'a mut [f64],
    terminated: &'a mut [bool],
    truncated: &'a mut [bool],
    obs: ObsChunk<'a>,
}

/// Steps one chunk; the action and observation kinds are resolved once per chunk, not once
/// per sub-env (the generic loop is compiled for each combination).
fn step_chunk(
    envs: &mut [Env],
    pending: &mut [bool],
    out: ChunkOut<'_>,
    w: usize,
    actions: &Actions<'_>,
    offset: usize,
) {
    let ChunkOut {
        reward,
        terminated,
        truncated,
        obs,
    } = out;
    let n = envs.len();
    let flags = (pending, reward, terminated, truncated);
    let clip = |x: f64| x.clamp(-TORQUE_LIMIT, TORQUE_LIMIT);
    macro_rules! run {
        ($tau:expr) => {
            match obs {
                ObsChunk::Int(o) => step_loop(envs, flags, $tau, |e: &Env, i: usize| {
                    e.write_int_obs(&mut o[i * w..(i + 1) * w])
                }),
                ObsChunk::Float(o) => step_loop(envs, flags, $tau, |e: &Env, i: usize| {
                    e.write_float_obs(&mut o[i * w..(i + 1) * w])
                }),
            }
        };
    }
    match *actions {
        Actions::Discrete(a) => {
            let a = &a[offset..offset + n];
            let pairs = match envs.first().map(|e| e.cfg.action_mode) {
                Some(ActionMode::Discrete(set)) => set.pairs(),
                _ => return,
            };
            // In range: checked by `check_actions`.
            run!(|i: usize| pairs[a[i] as usize])
        }
        Actions::Continuous(a) => {
            let a = &a[2 * offset..2 * (offset + n)];
            run!(|i: usize| [clip(a[2 * i]), clip(a[2 * i + 1])])
        }
        Actions::Continuous32(a) => {
            let a = &a[2 * offset..2 * (offset + n)];
            run!(|i: usize| [clip(f64::from(a[2 * i])), clip(f64::from(a[2 * i + 1]))])
        }
    }
}

type Flags<'a> = (
    &'a mut [bool],
    &'a mut [f64],
    &'a mut [bool],
    &'a mut [bool],
);

#[inline(always)]
fn step_loop(
    envs: &mut [Env],
    (pending, reward, terminated, truncated): Flags<'_>,
    tau: impl Fn(usize) -> [f64; 2],
    mut write_obs: impl FnMut(&Env, usize),
) {
    for (i, e) in envs.iter_mut().enumerate() {
        let (r, term, trunc) = if pending[i] {
            e.reset();
            pending[i] = false;
            (0.0, false, false)
        } else {
            let st = e.step(tau(i));
            let term = st.outcome != Outcome::Running;
            pending[i] = term | st.truncated;
            (st.reward, term, st.truncated)
        };
        reward[i] = r;
        terminated[i] = term;
        truncated[i] = trunc;
        write_obs(e, i);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actions::ActionSet;
    use crate::observation::Observed;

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
        let mut obs = vec![0i64; 4 * n];
        let (mut r, mut te, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
        b.reset(Some(&seeds), ObsBuf::Int(&mut obs)).unwrap();
        let mut sum_r = vec![0.0; n];
        let mut ends = vec![false; n];
        for t in 0..steps {
            let acts: Vec<i64> = (0..n).map(|i| ((i + t / 50) % 9) as i64).collect();
            b.step(
                Actions::Discrete(&acts),
                Outputs {
                    obs: ObsBuf::Int(&mut obs),
                    reward: &mut r,
                    terminated: &mut te,
                    truncated: &mut tr,
                },
            )
            .unwrap();
            for i in 0..n {
                sum_r[i] += r[i];
                ends[i] |= te[i];
            }
        }
        (obs, sum_r, ends)
    }

    #[test]
    fn batch_is_the_same_on_any_thread_count() {
        let n = PARALLEL_MIN + 37;
        let a = run_batch(n, 1, 600);
        let b = run_batch(n, 2, 600);
        assert_eq!(a, b);
        assert!(a.2.iter().any(|&e| e), "some sub-env should end");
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
        let mut obs = vec![0i64; n];
        b.reset(Some(&seeds), ObsBuf::Int(&mut obs)).unwrap();
        for (e, &s) in singles.iter_mut().zip(&seeds) {
            e.seed(s);
            e.reset();
        }
        let (mut r, mut te, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
        let mut need_reset = vec![false; n];
        let mut resets = 0;
        for _ in 0..7000 {
            b.step(
                Actions::Discrete(&[0, 0, 0]),
                Outputs {
                    obs: ObsBuf::Int(&mut obs),
                    reward: &mut r,
                    terminated: &mut te,
                    truncated: &mut tr,
                },
            )
            .unwrap();
            for i in 0..n {
                let (rr, tt, uu) = if need_reset[i] {
                    singles[i].reset();
                    need_reset[i] = false;
                    resets += 1;
                    (0.0, false, false)
                } else {
                    let s = singles[i].step([0.0, 0.0]);
                    need_reset[i] = s.done();
                    (s.reward, s.outcome.is_terminal(), s.truncated)
                };
                assert_eq!((r[i], te[i], tr[i]), (rr, tt, uu));
                assert_eq!(b.envs()[i].arm().state(), singles[i].arm().state());
            }
        }
        assert!(resets >= 3);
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
        assert_eq!(b.envs()[0].arm().steps(), 0);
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
