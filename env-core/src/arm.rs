//! The stepping API: one arm, one task, one integrator. The trainers, the Python env and the
//! vector env all drive the arm through this type; the GA's learners, four at a time,
//! through [`crate::simd::Arms4`], which runs the same physics and classification lane by lane.
//! So the physics and the task exist once.

use crate::actions::clip_torque;
use crate::dynamics::Dynamics;
use crate::error::Result;
use crate::integrator::Integrator;
use crate::params::ArmParams;
use crate::reach::one_step_reach;
use crate::reading::Reading;
use crate::simd::{self, Isa, Kernel};
use crate::state::ArmState;
use crate::task::{Outcome, TaskParams};

/// What one step produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Classification of the new state (Table 3).
    pub outcome: Outcome,
    /// Reward of the step: +100, −100 or 0.
    pub reward: f64,
    /// The trial reached `max_steps` without success or failure (a time limit, not a
    /// termination; docs/MODEL.md, "A trial").
    pub truncated: bool,
}

impl Step {
    /// The step that left the arm in a state classified as `outcome`, as step `steps` of a
    /// trial of at most `max_steps`: its Table 3 reward, and the time limit. The one
    /// statement of that rule; [`Arm::step`], the lockstep arms and the vector env's loop
    /// all use it.
    #[inline(always)]
    pub fn with(outcome: Outcome, steps: u32, max_steps: u32) -> Self {
        Step {
            outcome,
            reward: outcome.reward(),
            truncated: !outcome.is_terminal() && steps >= max_steps,
        }
    }

    /// The trial ends here, by termination or truncation.
    #[inline(always)]
    pub const fn done(&self) -> bool {
        self.truncated || self.outcome.is_terminal()
    }
}

/// The equations of motion of body `params`, after the checks every body passes: its
/// parameters in range, and one step of `dt` with `integrator` finite (its one-step reach
/// bounded).
pub(crate) fn checked_dynamics(
    params: &ArmParams,
    dt: f64,
    integrator: Integrator,
) -> Result<Dynamics> {
    one_step_reach(params, dt, integrator)?;
    Dynamics::new(params)
}

/// A two-link arm running the paper's task.
///
/// ```
/// use twolink_env_core::{Arm, ArmParams, Integrator, Outcome, TaskParams};
/// // The evolved body of the paper (Table 7) reaches the target with no torque at all.
/// let body = ArmParams::default().with_dampers(0.7, 0.8).with_springs(0.4, 0.5);
/// let mut arm = Arm::new(body, TaskParams::default(), Integrator::default()).unwrap();
/// let mut last = arm.step([0.0, 0.0]);
/// while !last.done() {
///     last = arm.step([0.0, 0.0]);
/// }
/// assert_eq!(last.outcome, Outcome::Success);
/// assert_eq!(arm.steps(), 2800);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    params: ArmParams,
    dynamics: Dynamics,
    task: TaskParams,
    integrator: Integrator,
    state: ArmState,
    steps: u32,
}

impl Arm {
    /// Validates the parameters (and that one step of this body at this `dt` stays finite:
    /// the most one step can move each variable is bounded) and places the arm at the
    /// task's start state.
    pub fn new(params: ArmParams, task: TaskParams, integrator: Integrator) -> Result<Self> {
        task.validate()?;
        Ok(Self {
            params,
            dynamics: checked_dynamics(&params, task.dt, integrator)?,
            task,
            integrator,
            state: task.start,
            steps: 0,
        })
    }

    /// Back to the task's start state at step 0.
    #[inline]
    pub fn reset(&mut self) -> ArmState {
        self.state = self.task.start;
        self.steps = 0;
        self.state
    }

    /// Starts a trial from `state` (validated: every variable finite) at step 0.
    pub fn reset_to(&mut self, state: ArmState) -> Result<()> {
        self.restore(state, 0)
    }

    /// Puts the arm in `state` (validated) at step `steps` of a trial: restores a snapshot
    /// taken with [`Arm::state`] and [`Arm::steps`].
    pub fn restore(&mut self, state: ArmState, steps: u32) -> Result<()> {
        state.validate()?;
        self.state = state;
        self.steps = steps;
        Ok(())
    }

    /// Integrates one `dt` under torques `tau` (N·m), then classifies the new state.
    ///
    /// The torques are used as given; discrete sets and [`clip_torque`] keep them in range.
    /// Stepping on after a trial ended continues the physics; callers reset instead.
    #[inline]
    pub fn step(&mut self, tau: [f64; 2]) -> Step {
        self.step_read(tau).0
    }

    /// [`Arm::step`], also returning the new state's [`Reading`]: its bins come from the
    /// compares that classified it, so a caller that needs the state index next gets it
    /// without comparing again.
    ///
    /// Each call runs on the instruction path chosen at run time for this CPU (the
    /// crate's `simd` module); a loop of steps that is itself dispatched steps on its own
    /// path instead.
    #[inline]
    pub fn step_read(&mut self, tau: [f64; 2]) -> (Step, Reading) {
        /// One step, as a kernel.
        struct StepRead<'a>(&'a mut Arm, [f64; 2]);
        impl Kernel for StepRead<'_> {
            type Output = (Step, Reading);
            #[inline(always)]
            fn run<S: Isa>(self, isa: S) -> Self::Output {
                self.0.step_read_on(isa, self.1)
            }
        }
        simd::dispatch(StepRead(self, tau))
    }

    /// [`Arm::step_read`] with the instructions of `isa` (see [`crate::simd`]).
    #[doc(hidden)]
    #[inline(always)]
    pub fn step_read_on<S: Isa>(&mut self, isa: S, tau: [f64; 2]) -> (Step, Reading) {
        let (dynamics, s, dt) = (&self.dynamics, &self.state, self.task.dt);
        let read = |next: ArmState| (next, Reading::of_on(isa, &next));
        // Read in each integrator's branch, where the new state is still in registers
        // (after the branches it would be loaded back from memory).
        let (state, reading) = match self.integrator {
            i @ Integrator::SemiImplicitEuler => read(i.next(dynamics, s, tau, dt)),
            i @ Integrator::Rk4 => read(i.next(dynamics, s, tau, dt)),
        };
        self.state = state;
        self.steps += 1;
        (
            Step::with(reading.outcome, self.steps, self.task.max_steps),
            reading,
        )
    }

    /// One step with continuous torques, checked finite and clipped to ±0.5 N·m.
    pub fn step_continuous(&mut self, tau: [f64; 2]) -> Result<Step> {
        Ok(self.step(clip_torque(tau)?))
    }

    /// Replaces the body (springs, dampers, masses…) keeping state and step count.
    pub fn set_params(&mut self, params: ArmParams) -> Result<()> {
        self.dynamics = checked_dynamics(&params, self.task.dt, self.integrator)?;
        self.params = params;
        Ok(())
    }

    /// The current state.
    #[inline(always)]
    pub const fn state(&self) -> &ArmState {
        &self.state
    }

    /// Steps since the last reset.
    #[inline(always)]
    pub const fn steps(&self) -> u32 {
        self.steps
    }

    /// Simulated time since the last reset (s).
    #[inline]
    pub fn time(&self) -> f64 {
        f64::from(self.steps) * self.task.dt
    }

    /// The body.
    pub const fn params(&self) -> &ArmParams {
        &self.params
    }

    /// The task settings.
    pub const fn task(&self) -> &TaskParams {
        &self.task
    }

    /// The integrator.
    pub const fn integrator(&self) -> Integrator {
        self.integrator
    }

    /// The equations of motion of this body.
    pub const fn dynamics(&self) -> &Dynamics {
        &self.dynamics
    }
}
