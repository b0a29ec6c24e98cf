//! One Gymnasium-style environment on the arm: an [`Arm`] with observation and action modes,
//! frame skip and seeded start noise. The Python env and every sub-env of a [`crate::Batch`]
//! run this type.

use crate::actions::clip_torque;
use crate::arm::{Arm, Step};
use crate::error::{EnvError, Result};
use crate::observation::Observed;
use crate::params::ArmParams;
use crate::reach::{one_step_reach, within_reach};
use crate::reading::Reading;
use crate::state::ArmState;
use crate::task::{FAILURE_BOX, Outcome};

use crate::modes::{ActionMode, EnvConfig, ObsMode};
use crate::rng::SplitMix64;

/// One environment: an [`Arm`] on the paper's task with an observation and action mode,
/// frame skip and seeded start noise.
#[derive(Debug, Clone, PartialEq)]
pub struct Env {
    arm: Arm,
    /// The configuration, its body always the arm's.
    cfg: EnvConfig,
    rng: SplitMix64,
}

/// What an observation holds, resolved once from the observation mode and the observed
/// variables, so that a writer given a constant layout compiles to straight-line code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ObsLayout {
    /// The state index (`Index` mode), one integer.
    Index,
    /// Bins of q1, q2, q̇1, q̇2.
    Bins,
    /// Bins of q1, q2.
    AngleBins,
    /// Bins of q̇1, q̇2.
    RateBins,
    /// The raw q1, q2, q̇1, q̇2 as `f32`.
    Raw,
    /// The raw q1, q2.
    RawAngles,
    /// The raw q̇1, q̇2.
    RawRates,
    /// Nothing observed: one constant 0 (integer or float by the mode).
    Zero,
}

impl ObsLayout {
    pub(crate) const fn of(obs_mode: ObsMode, o: Observed) -> Self {
        match (obs_mode, o.angles, o.rates) {
            (ObsMode::Index, _, _) => ObsLayout::Index,
            (_, false, false) => ObsLayout::Zero,
            (ObsMode::Discrete, true, true) => ObsLayout::Bins,
            (ObsMode::Discrete, true, false) => ObsLayout::AngleBins,
            (ObsMode::Discrete, false, true) => ObsLayout::RateBins,
            (ObsMode::Continuous, true, true) => ObsLayout::Raw,
            (ObsMode::Continuous, true, false) => ObsLayout::RawAngles,
            (ObsMode::Continuous, false, true) => ObsLayout::RawRates,
        }
    }
}

impl Env {
    /// Validates `cfg` and places the arm at the start state (no noise until [`Env::reset`]).
    pub fn new(cfg: EnvConfig) -> Result<Self> {
        cfg.validate()?;
        Ok(Self {
            arm: Arm::new(cfg.params, cfg.task, cfg.integrator)?,
            cfg,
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
            let s = noisy_start(&self.arm.task().start, noise, &mut self.rng);
            // Finite start plus finite noise is finite: this cannot fail.
            let _ = self.arm.reset_to(s);
        }
        self.arm.state()
    }

    /// Starts a trial from `state`: finite, and inside the allowed box of Table 3
    /// (`−0.9 ≤ x < 0.7`), since a start outside it is a failure before the first step.
    pub fn reset_to(&mut self, state: ArmState) -> Result<()> {
        Self::check_start(&state)?;
        self.arm.reset_to(state)
    }

    /// Checks that `state` can start a trial: finite, and inside the allowed box (see
    /// [`Env::reset_to`]). Nothing changes; a batch checks every start before it applies one.
    pub fn check_start(state: &ArmState) -> Result<()> {
        state.validate()?;
        let (lo, hi) = FAILURE_BOX;
        for (name, value) in ArmState::NAMES.iter().zip(state.to_array()) {
            if !(lo..hi).contains(&value) {
                return Err(EnvError::InvalidState {
                    name,
                    value,
                    expected: "a start inside the allowed box, from -0.9 (included) to 0.7 \
                               (excluded) rad or rad/s",
                });
            }
        }
        Ok(())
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

    /// Checked, clipped continuous torques (N·m, ±[`TORQUE_LIMIT`](crate::TORQUE_LIMIT)).
    #[inline]
    pub fn continuous_torque(&self, tau: [f64; 2]) -> Result<[f64; 2]> {
        clip_torque(tau)
    }

    /// Holds `tau` for up to `frame_skip` simulation steps, stopping at the first success,
    /// failure or truncation; the reward is the sum over the steps taken.
    #[inline(always)]
    pub fn step(&mut self, tau: [f64; 2]) -> Step {
        let mut held = Held::new(self.arm.step(tau));
        while held.wants_more(self.cfg.frame_skip) {
            held.add(self.arm.step(tau));
        }
        held.step()
    }

    /// Writes an integer observation (`Discrete` or `Index` mode) into `out`
    /// (`obs_width()` values).
    #[inline(always)]
    pub fn write_int_obs(&self, out: &mut [i64]) {
        let mode = match self.cfg.obs_mode {
            ObsMode::Index => ObsMode::Index,
            _ => ObsMode::Discrete,
        };
        let layout = ObsLayout::of(mode, self.cfg.observed);
        write_int_obs(layout, self.cfg.observed, self.arm.state(), out);
    }

    /// Writes the observed raw variables as `f32` into `out` (`obs_width()` values).
    #[inline(always)]
    pub fn write_float_obs(&self, out: &mut [f32]) {
        let layout = ObsLayout::of(ObsMode::Continuous, self.cfg.observed);
        write_float_obs(layout, self.arm.state(), out);
    }

    /// State, step count and the start-noise generator's state: everything
    /// [`Env::restore`] needs to continue exactly from here.
    pub fn snapshot(&self) -> (ArmState, u32, u64) {
        (*self.arm.state(), self.arm.steps(), self.rng.state())
    }

    /// Checks that a snapshot from outside (e.g. a pickle) describes a trial this env can be
    /// in: the state finite; `steps` at most `max_steps`; a trial going on (`outcome`
    /// `Running`) inside the allowed box; an ended one (success or failure) after at least
    /// one step, classified as `outcome` and within one step's reach of the box. Nothing
    /// changes.
    pub fn check_snapshot(&self, state: &ArmState, steps: u32, outcome: Outcome) -> Result<()> {
        state.validate()?;
        let task = self.arm.task();
        if steps > task.max_steps {
            return Err(EnvError::StepsOutOfRange {
                steps,
                max_steps: task.max_steps,
            });
        }
        if outcome == Outcome::Running {
            return Self::check_start(state);
        }
        let reach = one_step_reach(self.arm.params(), task.dt, self.arm.integrator())?;
        if steps == 0 || Outcome::of(state) != outcome || !within_reach(state, reach) {
            return Err(EnvError::InvalidState {
                name: "q1",
                value: state.q1,
                expected: "a state that the recorded outcome and step count can have left \
                           the arm in",
            });
        }
        Ok(())
    }

    /// Continues from a [`Env::snapshot`].
    pub fn restore(&mut self, state: ArmState, steps: u32, rng: u64) -> Result<()> {
        self.arm.restore(state, steps)?;
        self.rng = SplitMix64::new(rng);
        Ok(())
    }

    /// The arm (state, step count, time, body).
    pub const fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The configuration (with the body as it is now).
    pub fn config(&self) -> EnvConfig {
        self.cfg
    }

    /// Replaces the body, keeping state and step count.
    pub fn set_params(&mut self, params: ArmParams) -> Result<()> {
        self.arm.set_params(params)?;
        self.cfg.params = params;
        Ok(())
    }
}

/// The frame-skip rule, stated once for [`Env::step`] and the batch's loop: one env step is
/// up to `frame_skip` simulation steps with the torque held, stopping at the first success,
/// failure or truncation, and its reward is the sum over the steps taken. A caller loops
///
/// ```text
/// let mut held = Held::new(simulate());
/// while held.wants_more(frame_skip) {
///     held.add(simulate());
/// }
/// held.step()
/// ```
///
/// with no closure in between, so that inside a kernel compiled for AVX2 + FMA each
/// simulation step is compiled for it too (a closure the optimiser leaves out of line is
/// compiled for the baseline target, where every `mul_add` is a library call).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Held {
    /// Reward summed over the simulation steps taken.
    total: f64,
    /// The last simulation step.
    last: Step,
    /// Simulation steps taken.
    taken: u32,
}

impl Held {
    /// After the first simulation step of an env step.
    #[inline(always)]
    pub fn new(first: Step) -> Self {
        Self {
            // As a sum from zero, so that a reward of −0.0 sums to +0.0 as it always has.
            total: 0.0 + first.reward,
            last: first,
            taken: 1,
        }
    }

    /// Whether the env step goes on: fewer than `frame_skip` simulation steps taken and the
    /// trial not ended.
    #[inline(always)]
    pub fn wants_more(&self, frame_skip: u32) -> bool {
        self.taken < frame_skip && !self.last.done()
    }

    /// After one more simulation step.
    #[inline(always)]
    pub fn add(&mut self, next: Step) {
        self.total += next.reward;
        self.last = next;
        self.taken += 1;
    }

    /// The env step: the last simulation step's outcome and time limit, the summed reward.
    #[inline(always)]
    pub fn step(self) -> Step {
        Step {
            reward: self.total,
            ..self.last
        }
    }
}

/// The start of a trial: `start` plus uniform noise in `[−noise, noise)` on each variable,
/// in the order q1, q2, q̇1, q̇2, drawn from `rng` (not advanced when `noise` is 0).
#[inline]
pub(crate) fn noisy_start(start: &ArmState, noise: f64, rng: &mut SplitMix64) -> ArmState {
    let mut s = start.to_array();
    if noise > 0.0 {
        for x in &mut s {
            *x += noise * rng.symmetric();
        }
    }
    ArmState::from_array(s)
}

/// Writes the integer observation of state `s` into `out` as `layout` says (`observed` is
/// read for the state index only). A batch passes a constant layout, which removes every
/// branch on the modes from its loop; a float layout writes one 0.
#[inline(always)]
pub(crate) fn write_int_obs(layout: ObsLayout, observed: Observed, s: &ArmState, out: &mut [i64]) {
    match layout {
        ObsLayout::Index => out[0] = observed.index(s) as i64,
        ObsLayout::Bins => out[..4].copy_from_slice(&bins(s)),
        ObsLayout::AngleBins => out[..2].copy_from_slice(&bins(s)[..2]),
        ObsLayout::RateBins => out[..2].copy_from_slice(&bins(s)[2..]),
        _ => out[0] = 0,
    }
}

/// Writes the raw observed variables of `s` as `f32` into `out` as `layout` says (see
/// [`write_int_obs`]); an integer layout writes one 0.
#[inline(always)]
pub(crate) fn write_float_obs(layout: ObsLayout, s: &ArmState, out: &mut [f32]) {
    let raw = s.to_array().map(|x| x as f32);
    match layout {
        ObsLayout::Raw => out[..4].copy_from_slice(&raw),
        ObsLayout::RawAngles => out[..2].copy_from_slice(&raw[..2]),
        ObsLayout::RawRates => out[..2].copy_from_slice(&raw[2..]),
        _ => out[0] = 0.0,
    }
}

/// The Table 4 bins of q1, q2, q̇1, q̇2, as the state's [`Reading`] gives them.
#[inline(always)]
fn bins(s: &ArmState) -> [i64; 4] {
    Reading::of(s).bins.map(|b| b as i64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observation::{BIN_EDGES, bin};

    #[test]
    fn four_bins_at_once_are_the_bins_of_table_4() {
        // Every edge, its neighbours on both sides, and a sweep across the range.
        let mut xs: Vec<f64> = BIN_EDGES
            .iter()
            .flat_map(|&e| [e - 1e-12, e, e + 1e-12])
            .collect();
        xs.extend((-1200..=1200).map(|i| f64::from(i) * 1e-3));
        xs.extend([f64::NEG_INFINITY, f64::INFINITY, -0.0]);
        for w in xs.windows(4) {
            let s = ArmState::from_array([w[0], w[1], w[2], w[3]]);
            let want = s.to_array().map(|x| i64::from(bin(x)));
            assert_eq!(bins(&s), want, "{w:?}");
        }
    }
}
