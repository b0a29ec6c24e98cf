//! The wide reductions of the Q-table: the maximum of a run of values but one, and the
//! mask of the values equal to a given one. With AVX2 where the build targets it (this workspace builds for
//! x86-64-v3), in plain code elsewhere; the tests hold the two to the same answers.
//!
//! Lengths are fixed multiples of 4 and masks have one bit per value, so at most 64 values. The
//! values are never NaN, and +0 and −0 compare equal in both versions.

/// The largest value of `x` other than `x[skip]` (−∞ if there is none).
#[inline(always)]
pub fn max_except<const N: usize>(x: &[f64; N], skip: usize) -> f64 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        avx2::max_except(x, skip)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        portable::max_except(x, skip)
    }
}

/// Bit `i` set where `x[i] == v`.
#[inline(always)]
pub fn equal_bits<const N: usize>(x: &[f64; N], v: f64) -> u64 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        avx2::equal_bits(x, v)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        portable::equal_bits(x, v)
    }
}

/// The position of the `r`-th (0-based) set bit of `mask`; `r` is below its number of
/// set bits. With BMI2 one deposit, without a loop whose length depends on `r` (a
/// uniformly drawn tie, so a branch no predictor learns).
#[inline(always)]
pub fn nth_set_bit(mask: u64, r: u32) -> u32 {
    debug_assert!(r < mask.count_ones());
    #[cfg(all(target_arch = "x86_64", target_feature = "bmi2"))]
    {
        bmi2::nth_set_bit(mask, r)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "bmi2")))]
    {
        portable::nth_set_bit(mask, r)
    }
}

#[cfg(all(target_arch = "x86_64", target_feature = "bmi2"))]
#[allow(unsafe_code)]
mod bmi2 {
    #[inline(always)]
    pub fn nth_set_bit(mask: u64, r: u32) -> u32 {
        // SAFETY: BMI2 is enabled for the whole build (see the module's cfg).
        unsafe { std::arch::x86_64::_pdep_u64(1u64 << r, mask).trailing_zeros() }
    }
}

#[cfg_attr(
    all(target_arch = "x86_64", target_feature = "avx2", not(test)),
    allow(dead_code)
)]
mod portable {
    pub fn nth_set_bit(mut mask: u64, r: u32) -> u32 {
        for _ in 0..r {
            mask &= mask - 1;
        }
        mask.trailing_zeros()
    }

    pub fn max_except<const N: usize>(x: &[f64; N], skip: usize) -> f64 {
        x.iter()
            .enumerate()
            .filter(|&(i, _)| i != skip)
            .fold(f64::NEG_INFINITY, |m, (_, &v)| if v > m { v } else { m })
    }

    pub fn equal_bits<const N: usize>(x: &[f64; N], v: f64) -> u64 {
        const { assert!(N <= 64) };
        x.iter()
            .enumerate()
            .fold(0, |mask, (i, &y)| mask | u64::from(y == v) << i)
    }
}

// The intrinsics are `unsafe` to call from functions without `#[target_feature]`; this
// module is compiled only when the whole build enables AVX2, so every instruction exists.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[allow(unsafe_code)]
mod avx2 {
    use std::arch::x86_64::{
        __m256d, _CMP_EQ_OQ, _mm_cvtsd_f64, _mm_max_pd, _mm_unpackhi_pd, _mm256_add_epi64,
        _mm256_blendv_pd, _mm256_castpd256_pd128, _mm256_castsi256_pd, _mm256_cmp_pd,
        _mm256_cmpeq_epi64, _mm256_extractf128_pd, _mm256_loadu_pd, _mm256_max_pd,
        _mm256_movemask_pd, _mm256_set_epi64x, _mm256_set1_epi64x, _mm256_set1_pd,
    };

    /// Four values from `x[i..i + 4]`.
    #[inline(always)]
    fn load(x: &[f64], i: usize) -> __m256d {
        let quad: &[f64; 4] = x[i..i + 4].try_into().expect("a multiple of 4");
        // SAFETY: `quad` is four readable, initialised f64; the load is unaligned.
        unsafe { _mm256_loadu_pd(quad.as_ptr()) }
    }

    /// The largest of the four lanes.
    #[inline(always)]
    fn horizontal_max(m: __m256d) -> f64 {
        // SAFETY: AVX2 is enabled for the whole build (see the module's cfg).
        unsafe {
            let half = _mm_max_pd(_mm256_castpd256_pd128(m), _mm256_extractf128_pd::<1>(m));
            _mm_cvtsd_f64(_mm_max_pd(half, _mm_unpackhi_pd(half, half)))
        }
    }

    /// The maximum with lane `skip` replaced by −∞ in registers (a blend on the lane
    /// index), so nothing is stored.
    #[inline(always)]
    pub fn max_except<const N: usize>(x: &[f64; N], skip: usize) -> f64 {
        const { assert!(N > 0 && N % 4 == 0) };
        // SAFETY: AVX2 is enabled for the whole build (see the module's cfg).
        unsafe {
            let skip = _mm256_set1_epi64x(skip as i64);
            let minus_inf = _mm256_set1_pd(f64::NEG_INFINITY);
            let mut index = _mm256_set_epi64x(3, 2, 1, 0);
            let four = _mm256_set1_epi64x(4);
            let mut m = minus_inf;
            let mut i = 0;
            while i < N {
                let hit = _mm256_castsi256_pd(_mm256_cmpeq_epi64(index, skip));
                m = _mm256_max_pd(_mm256_blendv_pd(load(x, i), minus_inf, hit), m);
                index = _mm256_add_epi64(index, four);
                i += 4;
            }
            horizontal_max(m)
        }
    }

    #[inline(always)]
    pub fn equal_bits<const N: usize>(x: &[f64; N], v: f64) -> u64 {
        const { assert!(N % 4 == 0 && N <= 64) };
        let mut mask = 0u64;
        let mut i = 0;
        // SAFETY: AVX2 is enabled for the whole build (see the module's cfg).
        unsafe {
            let v = _mm256_set1_pd(v);
            while i < N {
                let eq = _mm256_cmp_pd::<_CMP_EQ_OQ>(load(x, i), v);
                mask |= u64::from(_mm256_movemask_pd(eq) as u32) << i;
                i += 4;
            }
        }
        mask
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check<const N: usize>(next: &mut impl FnMut() -> u64) {
        for _ in 0..2_000 {
            // Few distinct values (and both zeros), so ties are common.
            let v: [f64; N] = std::array::from_fn(|_| match next() % 6 {
                0 => f64::NEG_INFINITY,
                1 => -0.0,
                2 => 0.0,
                k => k as f64 - 4.0,
            });
            // An index past the end skips nothing.
            let m = max_except(&v, N);
            assert_eq!(m, v.iter().copied().fold(f64::NEG_INFINITY, f64::max));
            for skip in [0, N / 2, N - 1, N] {
                assert_eq!(max_except(&v, skip), portable::max_except(&v, skip));
            }
            assert_eq!(equal_bits(&v, m), portable::equal_bits(&v, m));
            assert_eq!(equal_bits(&v, 0.0), portable::equal_bits(&v, 0.0));
            let n = equal_bits(&v, m).count_ones() as usize;
            assert_eq!(n, v.iter().filter(|&&y| y == m).count());
        }
    }

    #[test]
    fn both_versions_agree() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        check::<4>(&mut next);
        check::<8>(&mut next);
        check::<16>(&mut next);
        check::<64>(&mut next);
    }

    #[test]
    fn the_nth_set_bit_is_found_by_both_versions() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..5_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            for mask in [x, x & 0xffff, x | 1 << 63, 1 << (x % 64)] {
                let bits: Vec<u32> = (0..64).filter(|&i| mask >> i & 1 == 1).collect();
                for (r, &want) in bits.iter().enumerate() {
                    assert_eq!(nth_set_bit(mask, r as u32), want, "{mask:#x} {r}");
                    assert_eq!(portable::nth_set_bit(mask, r as u32), want);
                }
            }
        }
    }
}
