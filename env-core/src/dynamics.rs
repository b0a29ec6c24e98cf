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

    /// Joint accelerations q̈ (rad/s²) under torques `tau` (N·m): q̈ = M⁻¹·(τ − h − K·q − C·q̇).
    ///
    /// Written for a short dependency chain (this is the hot path of every trainer): the
    /// closed-form inverse of the symmetric 2×2 M, its determinant as `(a·d − d²) − b²·cos²q2`
    /// and fused multiply-adds. It agrees with [`Dynamics::mass_matrix`] and
    /// [`Dynamics::bias`] to rounding (tested).
    #[inline(always)]
    pub fn acceleration(&self, s: &ArmState, tau: [f64; 2]) -> Vector2<f64> {
        let (sin_q2, cos_q2) = crate::trig::sin_cos(s.q2);
        let m11 = (2.0 * self.b).mul_add(cos_q2, self.a);
        let m12 = self.b.mul_add(cos_q2, self.d);
        let m22 = self.d;
        // det M > 0 for any physical arm (M is positive definite): no check needed.
        let det = (-self.b2).mul_add(cos_q2 * cos_q2, self.det0);
        let bs = self.b * sin_q2;
        // h1 = −b·sin q2·q̇2·(2·q̇1 + q̇2), h2 = b·sin q2·q̇1².
        let h1 = -bs * (s.dq2 * 2.0f64.mul_add(s.dq1, s.dq2));
        let h2 = bs * s.dq1 * s.dq1;
        let r1 = (-self.k.x).mul_add(s.q1, (-self.c.x).mul_add(s.dq1, tau[0] - h1));
        let r2 = (-self.k.y).mul_add(s.q2, (-self.c.y).mul_add(s.dq2, tau[1] - h2));
        let inv = 1.0 / det;
        Vector2::new(
            m22.mul_add(r1, -(m12 * r2)) * inv,
            m11.mul_add(r2, -(m12 * r1)) * inv,
        )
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
