//! One pass of compares over a state reads both its Table 4 bins and its Table 3 outcome.
//!
//! Every side of Table 3's two boxes is an edge of Table 4: the allowed box is
//! `[−0.9, 0.7)`, the first and last edges, and the target box is `[−0.1, 0.1)`, the fifth
//! and sixth. So the compares that count a variable's bin also say whether it left the
//! allowed box (bin 0 or 9) or lies in the target (bin 5), and a step that needs both, as
//! a learner's does, compares each variable with each edge once.

use crate::lanes::F64x4;
use crate::observation::{BIN_EDGES, bin};
use crate::state::ArmState;
use crate::task::{FAILURE_BOX, Outcome, SUCCESS_BOX};

/// Where the sides of Table 3's boxes sit among Table 4's edges.
const LOW: usize = 0;
const TARGET_LOW: usize = 4;
const TARGET_HIGH: usize = 5;
const HIGH: usize = 8;

const _: () = assert!(
    BIN_EDGES[LOW] == FAILURE_BOX.0
        && BIN_EDGES[HIGH] == FAILURE_BOX.1
        && BIN_EDGES[TARGET_LOW] == SUCCESS_BOX.0
        && BIN_EDGES[TARGET_HIGH] == SUCCESS_BOX.1,
    "the boxes of Table 3 must lie on edges of Table 4"
);

/// The Table 4 bins of all four variables and the Table 3 outcome of one state.
///
/// ```
/// use twolink_env_core::{ArmState, Observed, Outcome, Reading};
/// let r = Reading::of(&ArmState::from_array([0.0, 0.2, -0.95, 0.8]));
/// assert_eq!(r.bins, [5, 6, 0, 9]);
/// assert_eq!(r.outcome, Outcome::Failure);
/// assert_eq!(r.index(Observed::ALL.weights()), 5609);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reading {
    /// Bins of q1, q2, q̇1, q̇2, each in `0..=9` (a NaN counts as bin 0).
    pub bins: [u64; 4],
    /// Table 3's classification. A NaN is in neither box, as in [`Outcome::of`].
    pub outcome: Outcome,
}

impl Reading {
    /// Reads `s`.
    #[inline(always)]
    pub fn of(s: &ArmState) -> Self {
        let x = s.to_array();
        #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
        let (bins, failed, reached) = avx2::read(x);
        #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
        let (bins, failed, reached) = scalar_read(x);
        Self {
            bins,
            outcome: outcome(failed, reached),
        }
    }

    /// The state index for the place values `weights` (see [`crate::Observed::weights`]):
    /// `Σ bins[i] · weights[i]`.
    #[inline(always)]
    pub fn index(&self, weights: [u64; 4]) -> usize {
        #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
        {
            avx2::dot(self.bins, weights) as usize
        }
        #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
        {
            (0..4).map(|i| self.bins[i] * weights[i]).sum::<u64>() as usize
        }
    }
}

/// The readings of four states held variable by variable (`x[v]` holds variable `v` of
/// the four states, one per lane), reduced to what a learner uses: each state's outcome
/// and its state index under its own place values (`weights[v]` holds the four states'
/// place values of variable `v`). Each lane gives exactly its state's
/// [`Reading::of`] and [`Reading::index`].
#[inline(always)]
pub(crate) fn read_lanes(x: &[F64x4; 4], weights: &[[u64; 4]; 4]) -> ([Outcome; 4], [usize; 4]) {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        let (failed, reached, index) = avx2::read_lanes(x, weights);
        let out = std::array::from_fn(|i| outcome(failed >> i & 1 != 0, reached >> i & 1 != 0));
        (out, index.map(|k| k as usize))
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        let r: [Reading; 4] =
            std::array::from_fn(|i| Reading::of(&ArmState::from_array(x.map(|v| v.0[i]))));
        let w = |i: usize| weights.map(|v| v[i]);
        (
            r.map(|r| r.outcome),
            std::array::from_fn(|i| r[i].index(w(i))),
        )
    }
}

/// Table 3's classification once the boxes are tested (they are disjoint).
#[inline(always)]
fn outcome(failed: bool, reached: bool) -> Outcome {
    if failed {
        Outcome::Failure
    } else if reached {
        Outcome::Success
    } else {
        Outcome::Running
    }
}

/// The plain statement: bins by [`bin`], failure and success by the boxes' bounds.
#[cfg_attr(
    all(target_arch = "x86_64", target_feature = "avx2", not(test)),
    allow(dead_code)
)]
fn scalar_read(x: [f64; 4]) -> ([u64; 4], bool, bool) {
    let (lo, hi) = FAILURE_BOX;
    let failed = x.iter().any(|&v| v < lo || v >= hi);
    let (lo, hi) = SUCCESS_BOX;
    let reached = x.iter().all(|v| (lo..hi).contains(v));
    (x.map(|v| u64::from(bin(v))), failed, reached)
}

// The intrinsics are `unsafe` to call from functions without `#[target_feature]`; this
// module is compiled only when the whole build enables AVX2, so every instruction exists.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[allow(unsafe_code)]
mod avx2 {
    use std::arch::x86_64::{
        _CMP_LE_OQ, _CMP_LT_OQ, _mm_add_epi64, _mm_cvtsi128_si64, _mm_unpackhi_epi64,
        _mm256_add_epi64, _mm256_and_pd, _mm256_andnot_pd, _mm256_castpd_si256,
        _mm256_castsi256_pd, _mm256_castsi256_si128, _mm256_cmp_pd, _mm256_extracti128_si256,
        _mm256_loadu_pd, _mm256_loadu_si256, _mm256_movemask_pd, _mm256_mul_epi32,
        _mm256_mul_epu32, _mm256_or_pd, _mm256_set_pd, _mm256_set1_epi64x, _mm256_set1_pd,
        _mm256_setzero_pd, _mm256_setzero_si256, _mm256_storeu_si256, _mm256_sub_epi64,
    };

    use super::{BIN_EDGES, F64x4, HIGH, LOW, TARGET_HIGH, TARGET_LOW};

    /// One compare of the four values per edge; each true lane (all ones, −1 as an
    /// integer) counts one bin. The masks of the boxes' edges give the outcome; the low
    /// side is compared once more as `x < −0.9`, so that a NaN, below no edge and above
    /// none, is not a failure.
    #[inline(always)]
    pub fn read(x: [f64; 4]) -> ([u64; 4], bool, bool) {
        let mut bins = [0u64; 4];
        // SAFETY: AVX2 is enabled for the whole build (see the module's cfg); the store
        // writes exactly the four elements of `bins`.
        unsafe {
            // Built from the values, not loaded from memory: the state was just stored one
            // variable at a time, and a wide load of narrow stores waits for them to retire.
            let v = _mm256_set_pd(x[3], x[2], x[1], x[0]);
            let le = BIN_EDGES.map(|e| _mm256_cmp_pd::<_CMP_LE_OQ>(_mm256_set1_pd(e), v));
            let below = _mm256_cmp_pd::<_CMP_LT_OQ>(v, _mm256_set1_pd(BIN_EDGES[LOW]));
            let failed = _mm256_movemask_pd(_mm256_or_pd(below, le[HIGH])) != 0;
            let inside = _mm256_andnot_pd(le[TARGET_HIGH], le[TARGET_LOW]);
            let reached = _mm256_movemask_pd(inside) == 0b1111;
            // The nine masks summed as a tree (depth 4, not 9): the sum is −count.
            let m = le.map(|l| _mm256_castpd_si256(l));
            let add = |a, b| _mm256_add_epi64(a, b);
            let sum = add(
                add(add(m[0], m[1]), add(m[2], m[3])),
                add(add(m[4], m[5]), add(add(m[6], m[7]), m[8])),
            );
            let n = _mm256_sub_epi64(_mm256_setzero_si256(), sum);
            _mm256_storeu_si256(bins.as_mut_ptr().cast(), n);
            (bins, failed, reached)
        }
    }

    /// [`super::read_lanes`]: per variable, one compare of the four states per edge, the
    /// masks summed as in [`read`] (−bin in each lane) and scaled by the place values, so
    /// the index needs no transposition; the boxes' masks are gathered over the variables.
    /// Returns the failed and the reached lanes as bits, and the indices.
    #[inline(always)]
    pub fn read_lanes(x: &[F64x4; 4], weights: &[[u64; 4]; 4]) -> (i32, i32, [u64; 4]) {
        let mut index = [0u64; 4];
        // SAFETY: AVX2 is enabled for the whole build (see the module's cfg); the loads
        // read exactly the four lanes of `x[v]` and `weights[v]`, the store writes exactly
        // the four elements of `index`.
        unsafe {
            let (mut failed, mut inside) = (
                _mm256_setzero_pd(),
                _mm256_castsi256_pd(_mm256_set1_epi64x(-1)),
            );
            let mut sum = _mm256_setzero_si256();
            for v in 0..4 {
                let x = _mm256_loadu_pd(x[v].0.as_ptr());
                let le = BIN_EDGES.map(|e| _mm256_cmp_pd::<_CMP_LE_OQ>(_mm256_set1_pd(e), x));
                let below = _mm256_cmp_pd::<_CMP_LT_OQ>(x, _mm256_set1_pd(BIN_EDGES[LOW]));
                failed = _mm256_or_pd(failed, _mm256_or_pd(below, le[HIGH]));
                inside = _mm256_and_pd(inside, _mm256_andnot_pd(le[TARGET_HIGH], le[TARGET_LOW]));
                let m = le.map(|l| _mm256_castpd_si256(l));
                let add = |a, b| _mm256_add_epi64(a, b);
                let neg_bin = add(
                    add(add(m[0], m[1]), add(m[2], m[3])),
                    add(add(m[4], m[5]), add(add(m[6], m[7]), m[8])),
                );
                // −bin · weight: both fit in 32 bits, signed.
                let w = _mm256_loadu_si256(weights[v].as_ptr().cast());
                sum = _mm256_add_epi64(sum, _mm256_mul_epi32(neg_bin, w));
            }
            let n = _mm256_sub_epi64(_mm256_setzero_si256(), sum);
            _mm256_storeu_si256(index.as_mut_ptr().cast(), n);
            (
                _mm256_movemask_pd(failed),
                _mm256_movemask_pd(inside),
                index,
            )
        }
    }

    /// `Σ a[i] · b[i]` for values below 2³² whose products and sum fit in 64 bits (bins
    /// ≤ 9, place values ≤ 1 000).
    #[inline(always)]
    pub fn dot(a: [u64; 4], b: [u64; 4]) -> u64 {
        // SAFETY: as above; the loads read exactly the four elements of `a` and `b`.
        unsafe {
            let p = _mm256_mul_epu32(
                _mm256_loadu_si256(a.as_ptr().cast()),
                _mm256_loadu_si256(b.as_ptr().cast()),
            );
            let half = _mm_add_epi64(_mm256_castsi256_si128(p), _mm256_extracti128_si256::<1>(p));
            _mm_cvtsi128_si64(_mm_add_epi64(half, _mm_unpackhi_epi64(half, half))) as u64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every edge, its neighbours and its mirror, ±0, ±∞, NaN and a grid.
    fn values() -> Vec<f64> {
        let mut v = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0];
        for e in BIN_EDGES {
            v.extend([e, e.next_down(), e.next_up(), -e]);
        }
        v.extend((-120..=120).map(|k| f64::from(k) * 0.01));
        v
    }

    #[test]
    fn the_wide_reading_equals_the_plain_one() {
        let values = values();
        for (i, &a) in values.iter().enumerate() {
            for &b in values.iter().step_by(3) {
                for x in [
                    [a, b, 0.0, 0.0],
                    [0.0, a, b, 0.0],
                    [0.0, 0.0, a, b],
                    [b, 0.0, 0.0, a],
                    [a, -a, b, values[(i * 7 + 1) % values.len()]],
                ] {
                    let r = Reading::of(&ArmState::from_array(x));
                    let (bins, failed, reached) = scalar_read(x);
                    assert_eq!(r.bins, bins, "{x:?}");
                    assert_eq!(r.outcome, outcome(failed, reached), "{x:?}");
                }
            }
        }
    }

    #[test]
    fn four_lanes_read_as_four_states() {
        let values = values();
        let weights = [
            [1000, 10, 0, 0],
            [100, 1, 0, 0],
            [10, 0, 10, 0],
            [1, 0, 1, 0],
        ];
        let n = values.len();
        for i in 0..n * 8 {
            let x: [F64x4; 4] = std::array::from_fn(|v| {
                F64x4(std::array::from_fn(|l| {
                    values[(i * (2 * v + 1) + 5 * l + v) % n]
                }))
            });
            let (outcomes, index) = read_lanes(&x, &weights);
            for l in 0..4 {
                let r = Reading::of(&ArmState::from_array(x.map(|v| v.0[l])));
                assert_eq!(outcomes[l], r.outcome, "{i} {l}");
                assert_eq!(index[l], r.index(weights.map(|w| w[l])), "{i} {l}");
            }
        }
    }

    #[test]
    fn the_index_is_the_weighted_sum_of_the_bins() {
        let r = Reading {
            bins: [9, 0, 4, 7],
            outcome: Outcome::Failure,
        };
        assert_eq!(r.index([1000, 100, 10, 1]), 9047);
        assert_eq!(r.index([10, 1, 0, 0]), 90);
        assert_eq!(r.index([0, 0, 10, 1]), 47);
        assert_eq!(r.index([0; 4]), 0);
        let top = Reading {
            bins: [9; 4],
            outcome: Outcome::Failure,
        };
        assert_eq!(top.index([1000, 100, 10, 1]), 9999);
    }
}
