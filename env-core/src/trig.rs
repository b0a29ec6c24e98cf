//! `sin` and `cos` of the elbow angle, evaluated together with a short dependency chain.
//!
//! The physics step is latency-bound: each step's torque and state feed the next, and the
//! elbow angle's sine and cosine sit on that chain. Within |x| ≤ 1 rad (all states of a
//! trial, which fails at q2 < −0.9 or q2 ≥ 0.7) the Taylor series truncated after x¹⁷ for
//! sin and x¹⁸ for cos is exact to below 10⁻¹⁷, and Estrin's scheme evaluates it in a few
//! parallel fused multiply-adds. Elsewhere the standard library is used.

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
    let s01 = SIN[1].mul_add(y, SIN[0]);
    let s23 = SIN[3].mul_add(y, SIN[2]);
    let s45 = SIN[5].mul_add(y, SIN[4]);
    let s67 = SIN[7].mul_add(y, SIN[6]);
    let s03 = s23.mul_add(y2, s01);
    let s47 = s67.mul_add(y2, s45);
    let s = SIN[8].mul_add(y8, s47.mul_add(y4, s03));
    let c01 = COS[1].mul_add(y, COS[0]);
    let c23 = COS[3].mul_add(y, COS[2]);
    let c45 = COS[5].mul_add(y, COS[4]);
    let c67 = COS[7].mul_add(y, COS[6]);
    let c89 = COS[9].mul_add(y, COS[8]);
    let c03 = c23.mul_add(y2, c01);
    let c47 = c67.mul_add(y2, c45);
    let c = c89.mul_add(y8, c47.mul_add(y4, c03));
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
