//! Equations of motion, M(q)·q̈ + h(q, q̇) + K·q + C·q̇ = τ (docs/MODEL.md: the spring acts on q, M symmetric).

use nalgebra::{Matrix2, Vector2};

use crate::error::Result;
use crate::lanes::{F64x4, Real};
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
pub struct Dynamics<R = f64> {
    /// kg·m².
    a: R,
    /// kg·m².
    b: R,
    /// kg·m².
    d: R,
    /// det M at q2 = 0, a·d − d² − b² (kg²·m⁴); det M = d0 + b²·sin²q2.
    d0: R,
    /// b² (kg²·m⁴).
    b2: R,
    /// Springs k1, k2 (N·m/rad).
    k: [R; 2],
    /// Dampers c1, c2 (N·m·s/rad).
    c: [R; 2],
}

impl<R: Real> Dynamics<R> {
    /// [`Dynamics::elbow`] by the polynomials, for |q2| ≤ [`trig::RANGE`].
    ///
    /// det M = d0 + b²·sin²q2 is formed from the versine v = 1 − cos q2 as
    /// d0 + b²·v·(2 − v): every term is positive, so nothing cancels however small d0 is
    /// against b² (a light upper link with a heavy forearm), and det M waits for one
    /// polynomial of degree 7 in q2² and two operations.
    #[inline(always)]
    fn elbow_near(&self, q2: R) -> (R, R, R) {
        let p = Powers::of(q2);
        let vers = p.versine();
        let det = (self.b2 * vers).mul_add(R::splat(2.0) - vers, self.d0);
        (p.sinc(), R::splat(1.0) - vers, det)
    }

    /// [`Dynamics::accel`] of the state `[q1, q2, q̇1, q̇2]` whose elbow terms
    /// (sin q2 / q2, cos q2, det M) are `elbow`.
    #[inline(always)]
    fn accel_with(&self, s: [R; 4], elbow: (R, R, R)) -> Accel<R> {
        let [q1, q2, dq1, dq2] = s;
        let (sinc, cos, det) = elbow;
        // h = −b·sin q2·v with v = (q̇2·(2·q̇1 + q̇2), −q̇1²), and b·sin q2 = sinc·b·q2.
        let bq2 = self.b * q2;
        let v1 = dq2 * R::splat(2.0).mul_add(dq1, dq2);
        let v2 = -(dq1 * dq1);
        // The torque-free right-hand side e = −(h + K·q + C·q̇).
        let p1 = (-self.k[0]).mul_add(q1, -(self.c[0] * dq1));
        let p2 = (-self.k[1]).mul_add(q2, -(self.c[1] * dq2));
        Accel {
            m11: (R::splat(2.0) * self.b).mul_add(cos, self.a),
            m12: self.b.mul_add(cos, self.d),
            m22: self.d,
            e1: sinc.mul_add(bq2 * v1, p1),
            e2: sinc.mul_add(bq2 * v2, p2),
            det,
        }
    }
}

impl Dynamics<F64x4> {
    /// The dynamics of four bodies, one in each lane.
    pub fn lanes(bodies: &[Dynamics; 4]) -> Self {
        let lane = |f: fn(&Dynamics) -> f64| F64x4(bodies.each_ref().map(f));
        Self {
            a: lane(|d| d.a),
            b: lane(|d| d.b),
            d: lane(|d| d.d),
            d0: lane(|d| d.d0),
            b2: lane(|d| d.b2),
            k: [lane(|d| d.k[0]), lane(|d| d.k[1])],
            c: [lane(|d| d.c[0]), lane(|d| d.c[1])],
        }
    }

    /// Puts `body` in lane `i`.
    pub fn set_lane(&mut self, i: usize, body: &Dynamics) {
        let mut each: [Dynamics; 4] = std::array::from_fn(|j| self.lane(j));
        each[i] = *body;
        *self = Self::lanes(&each);
    }

    /// The body of lane `i`.
    pub fn lane(&self, i: usize) -> Dynamics {
        Dynamics {
            a: self.a.0[i],
            b: self.b.0[i],
            d: self.d.0[i],
            d0: self.d0.0[i],
            b2: self.b2.0[i],
            k: [self.k[0].0[i], self.k[1].0[i]],
            c: [self.c[0].0[i], self.c[1].0[i]],
        }
    }

    /// [`Dynamics::accel`] of four arms, the state's variables `[q1, q2, q̇1, q̇2]` each
    /// holding the four arms' values: each lane gives exactly what its arm's own
    /// [`Dynamics::accel`] gives, a lane beyond the polynomials' range included.
    #[inline(always)]
    pub fn accel_lanes(&self, s: [F64x4; 4]) -> Accel<F64x4> {
        let q2 = s[1];
        let (mut sinc, mut cos, mut det) = self.elbow_near(q2);
        if q2.any_beyond(trig::RANGE) {
            for i in 0..4 {
                (sinc.0[i], cos.0[i], det.0[i]) = self.lane(i).elbow(q2.0[i]);
            }
        }
        self.accel_with(s, (sinc, cos, det))
    }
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
        Ok(Self {
            a,
            b,
            d,
            d0: a * d - d * d - b2,
            b2,
            k: [p.k1, p.k2],
            c: [p.c1, p.c2],
        })
    }

    /// sin q2 / q2, cos q2 and det M(q2) (kg²·m⁴): the polynomials within their range
    /// (see [`Dynamics::elbow_near`]), the C library's sine and cosine outside it.
    #[inline(always)]
    fn elbow(&self, q2: f64) -> (f64, f64, f64) {
        if q2.abs() > trig::RANGE {
            let (sin, cos) = q2.sin_cos();
            let b_sin = self.b * sin;
            return (sin / q2, cos, b_sin.mul_add(b_sin, self.d0));
        }
        self.elbow_near(q2)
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
        self.accel_with(s.to_array(), self.elbow(s.q2))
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
            - Vector2::from(self.k).component_mul(&Vector2::new(s.q1, s.q2))
            - Vector2::from(self.c).component_mul(&Vector2::new(s.dq1, s.dq2));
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
        self.kinetic_energy(s) + 0.5 * q.dot(&Vector2::from(self.k).component_mul(&q))
    }
}

/// q̈ at one state with the torques still to come: q̈ = adj M·(τ + e) / det M, where
/// e = −(h + K·q + C·q̇) is the torque-free right-hand side (N·m).
///
/// The division by det M is the longest link of the state's chain, and it needs nothing of
/// the torque: it runs beside the 2×2 product, and [`Accel::advance`] applies its result
/// last.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accel<R = f64> {
    /// M11 (kg·m²).
    pub m11: R,
    /// M12 = M21 (kg·m²).
    pub m12: R,
    /// M22 (kg·m²).
    pub m22: R,
    /// e1 (N·m).
    pub e1: R,
    /// e2 (N·m).
    pub e2: R,
    /// det M (kg²·m⁴).
    pub det: R,
}

impl<R: Real> Accel<R> {
    /// adj M·x for a vector `x` (N·m); in kg·m²·N·m.
    #[inline(always)]
    fn adj(&self, x: [R; 2]) -> [R; 2] {
        [
            self.m22.mul_add(x[0], -(self.m12 * x[1])),
            self.m11.mul_add(x[1], -(self.m12 * x[0])),
        ]
    }

    /// [`Accel::advance`] on the state `[q1, q2, q̇1, q̇2]`, returned the same way.
    ///
    /// The elbow's new angle and rate pass through [`Real::opaque`], so that the compiler
    /// keeps the two joints' updates apart rather than packing them into one vector (which
    /// puts lane shuffles on a single arm's chain); four arms in lanes are already packed.
    #[inline(always)]
    pub fn advance_parts(&self, s: [R; 4], tau: [R; 2], dt: R) -> [R; 4] {
        let [q1, q2, dq1, dq2] = s;
        let scale2 = (dt * dt) / self.det;
        let scale = dt / self.det;
        let [t1, t2] = self.adj([self.e1 + tau[0], self.e2 + tau[1]]);
        [
            scale2.mul_add(t1, dq1.mul_add(dt, q1)),
            scale2.mul_add(t2, dq2.mul_add(dt, q2)).opaque(),
            scale.mul_add(t1, dq1),
            scale.mul_add(t2, dq2).opaque(),
        ]
    }
}

impl Accel {
    /// q̈ (rad/s²) under torques `tau` (N·m).
    #[inline(always)]
    pub fn acceleration(&self, tau: [f64; 2]) -> Vector2<f64> {
        let [w1, w2] = self.adj([tau[0] + self.e1, tau[1] + self.e2]);
        Vector2::new(w1 / self.det, w2 / self.det)
    }

    /// The state `dt` seconds after `s` under torques `tau` (N·m) by semi-implicit Euler,
    /// q̇' = q̇ + q̈·dt and q' = q + q̇'·dt, computed as
    /// q̇' = q̇ + t·(dt / det M) and q' = (q + q̇·dt) + t·(dt² / det M) with
    /// t = adj M·(τ + e).
    ///
    /// The new angles wait for one fused multiply-add after their division, not for the new
    /// rates as well; the two divisions by det M run side by side.
    #[inline(always)]
    pub fn advance(&self, s: &ArmState, tau: [f64; 2], dt: f64) -> ArmState {
        ArmState::from_array(self.advance_parts(s.to_array(), tau, dt))
    }
}

/// `x` unchanged, but opaque to the optimiser.
///
/// LLVM's SLP vectoriser would pack the two joints' updates into the lanes of one vector,
/// which suits the batch kernel's many arms but puts lane shuffles on a single arm's chain:
/// the elbow angle must leave its lane for the next step's polynomials. Passing the elbow's
/// new angle and rate through here keeps the joints apart; it emits no instruction.
#[inline(always)]
pub(crate) fn opaque(x: f64) -> f64 {
    #[cfg(target_arch = "x86_64")]
    #[allow(unsafe_code)]
    {
        let mut x = x;
        // SAFETY: the template is empty (a comment): it reads and writes `x` in place in a
        // vector register and touches no memory, stack or flags.
        unsafe {
            core::arch::asm!(
                "/* {0} */",
                inout(xmm_reg) x,
                options(pure, nomem, nostack, preserves_flags)
            );
        }
        x
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_determinants_polynomial_agrees_with_the_library_sine() {
        // det M = d0 + (b·sin q2)², with the C library's sine, against the polynomial in q2².
        // The paper's arm, and one with a light upper link and a heavy forearm, for which
        // det M at q2 = 0 is far below b² (a form with cos² would cancel there).
        let heavy_forearm = ArmParams {
            m1: 0.05,
            i1: 1e-5,
            m2: 5.0,
            i2: 1e-4,
            ..ArmParams::default()
        };
        // The reference rounds too (b·sin and its square), which is most of the heavy
        // forearm's error; the paper's arm keeps the old bound.
        for (body, bound) in [(ArmParams::default(), 3.0), (heavy_forearm, 4.0)] {
            let d = Dynamics::new(&body).unwrap();
            let mut worst = 0.0f64;
            for i in -100_000..=100_000 {
                let q2 = f64::from(i) * (trig::RANGE / 100_000.0);
                let b_sin = d.b * q2.sin();
                let exact = b_sin.mul_add(b_sin, d.d0);
                worst = worst.max((d.elbow(q2).2 - exact).abs() / exact);
            }
            assert!(worst <= bound * f64::EPSILON, "relative error {worst}");
        }
    }
}
