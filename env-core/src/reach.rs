//! How far one simulation step can carry a state that starts inside the allowed box: the
//! bound behind the continuous observation space, and the check that a body and time step
//! keep every step finite.

use std::f64::consts::FRAC_PI_2;

use crate::actions::TORQUE_LIMIT;
use crate::dynamics::Dynamics;
use crate::error::{EnvError, Result};
use crate::integrator::Integrator;
use crate::params::ArmParams;
use crate::state::ArmState;
use crate::task::FAILURE_BOX;

/// Largest magnitude of a state variable inside the allowed box (rad or rad/s).
const BOX_RADIUS: f64 = if -FAILURE_BOX.0 > FAILURE_BOX.1 {
    -FAILURE_BOX.0
} else {
    FAILURE_BOX.1
};

/// Largest value a bound may take: observations are `f32`, and a bound beyond its range
/// would say nothing (and the arithmetic of a step near `f64::MAX` could end in NaN).
const LARGEST: f64 = f32::MAX as f64;

/// Bounds on how far one simulation step of `dt` (s) moves any angle (rad) and any rate
/// (rad/s) of a state inside the allowed box, with twice the margin: `(angles, rates)`.
///
/// The acceleration is bounded from M(q)⁻¹ (its determinant is smallest and its adjugate
/// largest at cos q2 = 1), the Coriolis terms (largest at sin q2 = ±1), the springs,
/// the dampers and the ±0.5 N·m torque limit, for any state whose angles and rates are at
/// most given magnitudes. Semi-implicit Euler moves a rate by at most that acceleration
/// times `dt` and an angle by the new rate times `dt`. RK4 evaluates the acceleration at
/// three intermediate states that may lie outside the box; each is bounded from the one
/// before it, so the bound holds for RK4 at every `dt` too (it grows quickly with `dt`, as
/// RK4's own excursions do when a step is too long for the body).
pub fn one_step_reach(params: &ArmParams, dt: f64, integrator: Integrator) -> Result<(f64, f64)> {
    let dynamics = Dynamics::new(params)?;
    let v = BOX_RADIUS;
    let m = dynamics.mass_matrix(0.0);
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    let adj = (m[(1, 1)].abs() + m[(0, 1)].abs()).max(m[(0, 0)].abs() + m[(0, 1)].abs());
    let inv = adj / det;
    let p = params;
    // A bound on |q̈| over every state with |q| ≤ angle and |q̇| ≤ rate.
    let acc = |angle: f64, rate: f64| {
        let h = dynamics.bias(&ArmState::from_array([0.0, FRAC_PI_2, -rate, -rate]));
        let rhs = TORQUE_LIMIT
            + h.x.abs().max(h.y.abs())
            + angle * p.k1.max(p.k2)
            + rate * p.c1.max(p.c2);
        inv * rhs
    };
    let (dq, dv) = match integrator {
        Integrator::SemiImplicitEuler => {
            let a = acc(v, v);
            ((v + a * dt) * dt, a * dt)
        }
        Integrator::Rk4 => {
            // Stage k: angles within `q_k`, rates within `w_k`, acceleration within `a_k`.
            let a1 = acc(v, v);
            let (q2, w2) = (v + 0.5 * dt * v, v + 0.5 * dt * a1);
            let a2 = acc(q2, w2);
            let (q3, w3) = (v + 0.5 * dt * w2, v + 0.5 * dt * a2);
            let a3 = acc(q3, w3);
            let (q4, w4) = (v + dt * w3, v + dt * a3);
            let a4 = acc(q4, w4);
            let sixth = dt / 6.0;
            (
                sixth * (v + 2.0 * w2 + 2.0 * w3 + w4),
                sixth * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
            )
        }
    };
    let (dq, dv) = (2.0 * dq, 2.0 * dv);
    if !(v + dq <= LARGEST && v + dv <= LARGEST) {
        return Err(EnvError::StepTooLong {
            dt,
            body: *params,
            integrator,
        });
    }
    Ok((dq, dv))
}

/// Whether `s` lies within one step's reach of the allowed box (bounds from
/// [`one_step_reach`]): where a trial's last state can be.
pub fn within_reach(s: &ArmState, (dq, dv): (f64, f64)) -> bool {
    let (lo, hi) = FAILURE_BOX;
    let a = s.to_array();
    a[..2].iter().all(|&x| lo - dq <= x && x <= hi + dq)
        && a[2..].iter().all(|&x| lo - dv <= x && x <= hi + dv)
}
