//! A [`Batch`] of [`Env`]s stepped in one call, writing into caller-owned buffers with
//! Gymnasium 1.x next-step autoreset; the native vector env is a thin wrapper over it.

mod bodies;
mod kernel;
mod parallel;

use std::fmt;

use thiserror::Error;

use crate::actions::clip_torque;
use crate::arm::checked_dynamics;
use crate::dynamics::Dynamics;
use crate::error::{EnvError, Result};
use crate::params::ArmParams;
use crate::rng::SplitMix64;
use crate::state::ArmState;
use crate::task::Outcome;

use crate::env::{Env, ObsLayout, write_float_obs, write_int_obs};
use crate::modes::{ActionMode, EnvConfig};

use bodies::Bodies;
use kernel::{Chunk, SharedSettings, SubEnvRecord, step_chunk};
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
    /// The configuration every sub-env shares, sub-env 0's; each sub-env's body is the
    /// entry of `bodies` its record names.
    config: EnvConfig,
    /// What a step touches of each sub-env: the truth for state, step count and noise.
    records: Vec<SubEnvRecord>,
    /// The distinct bodies of the sub-envs, which their [`SubEnvRecord`] records name.
    bodies: Bodies,
    shared: SharedSettings,
    threads: usize,
    /// `threads − 1` workers: the calling thread does its share too.
    workers: Option<Workers>,
}

impl fmt::Debug for Batch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Batch")
            .field("num_envs", &self.records.len())
            .field("obs_mode", &self.config.obs_mode)
            .field("action_mode", &self.config.action_mode)
            .field("threads", &self.threads())
            .finish()
    }
}

/// An error of the batch as a whole (its size, threads or buffers), reported as sub-env 0's.
fn whole(source: EnvError) -> BatchError {
    BatchError { index: 0, source }
}

/// Checks that `name` holds `expected` entries; `per` says how that number is made up.
fn check_len(
    name: &'static str,
    len: usize,
    expected: usize,
    per: &'static str,
) -> Result<(), BatchError> {
    if len == expected {
        return Ok(());
    }
    Err(whole(EnvError::WrongLength {
        name,
        len,
        expected,
        per,
    }))
}

/// What every sub-env of a batch must share: its configuration but for the body.
fn shared_part(c: &EnvConfig) -> EnvConfig {
    EnvConfig {
        params: ArmParams::default(),
        ..*c
    }
}

/// Enters sub-env `index`'s body in `bodies` and returns its entry, or the error of a batch
/// holding more distinct bodies than a record can name.
fn enter(
    bodies: &mut Bodies,
    index: usize,
    params: &ArmParams,
    dynamics: &Dynamics,
) -> Result<u32, BatchError> {
    bodies.acquire(params, dynamics).ok_or_else(|| BatchError {
        index,
        source: EnvError::InvalidCount {
            name: "distinct bodies",
            value: bodies.dynamics().len().saturating_add(1),
            expected: "at most 2^32 distinct bodies in one batch",
        },
    })
}

impl Batch {
    /// `configs.len()` sub-envs (at least one) that differ in their bodies only: the same
    /// observation and action modes, observed variables, task (time step, time limit, start),
    /// integrator, frame skip and start noise; each has its own noise generator (see
    /// [`Batch::reset`]). `threads` is the number of threads for batches of at least
    /// [`PARALLEL_MIN`] (1: always serial).
    pub fn new(configs: &[EnvConfig], threads: usize) -> Result<Self, BatchError> {
        let count = |name, value, expected| {
            whole(EnvError::InvalidCount {
                name,
                value,
                expected,
            })
        };
        let first =
            (configs.first()).ok_or_else(|| count("num_envs", 0, "at least one sub-env"))?;
        if threads == 0 {
            return Err(count("threads", 0, "at least one thread"));
        }
        let mut bodies = Bodies::default();
        let mut records = Vec::with_capacity(configs.len());
        for (index, c) in configs.iter().enumerate() {
            if shared_part(c) != shared_part(first) {
                return Err(BatchError {
                    index,
                    source: EnvError::MismatchedConfig {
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
            let env = Env::new(*c).map_err(|source| BatchError { index, source })?;
            let (state, steps, rng) = env.snapshot();
            let body = enter(&mut bodies, index, &c.params, env.arm().dynamics())?;
            records.push(SubEnvRecord {
                state,
                rng: SplitMix64::new(rng),
                steps,
                body,
                pending: false,
            });
        }
        let workers = if threads > 1 {
            let refused = |_| {
                count(
                    "threads",
                    threads,
                    "a thread count the operating system grants",
                )
            };
            Some(Workers::new(threads).map_err(refused)?)
        } else {
            None
        };
        let shared = SharedSettings {
            integrator: first.integrator,
            dt: first.task.dt,
            max_steps: first.task.max_steps,
            time_limit_after: u32::MAX,
            frame_skip: first.frame_skip,
            start: first.task.start,
            start_noise: first.start_noise,
            layout: ObsLayout::of(first.obs_mode, first.observed),
            width: first.obs_width(),
            observed: first.observed,
            pairs: match first.action_mode {
                ActionMode::Discrete(set) => set.pairs(),
                ActionMode::Continuous => &[],
            },
        };
        Ok(Self {
            records,
            bodies,
            shared,
            config: *first,
            threads,
            workers,
        })
    }

    /// Flags a trial that ends after more than `steps` simulation steps as truncated even on
    /// the step it terminates, as Gymnasium's `TimeLimit` flags it over an env; `None`, the
    /// default: only a trial that reaches `max_steps` without ending is, as [`Env::step`]
    /// says.
    pub fn truncate_terminal_after(&mut self, steps: Option<u32>) {
        self.shared.time_limit_after = steps.unwrap_or(u32::MAX);
    }

    /// Number of sub-envs.
    pub fn len(&self) -> usize {
        self.records.len()
    }

    /// Always false: a batch has at least one sub-env.
    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }

    /// Threads used for large batches, the calling thread included.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Values per observation.
    pub const fn obs_width(&self) -> usize {
        self.shared.width
    }

    /// The state of every sub-env, in order.
    pub fn states(&self) -> impl ExactSizeIterator<Item = &ArmState> + '_ {
        self.records.iter().map(|h| &h.state)
    }

    /// Simulated time of every sub-env since its trial began (s).
    pub fn times(&self) -> impl ExactSizeIterator<Item = f64> + '_ {
        let dt = self.shared.dt;
        self.records.iter().map(move |h| f64::from(h.steps) * dt)
    }

    /// The configuration of every sub-env (its body as it is now).
    pub fn configs(&self) -> impl ExactSizeIterator<Item = EnvConfig> + '_ {
        (self.records.iter()).map(|h| self.config_of(h))
    }

    /// The configuration of the sub-env whose record is `h`.
    fn config_of(&self, h: &SubEnvRecord) -> EnvConfig {
        EnvConfig {
            params: *self.bodies.params(h.body),
            ..self.config
        }
    }

    /// Sub-env `index` as an [`Env`] in its current state (a copy), or `None` past the end.
    pub fn env(&self, index: usize) -> Option<Env> {
        let h = self.records.get(index)?;
        // The configuration was validated when the batch was made, and the state came from
        // a checked start and the physics: finite, so this cannot fail.
        let mut e = Env::new(self.config_of(h)).ok()?;
        e.restore(h.state, h.steps, h.rng.state()).ok()?;
        Some(e)
    }

    /// The record of sub-env `index`, or the error of an index past the end.
    fn record(&self, index: usize) -> Result<&SubEnvRecord, BatchError> {
        let len = self.len();
        (self.records.get(index)).ok_or(BatchError {
            index,
            source: EnvError::IndexOutOfRange { index, len },
        })
    }

    /// Replaces the body of sub-env `index`, keeping its state.
    pub fn set_params(&mut self, index: usize, params: ArmParams) -> Result<(), BatchError> {
        let old = self.record(index)?.body;
        let dynamics = checked_dynamics(&params, self.config.task.dt, self.config.integrator)
            .map_err(|source| BatchError { index, source })?;
        // Entered before the old one is released, so that re-setting a body keeps its entry.
        let body = enter(&mut self.bodies, index, &params, &dynamics)?;
        self.bodies.release(old);
        self.records[index].body = body;
        Ok(())
    }

    fn check_obs(&self, obs: &ObsBuf<'_>) -> Result<(), BatchError> {
        let (given, len) = match obs {
            ObsBuf::Int(o) => ("i64", o.len()),
            ObsBuf::Float(o) => ("f32", o.len()),
        };
        let expected = if self.config.obs_mode.is_integer() {
            "i64"
        } else {
            "f32"
        };
        if given != expected {
            return Err(whole(EnvError::WrongObsType { given, expected }));
        }
        let want = self.len() * self.shared.width;
        check_len("the obs buffer", len, want, "num_envs × obs_width values")
    }

    /// Reseeds every sub-env (`seeds.len()` = `len()`, as [`Env::seed`]) and resets them
    /// all (as [`Env::reset`]), writing the start observations.
    pub fn reset(&mut self, seeds: Option<&[u64]>, obs: ObsBuf<'_>) -> Result<(), BatchError> {
        self.check_obs(&obs)?;
        if let Some(seeds) = seeds {
            check_len("seeds", seeds.len(), self.len(), "one seed per sub-env")?;
            for (h, &s) in self.records.iter_mut().zip(seeds) {
                h.rng = SplitMix64::new(s);
            }
        }
        for h in &mut self.records {
            h.reset(&self.shared);
        }
        self.observe(obs)
    }

    /// Writes every sub-env's current observation without stepping (e.g. after
    /// [`Batch::reset_to`]).
    pub fn observe(&self, obs: ObsBuf<'_>) -> Result<(), BatchError> {
        self.check_obs(&obs)?;
        let (w, layout, observed) = (self.shared.width, self.shared.layout, self.shared.observed);
        match obs {
            ObsBuf::Int(o) => {
                for (h, o) in self.records.iter().zip(o.chunks_exact_mut(w)) {
                    write_int_obs(layout, observed, &h.state, o);
                }
            }
            ObsBuf::Float(o) => {
                for (h, o) in self.records.iter().zip(o.chunks_exact_mut(w)) {
                    write_float_obs(layout, &h.state, o);
                }
            }
        }
        Ok(())
    }

    /// Starts sub-env `index` from `state` (see [`Env::reset_to`]); its pending autoreset,
    /// if any, is cancelled. The caller reads the new observation from the next step.
    pub fn reset_to(&mut self, index: usize, state: ArmState) -> Result<(), BatchError> {
        self.record(index)?;
        Env::check_start(&state).map_err(|source| BatchError { index, source })?;
        let h = &mut self.records[index];
        (h.state, h.steps, h.pending) = (state, 0, false);
        Ok(())
    }

    /// Everything sub-env `index` needs to continue exactly from here: its state, simulation
    /// steps, start-noise generator's state and whether its next step autoresets; `None`
    /// past the end.
    pub fn snapshot(&self, index: usize) -> Option<(ArmState, u32, u64, bool)> {
        let h = self.records.get(index)?;
        Some((h.state, h.steps, h.rng.state(), h.pending))
    }

    /// Continues sub-env `index` from a [`Batch::snapshot`] (checked as [`Env::restore`]
    /// checks it); nothing changes on error.
    pub fn restore(
        &mut self,
        index: usize,
        (state, steps, rng, pending): (ArmState, u32, u64, bool),
    ) -> Result<(), BatchError> {
        let env = Env::new(self.config_of(self.record(index)?))
            .map_err(|source| BatchError { index, source })?;
        // A sub-env waiting for its autoreset holds the state its trial ended in; any other
        // is inside a trial. Either is checked as the single env checks an unpickled one.
        let outcome = if pending {
            Outcome::of(&state)
        } else {
            Outcome::Running
        };
        (env.check_snapshot(&state, steps, outcome))
            .map_err(|source| BatchError { index, source })?;
        let h = &mut self.records[index];
        (h.state, h.rng, h.steps, h.pending) = (state, SplitMix64::new(rng), steps, pending);
        Ok(())
    }

    /// Starts a new trial of sub-env `index` now, drawing its start from its own noise
    /// generator as [`Env::reset`] does; its pending autoreset, if any, is dropped.
    pub fn reset_one(&mut self, index: usize) -> Result<(), BatchError> {
        self.record(index)?;
        self.records[index].reset(&self.shared);
        Ok(())
    }

    /// Checks every action before anything moves: the right count, in range, finite.
    fn check_actions(&self, actions: &Actions<'_>) -> Result<(), BatchError> {
        match (actions, self.config.action_mode) {
            (Actions::Discrete(a), ActionMode::Discrete(set)) => {
                self.check_count(a.len(), 1)?;
                let n = set.len() as u64;
                // A branch-free scan first (it vectorises); the search only on failure.
                if a.iter().fold(false, |bad, &x| bad | (x as u64 >= n)) {
                    let index = a.iter().position(|&x| x as u64 >= n).unwrap_or(0);
                    let source = set.torque(a[index]).unwrap_err();
                    return Err(BatchError { index, source });
                }
                Ok(())
            }
            (Actions::Continuous(a), ActionMode::Continuous) => {
                self.check_torques(a, f64::is_finite)
            }
            (Actions::Continuous32(a), ActionMode::Continuous) => {
                self.check_torques(a, f32::is_finite)
            }
            _ => Err(whole(EnvError::UnknownName {
                what: "action kind",
                given: match actions {
                    Actions::Discrete(_) => "discrete actions".to_owned(),
                    _ => "continuous torques".to_owned(),
                },
                expected: "actions of the batch's action mode",
            })),
        }
    }

    /// Checks that there are `per_env` actions for each sub-env.
    fn check_count(&self, len: usize, per_env: usize) -> Result<(), BatchError> {
        let per = "one action per sub-env, two torques each when continuous";
        check_len("actions", len, per_env * self.len(), per)
    }

    /// Checks two finite torques for each sub-env (`finite` is their type's own test).
    fn check_torques<T: Copy + Into<f64>>(
        &self,
        a: &[T],
        finite: impl Fn(T) -> bool,
    ) -> Result<(), BatchError> {
        self.check_count(a.len(), 2)?;
        if !a.iter().fold(true, |ok, &x| ok & finite(x)) {
            let index = a.iter().position(|&x| !finite(x)).unwrap_or(0) / 2;
            let source = clip_torque([a[2 * index].into(), a[2 * index + 1].into()]).unwrap_err();
            return Err(BatchError { index, source });
        }
        Ok(())
    }

    /// Steps every sub-env once (autoresetting those whose trial ended at the previous call)
    /// and writes observations, rewards and end flags. Bad input is reported before any
    /// sub-env moves.
    pub fn step(&mut self, actions: Actions<'_>, out: Outputs<'_>) -> Result<(), BatchError> {
        let n = self.len();
        self.check_actions(&actions)?;
        self.check_obs(&out.obs)?;
        for (name, len) in [
            ("the reward buffer", out.reward.len()),
            ("the terminated buffer", out.terminated.len()),
            ("the truncated buffer", out.truncated.len()),
        ] {
            check_len(name, len, n, "one entry per sub-env")?;
        }
        let all = Chunk {
            records: &mut self.records,
            bodies: self.bodies.dynamics(),
            out,
            offset: 0,
        };
        match &mut self.workers {
            Some(workers) if n >= PARALLEL_MIN => {
                workers.step(all, &self.shared, &actions);
            }
            _ => step_chunk(all, &self.shared, &actions),
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
