//! Time integration of the arm over one sampling step, with the torque held (docs/MODEL.md, the arm).

use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::dynamics::Dynamics;
use crate::error::{EnvError, by_name};
use crate::state::ArmState;

/// How one step of `dt` seconds is integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Semi-implicit (symplectic) Euler, the default (docs/MODEL.md): q̈ from the current
    /// state, then q̇ ← q̇ + q̈·dt, then q ← q + q̇·dt with the new rate.
    #[default]
    #[serde(alias = "euler")]
    SemiImplicitEuler,
    /// Classic fourth-order Runge–Kutta on (q, q̇).
    Rk4,
}

impl Integrator {
    /// Accepted names, as shown in error messages.
    pub const NAMES: &'static str = "\"semi-implicit-euler\" (or \"euler\"), \"rk4\"";

    /// The canonical name.
    pub const fn name(self) -> &'static str {
        match self {
            Integrator::SemiImplicitEuler => "semi-implicit-euler",
            Integrator::Rk4 => "rk4",
        }
    }

    /// Advances `s` by `dt` seconds under torques `tau` (N·m).
    #[inline(always)]
    pub fn step(self, dynamics: &Dynamics, s: &mut ArmState, tau: [f64; 2], dt: f64) {
        match self {
            Integrator::SemiImplicitEuler => *s = dynamics.accel(s).advance(s, tau, dt),
            Integrator::Rk4 => rk4(dynamics, s, tau, dt),
        }
    }

    /// The state `dt` seconds after `s` under torques `tau` (N·m), by value: a caller that
    /// reads the new state at once gets it from registers.
    #[inline(always)]
    pub fn next(self, dynamics: &Dynamics, s: &ArmState, tau: [f64; 2], dt: f64) -> ArmState {
        let mut next = *s;
        self.step(dynamics, &mut next, tau, dt);
        next
    }
}

// Inlined, so that a loop dispatched to AVX2 + FMA compiles it with them too.
#[inline(always)]
fn rk4(dynamics: &Dynamics, s: &mut ArmState, tau: [f64; 2], dt: f64) {
    // Derivative of (q1, q2, q̇1, q̇2).
    let f = |x: &ArmState| {
        let a = dynamics.acceleration(x, tau);
        [x.dq1, x.dq2, a.x, a.y]
    };
    let shift = |x: &ArmState, d: [f64; 4], h: f64| {
        ArmState::from_array([
            x.q1 + h * d[0],
            x.q2 + h * d[1],
            x.dq1 + h * d[2],
            x.dq2 + h * d[3],
        ])
    };
    let k1 = f(s);
    let k2 = f(&shift(s, k1, 0.5 * dt));
    let k3 = f(&shift(s, k2, 0.5 * dt));
    let k4 = f(&shift(s, k3, dt));
    let mut x = s.to_array();
    for i in 0..4 {
        x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    *s = ArmState::from_array(x);
}

impl FromStr for Integrator {
    type Err = EnvError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let all = [Integrator::SemiImplicitEuler, Integrator::Rk4];
        let s = if s == "euler" {
            Integrator::SemiImplicitEuler.name()
        } else {
            s
        };
        by_name(&all, Self::name, s, "integrator", Self::NAMES)
    }
}
