//! Action sets: the torque tables of the paper (Tables 5 and 8; docs/MODEL.md) and continuous
//! torques.

use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::{EnvError, Result, by_name};

/// Torque levels of Table 5 for each joint (N·m). Ten values, as printed: 0.5 is absent.
pub const TABLE5_TORQUES: [f64; 10] = [-0.5, -0.4, -0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.4];

/// Every pair `[levels[a / N], levels[a % N]]` of `N` torque levels, `a` from 0 to `N² − 1`.
const fn pairs<const N: usize, const P: usize>(levels: [f64; N]) -> [[f64; 2]; P] {
    assert!(P == N * N);
    let mut out = [[0.0; 2]; P];
    let mut a = 0;
    while a < P {
        out[a] = [levels[a / N], levels[a % N]];
        a += 1;
    }
    out
}

/// The nine joint torque pairs (τ1, τ2) of Table 8 (N·m), in the paper's order: every pair
/// of 0, 0.3 and −0.3, τ1 first, from (0, 0), (0, 0.3), (0, −0.3) to (−0.3, −0.3).
pub const TABLE8_TORQUES: [[f64; 2]; 9] = pairs([0.0, 0.3, -0.3]);

/// Bound of continuous torques: each joint's torque is clipped to
/// `[−TORQUE_LIMIT, TORQUE_LIMIT]` (N·m), the largest magnitude in Table 5.
pub const TORQUE_LIMIT: f64 = 0.5;

/// All 100 joint actions of Table 5: action `a = 10·i1 + i2` has
/// `τ1 = TABLE5_TORQUES[i1]`, `τ2 = TABLE5_TORQUES[i2]`.
pub const TABLE5_PAIRS: [[f64; 2]; 100] = pairs(TABLE5_TORQUES);

const ZERO_PAIRS: [[f64; 2]; 1] = [[0.0, 0.0]];

/// A discrete set of joint-torque pairs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ActionSet {
    /// Table 5 for each joint: 100 actions (gene 3 = 1).
    Table5,
    /// Table 8: 9 actions (the comparison without evolution).
    #[default]
    Table8,
    /// No actuation: one action, τ1 = τ2 = 0 (gene 3 = 0).
    None,
}

impl ActionSet {
    /// Accepted names, as shown in error messages.
    pub const NAMES: &'static str = "\"table5\", \"table8\", \"none\"";

    /// Number of actions: 100, 9 or 1.
    #[inline(always)]
    pub const fn len(self) -> usize {
        self.pairs().len()
    }

    /// Always false: every set has at least one action.
    pub const fn is_empty(self) -> bool {
        false
    }

    /// The torque pairs (τ1, τ2) of the set, indexed by action (N·m).
    #[inline(always)]
    pub const fn pairs(self) -> &'static [[f64; 2]] {
        match self {
            ActionSet::Table5 => &TABLE5_PAIRS,
            ActionSet::Table8 => &TABLE8_TORQUES,
            ActionSet::None => &ZERO_PAIRS,
        }
    }

    /// The torques of action `a` (N·m), or an error naming `a` and the valid range.
    pub fn torque(self, a: i64) -> Result<[f64; 2]> {
        usize::try_from(a)
            .ok()
            .and_then(|i| self.pairs().get(i).copied())
            .ok_or(EnvError::InvalidAction {
                action: a,
                n: self.len(),
                set: self.name(),
            })
    }

    /// The canonical name.
    pub const fn name(self) -> &'static str {
        match self {
            ActionSet::Table5 => "table5",
            ActionSet::Table8 => "table8",
            ActionSet::None => "none",
        }
    }
}

impl FromStr for ActionSet {
    type Err = EnvError;

    fn from_str(s: &str) -> Result<Self> {
        let all = [ActionSet::Table5, ActionSet::Table8, ActionSet::None];
        by_name(&all, Self::name, s, "action set", Self::NAMES)
    }
}

/// Clips a continuous torque pair to the actuator range `[−0.5, 0.5]` N·m per joint, after
/// checking that both are finite.
///
/// ```
/// use twolink_env_core::clip_torque;
/// assert_eq!(clip_torque([0.7, -0.2]).unwrap(), [0.5, -0.2]);
/// assert!(clip_torque([f64::NAN, 0.0]).is_err());
/// ```
pub fn clip_torque(tau: [f64; 2]) -> Result<[f64; 2]> {
    let mut out = [0.0; 2];
    for (j, (&t, o)) in tau.iter().zip(out.iter_mut()).enumerate() {
        if !t.is_finite() {
            return Err(EnvError::InvalidTorque {
                joint: j as u8 + 1,
                value: t,
            });
        }
        *o = t.clamp(-TORQUE_LIMIT, TORQUE_LIMIT);
    }
    Ok(out)
}
