//! The elbow's trigonometry as short polynomials in y = q2², evaluated with a short
//! dependency chain.
//!
//! The physics step is latency-bound: each step's state feeds the next, and the elbow angle
//! q2 reaches the next q2 through its sine, its cosine and det M(q2). Each of the three is an
//! even function of q2 once the sine is divided by q2, so each is a polynomial in y = q2².
//! Over |q2| ≤ [`RANGE`] (every state a trial steps from: failure ends a trial at q2 < −0.9
//! or q2 ≥ 0.7) the polynomials below are Chebyshev interpolants of degree 7, 7 and 8 in y,
//! correct to about one unit in the last place. Estrin's scheme evaluates one from y, y² and
//! y⁴ in three or four levels of fused multiply-adds. Outside the range the standard library
//! is used.
//!
//! The coefficients were computed in 60-digit arithmetic (interpolation at the Chebyshev
//! nodes of [0, 1]) and rounded to `f64`; the tests bound the error against the standard
//! library.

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

/// cos x ≈ Σ COS[k]·y^k.
const COS: [f64; 8] = [
    1.0,
    -0.49999999999999983,
    0.0416666666666628,
    -0.0013888888888579183,
    2.4801587179865645e-05,
    -2.7557293238470703e-07,
    2.087368217362566e-09,
    -1.128104316059591e-11,
];

/// (sin x / x)² ≈ Σ SINC2[k]·y^k, so that sin²x = y·Σ SINC2[k]·y^k.
pub const SINC2: [f64; 9] = [
    1.0,
    -0.3333333333333331,
    0.04444444444443761,
    -0.0031746031745329825,
    0.00014109347406551404,
    -4.275558785997384e-06,
    9.396657064178335e-08,
    -1.5643748970190362e-09,
    1.952438369144257e-11,
];

/// y, y² and y⁴ for one angle x: the shared first levels of every polynomial.
#[derive(Debug, Clone, Copy)]
pub struct Powers {
    y: f64,
    y2: f64,
    y4: f64,
}

impl Powers {
    /// The powers of y = x².
    #[inline(always)]
    pub fn of(x: f64) -> Self {
        let y = x * x;
        let y2 = y * y;
        Self { y, y2, y4: y2 * y2 }
    }

    /// Σ c[k]·y^k for degree 7: three levels of fused multiply-adds after y.
    #[inline(always)]
    pub fn deg7(&self, c: &[f64; 8]) -> f64 {
        let Self { y, y2, y4 } = *self;
        let p03 = c[3].mul_add(y, c[2]).mul_add(y2, c[1].mul_add(y, c[0]));
        let p47 = c[7].mul_add(y, c[6]).mul_add(y2, c[5].mul_add(y, c[4]));
        p47.mul_add(y4, p03)
    }

    /// Σ c[k]·y^k for degree 9: four levels after y.
    #[inline(always)]
    pub fn deg9(&self, c: &[f64; 10]) -> f64 {
        let Self { y, y2, y4 } = *self;
        let p03 = c[3].mul_add(y, c[2]).mul_add(y2, c[1].mul_add(y, c[0]));
        let p47 = c[7].mul_add(y, c[6]).mul_add(y2, c[5].mul_add(y, c[4]));
        let p89 = c[9].mul_add(y, c[8]);
        p89.mul_add(y4, p47).mul_add(y4, p03)
    }

    /// sin x / x.
    #[inline(always)]
    pub fn sinc(&self) -> f64 {
        self.deg7(&SINC)
    }

    /// cos x.
    #[inline(always)]
    pub fn cos(&self) -> f64 {
        self.deg7(&COS)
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
    fn sine_and_cosine_agree_with_the_standard_library() {
        let sin = worst(|p| p.sinc(), |x| if x == 0.0 { 1.0 } else { x.sin() / x });
        let cos = worst(|p| p.cos(), f64::cos);
        assert!(sin <= 3.0 * f64::EPSILON, "sin x / x error {sin}");
        assert!(cos <= 3.0 * f64::EPSILON, "cos x error {cos}");
        assert_eq!((Powers::of(0.0).sinc(), Powers::of(0.0).cos()), (1.0, 1.0));
    }

    #[test]
    fn the_squared_sine_agrees_with_the_standard_library() {
        let mut c = [0.0; 10];
        c[..9].copy_from_slice(&SINC2);
        let sin2 = worst(
            |p| p.deg9(&c),
            |x| if x == 0.0 { 1.0 } else { (x.sin() / x).powi(2) },
        );
        assert!(sin2 <= 3.0 * f64::EPSILON, "(sin x / x)² error {sin2}");
    }
}
