//! The paper's reaching task: start, success and failure regions, rewards (Table 3; docs/MODEL.md, a trial).

use serde::{Deserialize, Serialize};

use crate::error::{EnvError, Result, at_least_one, finite_and, positive};
use crate::reading::Reading;
use crate::state::ArmState;

/// Reward for reaching the target region (Table 3).
pub const SUCCESS_REWARD: f64 = 100.0;
/// Reward for leaving the allowed region (Table 3).
pub const FAILURE_REWARD: f64 = -100.0;

/// Half-open target box for every variable: `−0.1 ≤ x < 0.1` (rad or rad/s, Table 3).
pub const SUCCESS_BOX: (f64, f64) = (-0.1, 0.1);
/// Allowed box for every variable: failure when `x < −0.9` or `x ≥ 0.7` (rad or rad/s,
/// Table 3). The box is asymmetric as the paper prints it.
pub const FAILURE_BOX: (f64, f64) = (-0.9, 0.7);

/// How a state is classified after a step (Table 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    /// Neither target nor failure: the trial goes on.
    Running,
    /// All four variables are in the target box, `−0.1 ≤ x < 0.1` (rad or rad/s): reward
    /// +100, the trial ends.
    Success,
    /// Some variable left the allowed box, `−0.9 ≤ x < 0.7` (rad or rad/s): reward −100,
    /// the trial ends.
    Failure,
}

impl Outcome {
    /// Classifies a state by Table 3. The two regions are disjoint. A NaN is in neither
    /// (callers never pass one).
    #[inline(always)]
    pub fn of(s: &ArmState) -> Self {
        Reading::of(s).outcome
    }

    /// The reward of Table 3: +100, −100 or 0.
    #[inline(always)]
    pub const fn reward(self) -> f64 {
        match self {
            Outcome::Running => 0.0,
            Outcome::Success => SUCCESS_REWARD,
            Outcome::Failure => FAILURE_REWARD,
        }
    }

    /// Whether the trial ends here (a termination in Gymnasium's sense).
    #[inline(always)]
    pub const fn is_terminal(self) -> bool {
        !matches!(self, Outcome::Running)
    }

    /// `"running"`, `"success"` or `"failure"`.
    pub const fn name(self) -> &'static str {
        match self {
            Outcome::Running => "running",
            Outcome::Success => "success",
            Outcome::Failure => "failure",
        }
    }
}

/// Settings of one trial.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TaskParams {
    /// Sampling time: the torque is held and the state integrated over this step
    /// (s, default: 0.001, Table 2).
    pub dt: f64,
    /// Steps after which a trial that reached neither region is truncated
    /// (steps, default: 10 000 = 10 s at dt = 1 ms; a truncation, not a termination).
    pub max_steps: u32,
    /// State at the start of every trial (default: q1 = q2 = π/6 rad, at rest; Table 2).
    pub start: ArmState,
}

impl Default for TaskParams {
    fn default() -> Self {
        Self {
            dt: 0.001,
            max_steps: 10_000,
            start: ArmState::PAPER_START,
        }
    }
}

impl TaskParams {
    /// Checks `dt` (finite, > 0), `max_steps` (≥ 1) and the start state (finite).
    pub fn validate(&self) -> Result<()> {
        positive("dt", self.dt)?;
        at_least_one("max_steps", self.max_steps)?;
        self.start.validate()
    }
}

/// The step count of a time limit: `max_time / dt` rounded to the nearest integer (ties to
/// even), after checking `dt` (finite, > 0 s) and `max_time` (finite, ≥ `dt` s), and that
/// the count is from 1 to 4 294 967 295 (the `u32` of [`TaskParams::max_steps`]).
///
/// ```
/// use twolink_env_core::max_steps_for;
/// assert_eq!(max_steps_for(10.0, 0.001).unwrap(), 10_000);
/// assert!(max_steps_for(10.0, 1e-308).is_err());
/// assert!(max_steps_for(f64::NAN, 0.001).is_err());
/// ```
pub fn max_steps_for(max_time: f64, dt: f64) -> Result<u32> {
    positive("dt", dt)?;
    finite_and(
        true,
        "max_time",
        max_time,
        "a finite number of seconds >= dt",
    )?;
    let steps = (max_time / dt).round_ties_even();
    if !(max_time >= dt && steps <= f64::from(u32::MAX)) {
        return Err(EnvError::StepCount {
            max_time,
            dt,
            steps: max_time / dt,
        });
    }
    Ok(steps as u32)
}
