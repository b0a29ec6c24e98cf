//! One Gymnasium-style environment on the arm: an [`Arm`] with observation and action modes,
//! frame skip and seeded start noise. The Python env and every sub-env of a [`crate::Batch`]
//! run this type.

use crate::actions::clip_torque;
use crate::arm::{Arm, Step};
use crate::error::{EnvError, Result};
use crate::observation::{Observed, bin};
use crate::params::ArmParams;
use crate::state::ArmState;
use crate::task::FAILURE_BOX;

use crate::modes::{ActionMode, EnvConfig, ObsMode};
use crate::rng::SplitMix64;

/// One environment: an [`Arm`] on the paper's task with an observation and action mode,
/// frame skip and seeded start noise.
#[derive(Debug, Clone, PartialEq)]
pub struct Env {
    arm: Arm,
    // The rest of the configuration; body, task and integrator live in `arm` only, which
    // keeps a sub-env small (a batch of 65 536 stays cache-friendly).
    pub(crate) cfg: Modes,
    rng: SplitMix64,
}

/// The parts of an [`EnvConfig`] that the [`Arm`] does not hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Modes {
    observed: Observed,
    obs_mode: ObsMode,
    pub(crate) action_mode: ActionMode,
    frame_skip: u32,
    start_noise: f64,
}

impl Env {
    /// Validates `cfg` and places the arm at the start state (no noise until [`Env::reset`]).
    pub fn new(cfg: EnvConfig) -> Result<Self> {
        cfg.validate()?;
        Ok(Self {
            arm: Arm::new(cfg.params, cfg.task, cfg.integrator)?,
            cfg: Modes {
                observed: cfg.observed,
                obs_mode: cfg.obs_mode,
                action_mode: cfg.action_mode,
                frame_skip: cfg.frame_skip,
                start_noise: cfg.start_noise,
            },
            rng: SplitMix64::default(),
        })
    }

    /// Reseeds the start-noise generator.
    pub fn seed(&mut self, seed: u64) {
        self.rng = SplitMix64::new(seed);
    }

    /// Starts a trial: the task's start state plus uniform noise of half-width `start_noise`
    /// on each variable. With no noise the generator is not advanced.
    #[inline]
    pub fn reset(&mut self) -> &ArmState {
        self.arm.reset();
        let noise = self.cfg.start_noise;
        if noise > 0.0 {
            let mut s = self.arm.task().start.to_array();
            for x in &mut s {
                *x += noise * self.rng.symmetric();
            }
            // Finite start plus finite noise is finite: this cannot fail.
            let _ = self.arm.reset_to(ArmState::from_array(s));
        }
        self.arm.state()
    }

    /// Starts a trial from `state`: finite, and inside the allowed box of Table 3
    /// (`−0.9 ≤ x < 0.7`), since a start outside it is a failure before the first step.
    pub fn reset_to(&mut self, state: ArmState) -> Result<()> {
        state.validate()?;
        let (lo, hi) = FAILURE_BOX;
        for (name, value) in ArmState::NAMES.iter().zip(state.to_array()) {
            if !(lo..hi).contains(&value) {
                return Err(EnvError::InvalidParameter {
                    name,
                    value,
                    expected: "a start inside the allowed box, -0.9 <= x < 0.7",
                });
            }
        }
        self.arm.reset_to(state)
    }

    /// The torques of a discrete action, or an error naming it and the valid range. For a
    /// continuous action mode this is an error too.
    #[inline]
    pub fn discrete_torque(&self, a: i64) -> Result<[f64; 2]> {
        match self.cfg.action_mode {
            ActionMode::Discrete(set) => set.torque(a),
            ActionMode::Continuous => Err(EnvError::UnknownName {
                what: "action kind",
                given: "a discrete action".to_owned(),
                expected: "two torques for the continuous action mode",
            }),
        }
    }

    /// Checked, clipped continuous torques (N·m, ±[`TORQUE_LIMIT`]).
    #[inline]
    pub fn continuous_torque(&self, tau: [f64; 2]) -> Result<[f64; 2]> {
        clip_torque(tau)
    }

    /// Holds `tau` for up to `frame_skip` simulation steps, stopping at the first success,
    /// failure or truncation; the reward is the sum over the steps taken.
    #[inline(always)]
    pub fn step(&mut self, tau: [f64; 2]) -> Step {
        let mut total = 0.0;
        let mut last = self.arm.step(tau);
        total += last.reward;
        for _ in 1..self.cfg.frame_skip {
            if last.done() {
                break;
            }
            last = self.arm.step(tau);
            total += last.reward;
        }
        Step {
            reward: total,
            ..last
        }
    }

    /// Writes an integer observation (`Discrete` or `Index` mode) into `out`
    /// (`obs_width()` values).
    #[inline(always)]
    pub fn write_int_obs(&self, out: &mut [i64]) {
        let s = self.arm.state();
        match self.cfg.obs_mode {
            ObsMode::Index => out[0] = self.cfg.observed.index(s) as i64,
            _ => {
                // Bin by bin, straight into `out` (going through `Observed::bins`'s byte
                // array here costs a store-forwarding stall per step); same order.
                let o = self.cfg.observed;
                let mut k = 0;
                if o.angles {
                    out[0] = i64::from(bin(s.q1));
                    out[1] = i64::from(bin(s.q2));
                    k = 2;
                }
                if o.rates {
                    out[k] = i64::from(bin(s.dq1));
                    out[k + 1] = i64::from(bin(s.dq2));
                    k += 2;
                }
                if k == 0 {
                    out[0] = 0;
                }
            }
        }
    }

    /// Writes the observed raw variables as `f32` into `out` (`obs_width()` values).
    #[inline(always)]
    pub fn write_float_obs(&self, out: &mut [f32]) {
        let s = self.arm.state().to_array();
        let o = self.cfg.observed;
        match (o.angles, o.rates) {
            (true, true) => {
                for (o, v) in out.iter_mut().zip(s) {
                    *o = v as f32;
                }
            }
            (true, false) => {
                out[0] = s[0] as f32;
                out[1] = s[1] as f32;
            }
            (false, true) => {
                out[0] = s[2] as f32;
                out[1] = s[3] as f32;
            }
            (false, false) => out[0] = 0.0,
        }
    }

    /// State, step count and noise generator: everything [`Env::restore`] needs to continue
    /// exactly from here.
    pub fn snapshot(&self) -> (ArmState, u32, SplitMix64) {
        (*self.arm.state(), self.arm.steps(), self.rng)
    }

    /// Continues from a [`Env::snapshot`].
    pub fn restore(&mut self, state: ArmState, steps: u32, rng: SplitMix64) -> Result<()> {
        self.arm.restore(state, steps)?;
        self.rng = rng;
        Ok(())
    }

    /// The arm (state, step count, time, body).
    pub const fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The configuration (body, task and integrator as the arm holds them now).
    pub fn config(&self) -> EnvConfig {
        EnvConfig {
            params: *self.arm.params(),
            task: *self.arm.task(),
            integrator: self.arm.integrator(),
            observed: self.cfg.observed,
            obs_mode: self.cfg.obs_mode,
            action_mode: self.cfg.action_mode,
            frame_skip: self.cfg.frame_skip,
            start_noise: self.cfg.start_noise,
        }
    }

    /// Replaces the body, keeping state and step count.
    pub fn set_params(&mut self, params: ArmParams) -> Result<()> {
        self.arm.set_params(params)
    }
}
