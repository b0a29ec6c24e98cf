//! The paper's reaching task: start, success and failure regions, rewards (SPEC §2, Table 3).

use serde::{Deserialize, Serialize};

use crate::error::{EnvError, Result, positive};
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
    /// All four variables are in the target box: reward +100, the trial ends.
    Success,
    /// Some variable left the allowed box: reward −100, the trial ends.
    Failure,
}

impl Outcome {
    /// Classifies a state by Table 3. The two regions are disjoint. A NaN is in neither
    /// (callers never pass one).
    #[inline(always)]
    pub fn of(s: &ArmState) -> Self {
        let (failed, reached) = boxes(s.to_array());
        if failed {
            Outcome::Failure
        } else if reached {
            Outcome::Success
        } else {
            Outcome::Running
        }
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
    /// (steps, default: 10 000 = 10 s at dt = 1 ms, assumption A4).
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
        if self.max_steps == 0 {
            return Err(EnvError::InvalidParameter {
                name: "max_steps",
                value: 0.0,
                expected: "an integer >= 1",
            });
        }
        self.start.validate()
    }
}

/// Whether some variable is outside the allowed box, and whether all are in the target
/// box: both tests on the four variables at once where the build has AVX2.
#[inline(always)]
fn boxes(x: [f64; 4]) -> (bool, bool) {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        avx2::boxes(x)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        scalar_boxes(x)
    }
}

#[cfg_attr(
    all(target_arch = "x86_64", target_feature = "avx2", not(test)),
    allow(dead_code)
)]
fn scalar_boxes(x: [f64; 4]) -> (bool, bool) {
    let (lo, hi) = FAILURE_BOX;
    let failed = x.iter().any(|&v| v < lo || v >= hi);
    let (lo, hi) = SUCCESS_BOX;
    let reached = x.iter().all(|v| (lo..hi).contains(v));
    (failed, reached)
}

// The intrinsics are `unsafe` to call from functions without `#[target_feature]`; this
// module is compiled only when the whole build enables AVX2, so every instruction exists.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[allow(unsafe_code)]
mod avx2 {
    use std::arch::x86_64::{
        _CMP_GE_OQ, _CMP_LT_OQ, _mm256_and_pd, _mm256_cmp_pd, _mm256_loadu_pd, _mm256_movemask_pd,
        _mm256_or_pd, _mm256_set1_pd,
    };

    use super::{FAILURE_BOX, SUCCESS_BOX};

    #[inline(always)]
    pub fn boxes(x: [f64; 4]) -> (bool, bool) {
        // SAFETY: AVX2 is enabled for the whole build (see the module's cfg); the load
        // reads exactly the four elements of `x`.
        unsafe {
            let v = _mm256_loadu_pd(x.as_ptr());
            let out = _mm256_or_pd(
                _mm256_cmp_pd::<_CMP_LT_OQ>(v, _mm256_set1_pd(FAILURE_BOX.0)),
                _mm256_cmp_pd::<_CMP_GE_OQ>(v, _mm256_set1_pd(FAILURE_BOX.1)),
            );
            let inside = _mm256_and_pd(
                _mm256_cmp_pd::<_CMP_GE_OQ>(v, _mm256_set1_pd(SUCCESS_BOX.0)),
                _mm256_cmp_pd::<_CMP_LT_OQ>(v, _mm256_set1_pd(SUCCESS_BOX.1)),
            );
            (
                _mm256_movemask_pd(out) != 0,
                _mm256_movemask_pd(inside) == 0b1111,
            )
        }
    }
}

#[cfg(test)]
mod box_tests {
    use super::*;

    #[test]
    fn the_wide_tests_equal_the_scalar_ones() {
        let mut values = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0];
        for e in [SUCCESS_BOX.0, SUCCESS_BOX.1, FAILURE_BOX.0, FAILURE_BOX.1] {
            values.extend([e, e.next_down(), e.next_up()]);
        }
        for &a in &values {
            for &b in &values {
                for x in [
                    [a, b, 0.0, 0.0],
                    [0.0, a, b, 0.0],
                    [0.0, 0.0, a, b],
                    [b, 0.0, 0.0, a],
                ] {
                    assert_eq!(boxes(x), scalar_boxes(x), "{x:?}");
                }
            }
        }
    }
}
