//! Equations of motion, M(q)·q̈ + h(q, q̇) + K·q + C·q̇ = τ (SPEC §1, with corrections C1, C2).

use nalgebra::{Matrix2, Vector2};

use crate::error::Result;
use crate::params::ArmParams;
use crate::state::ArmState;
use crate::trig::{self, Powers};

/// The arm's dynamics with the configuration-independent parts of M(q) folded into
/// constants, so that one evaluation costs a few short polynomials in q2² and one division.
///
/// With `a = I1 + M1·lg1² + I2 + M2·(l1² + lg2²)`, `b = M2·l1·lg2` and `d = I2 + M2·lg2²`:
/// `M11 = a + 2·b·cos q2`, `M12 = M21 = d + b·cos q2` (C2: symmetric), `M22 = d`,
/// `h1 = −b·sin q2·(2·q̇1·q̇2 + q̇2²)`, `h2 = b·sin q2·q̇1²`. The springs act on the angles
/// (C1: `K·q`, not `K·q̇`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics {
    /// kg·m².
    a: f64,
    /// kg·m².
    b: f64,
    /// kg·m².
    d: f64,
    /// det M = (a·d − d² − b²) + b²·sin²q2 as a polynomial in y = q2² (kg²·m⁴): the
    /// constant, then b² times the coefficients of (sin q2 / q2)², shifted up one degree.
    det_poly: [f64; 10],
    /// N·m/rad.
    k: Vector2<f64>,
    /// N·m·s/rad.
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
        let b2 = b * b;
        let mut det_poly = [0.0; 10];
        det_poly[0] = a * d - d * d - b2;
        for (c, s) in det_poly[1..].iter_mut().zip(trig::SINC2) {
            *c = b2 * s;
        }
        Ok(Self {
            a,
            b,
            d,
            det_poly,
            k: Vector2::new(p.k1, p.k2),
            c: Vector2::new(p.c1, p.c2),
        })
    }

    /// sin q2 / q2, cos q2 and det M(q2) (kg²·m⁴).
    #[inline(always)]
    fn elbow(&self, q2: f64) -> (f64, f64, f64) {
        if q2.abs() > trig::RANGE {
            let (sin, cos) = q2.sin_cos();
            let b_sin = self.b * sin;
            return (sin / q2, cos, b_sin.mul_add(b_sin, self.det_poly[0]));
        }
        let p = Powers::of(q2);
        (p.sinc(), p.cos(), p.deg9(&self.det_poly))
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

    /// Everything q̈ needs from the state `s`, before the torques are known (see [`Accel`]).
    ///
    /// Written for a short dependency chain (this is the hot path of every trainer): the
    /// elbow's sine, cosine and det M come from polynomials in q2² that share their first
    /// levels, the Coriolis terms fold b·q2 into the rates before the sine is ready, and the
    /// one division waits for det M alone. It agrees with [`Dynamics::mass_matrix`] and
    /// [`Dynamics::bias`] to rounding (tested).
    #[inline(always)]
    pub fn accel(&self, s: &ArmState) -> Accel {
        let (sinc, cos, det) = self.elbow(s.q2);
        // h = −b·sin q2·v with v = (q̇2·(2·q̇1 + q̇2), −q̇1²), and b·sin q2 = sinc·b·q2.
        let bq2 = self.b * s.q2;
        let v1 = s.dq2 * 2.0f64.mul_add(s.dq1, s.dq2);
        let v2 = -(s.dq1 * s.dq1);
        // The torque-free right-hand side e = −(h + K·q + C·q̇).
        let p1 = (-self.k.x).mul_add(s.q1, -(self.c.x * s.dq1));
        let p2 = (-self.k.y).mul_add(s.q2, -(self.c.y * s.dq2));
        Accel {
            m11: (2.0 * self.b).mul_add(cos, self.a),
            m12: self.b.mul_add(cos, self.d),
            m22: self.d,
            e1: sinc.mul_add(bq2 * v1, p1),
            e2: sinc.mul_add(bq2 * v2, p2),
            det,
        }
    }

    /// Joint accelerations q̈ (rad/s²) under torques `tau` (N·m): q̈ = M⁻¹·(τ − h − K·q − C·q̇).
    #[inline(always)]
    pub fn acceleration(&self, s: &ArmState, tau: [f64; 2]) -> Vector2<f64> {
        self.accel(s).acceleration(tau)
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

/// q̈ at one state with the torques still to come: q̈ = adj M·(τ + e) / det M, where
/// e = −(h + K·q + C·q̇) is the torque-free right-hand side (N·m).
///
/// The torque is the last input of a step to be known (a learner picks it from the state
/// the previous step reached), while the division by det M is the longest link of the
/// state's chain: so [`Accel::rates_after`] forms the torque's share adj M·τ apart from the
/// state's and scales it last, and the division runs beside it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accel {
    /// M11 (kg·m²).
    pub m11: f64,
    /// M12 = M21 (kg·m²).
    pub m12: f64,
    /// M22 (kg·m²).
    pub m22: f64,
    /// e1 (N·m).
    pub e1: f64,
    /// e2 (N·m).
    pub e2: f64,
    /// det M (kg²·m⁴).
    pub det: f64,
}

impl Accel {
    /// adj M·x for a vector `x` (N·m); in kg·m²·N·m.
    #[inline(always)]
    fn adj(&self, x: [f64; 2]) -> [f64; 2] {
        [
            self.m22.mul_add(x[0], -(self.m12 * x[1])),
            self.m11.mul_add(x[1], -(self.m12 * x[0])),
        ]
    }

    /// q̈ (rad/s²) under torques `tau` (N·m).
    #[inline(always)]
    pub fn acceleration(&self, tau: [f64; 2]) -> Vector2<f64> {
        let [w1, w2] = self.adj([tau[0] + self.e1, tau[1] + self.e2]);
        Vector2::new(w1 / self.det, w2 / self.det)
    }

    /// The rates (rad/s) after `dt` seconds of constant acceleration under `tau`:
    /// q̇ + (adj M·e + adj M·τ)·(dt / det M).
    ///
    /// The torque enters last in the 2×2 product, onto the state's share adj M·e, and the
    /// sum is scaled once: what waits for the torque is two fused multiply-adds per joint,
    /// and what waits for the division is one.
    #[inline(always)]
    pub fn rates_after(&self, dq: [f64; 2], tau: [f64; 2], dt: f64) -> [f64; 2] {
        let scale = dt / self.det;
        let [w1, w2] = self.adj([self.e1, self.e2]);
        let t1 = self.m22.mul_add(tau[0], (-self.m12).mul_add(tau[1], w1));
        let t2 = self.m11.mul_add(tau[1], (-self.m12).mul_add(tau[0], w2));
        [scale.mul_add(t1, dq[0]), scale.mul_add(t2, dq[1])]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_determinants_polynomial_agrees_with_the_library_sine() {
        // det M = d0 + (b·sin q2)², with the C library's sine, against the polynomial in q2².
        let d = Dynamics::new(&ArmParams::default()).unwrap();
        let (d0, b) = (d.det_poly[0], d.b);
        let mut worst = 0.0f64;
        for i in -100_000..=100_000 {
            let q2 = f64::from(i) * (trig::RANGE / 100_000.0);
            let b_sin = b * q2.sin();
            let exact = b_sin.mul_add(b_sin, d0);
            worst = worst.max((d.elbow(q2).2 - exact).abs() / exact);
        }
        assert!(worst <= 3.0 * f64::EPSILON, "relative error {worst}");
    }
}
