//! `sin` and `cos` of the elbow angle, evaluated together with a short dependency chain.
//!
//! The physics step is latency-bound: each step's torque and state feed the next, and the
//! elbow angle's sine and cosine sit on that chain. Within |x| ≤ 1 rad (all states of a
//! trial, which fails at q2 < −0.9 or q2 ≥ 0.7) the Taylor series truncated after x¹⁷ for
//! sin and x¹⁸ for cos is exact to below 10⁻¹⁷, and Estrin's scheme evaluates it in a few
//! parallel multiply-adds. Elsewhere the standard library is used.

/// 1/(2k+1)! with alternating signs, k = 0..=8.
const SIN: [f64; 9] = [
    1.0,
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
];

/// 1/(2k)! with alternating signs, k = 0..=9.
const COS: [f64; 10] = [
    1.0,
    -1.0 / 2.0,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
    -1.0 / 6_402_373_705_728_000.0,
];

/// `(sin x, cos x)`, agreeing with the standard library to within a few units in the last
/// place.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > 1.0 {
        return x.sin_cos();
    }
    let y = x * x;
    let y2 = y * y;
    let y4 = y2 * y2;
    let y8 = y4 * y4;
    let s01 = SIN[0] + SIN[1] * y;
    let s23 = SIN[2] + SIN[3] * y;
    let s45 = SIN[4] + SIN[5] * y;
    let s67 = SIN[6] + SIN[7] * y;
    let s03 = s01 + s23 * y2;
    let s47 = s45 + s67 * y2;
    let s = (s03 + s47 * y4) + SIN[8] * y8;
    let c01 = COS[0] + COS[1] * y;
    let c23 = COS[2] + COS[3] * y;
    let c45 = COS[4] + COS[5] * y;
    let c67 = COS[6] + COS[7] * y;
    let c89 = COS[8] + COS[9] * y;
    let c03 = c01 + c23 * y2;
    let c47 = c45 + c67 * y2;
    let c = (c03 + c47 * y4) + c89 * y8;
    (x * s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_the_standard_library() {
        let mut worst = (0.0f64, 0.0f64);
        for i in -200_000..=200_000 {
            let x = f64::from(i) * 1.2e-5;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst.0 = worst.0.max((s - s0).abs());
            worst.1 = worst.1.max((c - c0).abs());
        }
        assert!(worst.0 <= 3.0 * f64::EPSILON, "sin error {}", worst.0);
        assert!(worst.1 <= 3.0 * f64::EPSILON, "cos error {}", worst.1);
        assert_eq!(sin_cos(3.0), 3.0f64.sin_cos());
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }
}
