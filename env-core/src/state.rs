//! The arm's state: two joint angles and their rates.

use serde::{Deserialize, Serialize};

use crate::error::{EnvError, Result};

/// Joint angles (rad) and angular rates (rad/s) of the arm.
///
/// `q2` is the elbow angle measured relative to link 1.
///
/// ```
/// use twolink_env_core::ArmState;
/// let s = ArmState::from_array([0.1, 0.2, 0.0, -0.3]);
/// assert_eq!(s.to_array(), [0.1, 0.2, 0.0, -0.3]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ArmState {
    /// Shoulder angle q1 (rad).
    pub q1: f64,
    /// Elbow angle q2, relative to link 1 (rad).
    pub q2: f64,
    /// Shoulder rate q̇1 (rad/s).
    pub dq1: f64,
    /// Elbow rate q̇2 (rad/s).
    pub dq2: f64,
}

impl ArmState {
    /// Names of the four variables, in the order of [`ArmState::to_array`].
    pub const NAMES: [&'static str; 4] = ["q1", "q2", "dq1", "dq2"];

    /// The paper's start (Table 2): both angles π/6 rad, at rest.
    pub const PAPER_START: ArmState = ArmState {
        q1: std::f64::consts::FRAC_PI_6,
        q2: std::f64::consts::FRAC_PI_6,
        dq1: 0.0,
        dq2: 0.0,
    };

    /// Builds a state from `[q1, q2, q̇1, q̇2]`.
    pub const fn from_array(a: [f64; 4]) -> Self {
        Self {
            q1: a[0],
            q2: a[1],
            dq1: a[2],
            dq2: a[3],
        }
    }

    /// The state as `[q1, q2, q̇1, q̇2]`.
    pub const fn to_array(&self) -> [f64; 4] {
        [self.q1, self.q2, self.dq1, self.dq2]
    }

    /// Checks that every variable is finite; the error names the first that is not.
    pub fn validate(&self) -> Result<()> {
        for (name, value) in Self::NAMES.iter().zip(self.to_array()) {
            if !value.is_finite() {
                let expected = "a finite number";
                return Err(EnvError::InvalidState {
                    name,
                    value,
                    expected,
                });
            }
        }
        Ok(())
    }
}
