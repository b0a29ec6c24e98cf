//! Equations of motion, M(q)·q̈ + h(q, q̇) + K·q + C·q̇ = τ (SPEC §1, with corrections C1, C2).

use nalgebra::{Matrix2, Vector2};

use crate::error::Result;
use crate::params::ArmParams;
use crate::state::ArmState;

/// The arm's dynamics with the configuration-independent parts of M(q) folded into three
/// constants, so that one evaluation costs one `sin_cos` and a handful of flops.
///
/// With `a = I1 + M1·lg1² + I2 + M2·(l1² + lg2²)`, `b = M2·l1·lg2` and `d = I2 + M2·lg2²`:
/// `M11 = a + 2·b·cos q2`, `M12 = M21 = d + b·cos q2` (C2: symmetric), `M22 = d`,
/// `h1 = −b·sin q2·(2·q̇1·q̇2 + q̇2²)`, `h2 = b·sin q2·q̇1²`. The springs act on the angles
/// (C1: `K·q`, not `K·q̇`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics {
    a: f64,
    b: f64,
    d: f64,
    /// det M = (a·d − d²) − b²·cos²q2: its two constants.
    det0: f64,
    b2: f64,
    k: Vector2<f64>,
    c: Vector2<f64>,
}

impl Dynamics {
    /// Validates `params` and precomputes the constants.
    pub fn new(params: &ArmParams) -> Result<Self> {
        params.validate()?;
        let p = params;
        let a = p.i1 + p.m1 * p.lg1 * p.lg1 + p.i2 + p.m2 * (p.l1 * p.l1 + p.lg2 * p.lg2);
        let b = p.m2 * p.l1 * p.lg2;
        let d = p.i2 + p.m2 * p.lg2 * p.lg2;
        Ok(Self {
            a,
            b,
            d,
            det0: a * d - d * d,
            b2: b * b,
            k: Vector2::new(p.k1, p.k2),
            c: Vector2::new(p.c1, p.c2),
        })
    }

    /// The inertia matrix M(q) (kg·m²); it depends on the elbow angle `q2` (rad) only.
    #[inline]
    pub fn mass_matrix(&self, q2: f64) -> Matrix2<f64> {
        let cos_q2 = q2.cos();
        let m12 = self.d + self.b * cos_q2;
        Matrix2::new(self.a + 2.0 * self.b * cos_q2, m12, m12, self.d)
    }

    /// Coriolis and centrifugal torques h(q, q̇) (N·m).
    #[inline]
    pub fn bias(&self, s: &ArmState) -> Vector2<f64> {
        let bs = self.b * s.q2.sin();
        Vector2::new(
            -bs * (2.0 * s.dq1 * s.dq2 + s.dq2 * s.dq2),
            bs * s.dq1 * s.dq1,
        )
    }

    /// The accelerations at state `s` as an affine map of the torques: q̈ = M⁻¹·τ + f with
    /// f = −M⁻¹·(h + K·q + C·q̇). Everything here depends on the state only, so a caller
    /// can compute it before it knows the torques (see [`Affine`]).
    ///
    /// Written for a short dependency chain (this is the hot path of every trainer): the
    /// closed-form inverse of the symmetric 2×2 M, its determinant as `(a·d − d²) − b²·cos²q2`
    /// and fused multiply-adds. It agrees with [`Dynamics::mass_matrix`] and
    /// [`Dynamics::bias`] to rounding (tested).
    #[inline(always)]
    pub fn affine(&self, s: &ArmState) -> Affine {
        let (sin_q2, cos_q2) = crate::trig::sin_cos(s.q2);
        let m11 = (2.0 * self.b).mul_add(cos_q2, self.a);
        let m12 = self.b.mul_add(cos_q2, self.d);
        let m22 = self.d;
        // det M > 0 for any physical arm (M is positive definite): no check needed.
        let det = (-self.b2).mul_add(cos_q2 * cos_q2, self.det0);
        let inv = 1.0 / det;
        let bs = self.b * sin_q2;
        // h1 = −b·sin q2·q̇2·(2·q̇1 + q̇2), h2 = b·sin q2·q̇1².
        let h1 = -bs * (s.dq2 * 2.0f64.mul_add(s.dq1, s.dq2));
        let h2 = bs * s.dq1 * s.dq1;
        // The torque-free right-hand side, −(h + K·q + C·q̇).
        let e1 = (-self.k.x).mul_add(s.q1, (-self.c.x).mul_add(s.dq1, -h1));
        let e2 = (-self.k.y).mul_add(s.q2, (-self.c.y).mul_add(s.dq2, -h2));
        let (g11, g12, g22) = (m22 * inv, -m12 * inv, m11 * inv);
        Affine {
            g11,
            g12,
            g22,
            f1: g11.mul_add(e1, g12 * e2),
            f2: g12.mul_add(e1, g22 * e2),
        }
    }

    /// Joint accelerations q̈ (rad/s²) under torques `tau` (N·m): q̈ = M⁻¹·(τ − h − K·q − C·q̇).
    #[inline(always)]
    pub fn acceleration(&self, s: &ArmState, tau: [f64; 2]) -> Vector2<f64> {
        self.affine(s).acceleration(tau)
    }

    /// q̈ by the textbook route: M(q) and h(q, q̇) as matrices, then a linear solve. Slower;
    /// kept as the reference [`Dynamics::acceleration`] is tested against.
    pub fn acceleration_reference(&self, s: &ArmState, tau: [f64; 2]) -> Vector2<f64> {
        let m = self.mass_matrix(s.q2);
        let rhs = Vector2::from(tau)
            - self.bias(s)
            - self.k.component_mul(&Vector2::new(s.q1, s.q2))
            - self.c.component_mul(&Vector2::new(s.dq1, s.dq2));
        m.lu().solve(&rhs).unwrap_or_else(Vector2::zeros)
    }

    /// Kinetic energy ½·q̇ᵀ·M(q)·q̇ (J).
    pub fn kinetic_energy(&self, s: &ArmState) -> f64 {
        let dq = Vector2::new(s.dq1, s.dq2);
        0.5 * dq.dot(&(self.mass_matrix(s.q2) * dq))
    }

    /// Kinetic plus spring energy, ½·q̇ᵀ·M·q̇ + ½·k1·q1² + ½·k2·q2² (J).
    pub fn energy(&self, s: &ArmState) -> f64 {
        let q = Vector2::new(s.q1, s.q2);
        self.kinetic_energy(s) + 0.5 * q.dot(&self.k.component_mul(&q))
    }
}

/// q̈ = G·τ + f at one state: G = M⁻¹ (symmetric; in 1/(kg·m²)) and the torque-free
/// acceleration f (rad/s²).
///
/// The torque is the last input of a step to be known (a learner picks it from the state
/// the previous step reached), so the integrator applies it last: the work that waits for
/// it is two fused multiply-adds per joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Affine {
    /// G11 = M22 / det M.
    pub g11: f64,
    /// G12 = G21 = −M12 / det M.
    pub g12: f64,
    /// G22 = M11 / det M.
    pub g22: f64,
    /// f1 (rad/s²).
    pub f1: f64,
    /// f2 (rad/s²).
    pub f2: f64,
}

impl Affine {
    /// q̈ (rad/s²) under torques `tau` (N·m).
    #[inline(always)]
    pub fn acceleration(&self, tau: [f64; 2]) -> Vector2<f64> {
        Vector2::new(
            self.g11.mul_add(tau[0], self.g12.mul_add(tau[1], self.f1)),
            self.g12.mul_add(tau[0], self.g22.mul_add(tau[1], self.f2)),
        )
    }

    /// The rates after `dt` seconds of constant acceleration under `tau`:
    /// q̇ + (G·τ + f)·dt, with `dt` folded into G and f before the torques are used.
    #[inline(always)]
    pub fn rates_after(&self, dq: [f64; 2], tau: [f64; 2], dt: f64) -> [f64; 2] {
        let base1 = self.f1.mul_add(dt, dq[0]);
        let base2 = self.f2.mul_add(dt, dq[1]);
        let (g11, g12, g22) = (self.g11 * dt, self.g12 * dt, self.g22 * dt);
        [
            g11.mul_add(tau[0], g12.mul_add(tau[1], base1)),
            g12.mul_add(tau[0], g22.mul_add(tau[1], base2)),
        ]
    }
}
