//! The elbow's trigonometry as short polynomials in y = q2², evaluated with a short
//! dependency chain.
//!
//! The physics step is latency-bound: each step's state feeds the next, and the elbow angle
//! q2 reaches the next q2 through its sine, its cosine and det M(q2). The sine divided by q2
//! and the versine 1 − cos q2 (which gives the cosine and det M) are even functions of q2,
//! so each is a polynomial in y = q2². Over |q2| ≤ [`RANGE`] (every state a trial steps
//! from: failure ends a trial at q2 < −0.9 or q2 ≥ 0.7) the polynomials below are Chebyshev
//! interpolants of degree 7 in y (the versine's: y times degree 6, interpolated relative to
//! itself), correct to about one unit in the last place. Estrin's scheme evaluates one from
//! y, y² and y⁴ in three levels of fused multiply-adds. Outside the range the standard
//! library is used.
//!
//! The coefficients were computed in 60-digit arithmetic (interpolation at the Chebyshev
//! nodes of [0, 1]) and rounded to `f64`; the tests bound the error against the standard
//! library.

use crate::lanes::Real;

/// The polynomials hold for |q2| ≤ `RANGE` (rad).
pub const RANGE: f64 = 1.0;

/// sin x / x ≈ Σ SINC[k]·y^k.
const SINC: [f64; 8] = [
    1.0,
    -0.16666666666666666,
    0.008333333333333106,
    -0.0001984126984108742,
    2.7557319152292533e-06,
    -2.5052093081256153e-08,
    1.605723315933452e-10,
    -7.535482987408254e-13,
];

/// (1 − cos x) / x² ≈ Σ VERS[k]·y^k (degree 6; interpolated relative to itself).
const VERS: [f64; 7] = [
    0.5,
    -0.0416666666666661,
    0.0013888888888798428,
    -2.4801587247292686e-05,
    2.755730370192223e-07,
    -2.0874477943664777e-09,
    1.1304620460700782e-11,
];

/// y, y² and y⁴ for one angle x: the shared first levels of every polynomial.
#[derive(Debug, Clone, Copy)]
pub struct Powers<R = f64> {
    y: R,
    y2: R,
    y4: R,
}

impl<R: Real> Powers<R> {
    /// The powers of y = x².
    #[inline(always)]
    pub fn of(x: R) -> Self {
        let y = x * x;
        let y2 = y * y;
        Self { y, y2, y4: y2 * y2 }
    }

    /// Σ c[k]·y^k for degree 7: three levels of fused multiply-adds after y.
    #[inline(always)]
    pub fn deg7(&self, c: &[f64; 8]) -> R {
        let Self { y, y2, y4 } = *self;
        let c = c.map(R::splat);
        let p03 = c[3].mul_add(y, c[2]).mul_add(y2, c[1].mul_add(y, c[0]));
        let p47 = c[7].mul_add(y, c[6]).mul_add(y2, c[5].mul_add(y, c[4]));
        p47.mul_add(y4, p03)
    }

    /// sin x / x.
    #[inline(always)]
    pub fn sinc(&self) -> R {
        self.deg7(&SINC)
    }

    /// 1 − cos x = y·Σ VERS[k]·y^k, accurate relative to itself as x → 0 (no cancellation
    /// against 1): three levels of fused multiply-adds after y, as for the sine.
    #[inline(always)]
    pub fn versine(&self) -> R {
        let Self { y, y2, y4 } = *self;
        let c = VERS.map(R::splat);
        let p03 = c[2].mul_add(y, c[1]).mul_add(y2, c[0] * y);
        let p47 = c[6].mul_add(y, c[5]).mul_add(y2, c[4].mul_add(y, c[3]));
        p47.mul_add(y4, p03)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Largest |polynomial − reference| over x in [−RANGE, RANGE], relative to `scale(x)`.
    fn worst(poly: impl Fn(&Powers) -> f64, exact: impl Fn(f64) -> f64) -> f64 {
        let mut worst = 0.0f64;
        for i in -200_000..=200_000 {
            let x = f64::from(i) * (RANGE / 200_000.0);
            let (p, e) = (poly(&Powers::of(x)), exact(x));
            worst = worst.max((p - e).abs() / e.abs());
        }
        worst
    }

    #[test]
    fn the_sine_agrees_with_the_standard_library() {
        let sin = worst(|p| p.sinc(), |x| if x == 0.0 { 1.0 } else { x.sin() / x });
        assert!(sin <= 3.0 * f64::EPSILON, "sin x / x error {sin}");
        assert_eq!(Powers::of(0.0).sinc(), 1.0);
    }

    #[test]
    fn the_versine_agrees_with_the_standard_library() {
        // 1 − cos x = 2·sin²(x/2), without cancellation, relative to itself.
        // At x = 0 both are 0 and the ratio is NaN, which `f64::max` passes over.
        let vers = worst(|p| p.versine(), |x| 2.0 * (x / 2.0).sin().powi(2));
        assert!(vers <= 3.0 * f64::EPSILON, "1 − cos x error {vers}");
        assert_eq!(Powers::of(0.0).versine(), 0.0);
        // The cosine the dynamics use, 1 − versine.
        let cos = worst(|p| 1.0 - p.versine(), f64::cos);
        assert!(cos <= 3.0 * f64::EPSILON, "cos x error {cos}");
        assert_eq!(1.0 - Powers::of(0.0).versine(), 1.0);
    }
}
