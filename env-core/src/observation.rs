//! Discretised observations: the bins of Table 4 and the tabular state index (SPEC §3).

use serde::{Deserialize, Serialize};

use crate::state::ArmState;

/// Bin edges of Table 4, the same for angles (rad) and rates (rad/s).
pub const BIN_EDGES: [f64; 9] = [-0.9, -0.7, -0.5, -0.3, -0.1, 0.1, 0.3, 0.5, 0.7];
/// Number of bins per variable.
pub const N_BINS: usize = BIN_EDGES.len() + 1;

/// The Table 4 bin of `x`: the number of edges `e` with `e ≤ x`, in `0..=9` (each bin
/// includes its lower edge). A NaN falls in bin 0; callers never pass one.
///
/// ```
/// use twolink_env_core::bin;
/// assert_eq!(bin(-0.95), 0);
/// assert_eq!(bin(-0.9), 1);
/// assert_eq!(bin(0.0), 5);
/// assert_eq!(bin(0.7), 9);
/// ```
#[inline(always)]
pub fn bin(x: f64) -> u8 {
    let mut n = 0u8;
    for e in BIN_EDGES {
        n += u8::from(e <= x);
    }
    n
}

/// Which state variables a learner observes (genes 1 and 2 of the genome).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Observed {
    /// Observe the angles q1, q2.
    pub angles: bool,
    /// Observe the rates q̇1, q̇2.
    pub rates: bool,
}

impl Default for Observed {
    /// All four variables, as in the paper's comparison (section VII-4).
    fn default() -> Self {
        Self::ALL
    }
}

impl Observed {
    /// All four variables.
    pub const ALL: Observed = Observed {
        angles: true,
        rates: true,
    };
    /// Nothing: a single state.
    pub const NONE: Observed = Observed {
        angles: false,
        rates: false,
    };
    /// The four choices genes 1 and 2 can make: all, none, angles only, rates only.
    pub const EVERY: [Observed; 4] = [
        Observed::ALL,
        Observed::NONE,
        Observed {
            angles: true,
            rates: false,
        },
        Observed {
            angles: false,
            rates: true,
        },
    ];

    /// Number of observed variables (0, 2 or 4).
    pub const fn n_vars(self) -> usize {
        2 * (self.angles as usize + self.rates as usize)
    }

    /// Number of tabular states, `10^n_vars` (1, 100 or 10 000).
    pub const fn n_states(self) -> usize {
        10usize.pow(self.n_vars() as u32)
    }

    /// Bins of the observed variables in the order q1, q2, q̇1, q̇2 (first `n_vars` entries
    /// used).
    #[inline(always)]
    pub fn bins(self, s: &ArmState) -> ([u8; 4], usize) {
        let mut out = [0u8; 4];
        let mut n = 0;
        if self.angles {
            out[0] = bin(s.q1);
            out[1] = bin(s.q2);
            n = 2;
        }
        if self.rates {
            out[n] = bin(s.dq1);
            out[n + 1] = bin(s.dq2);
            n += 2;
        }
        (out, n)
    }

    /// The state index (assumption A5): the observed bins in the order q1, q2, q̇1, q̇2 as
    /// digits of a base-10 number, first variable most significant; 0 when nothing is
    /// observed.
    ///
    /// ```
    /// use twolink_env_core::{ArmState, Observed};
    /// let s = ArmState::from_array([0.0, 0.2, -0.95, 0.8]);
    /// assert_eq!(Observed::ALL.index(&s), 5609);
    /// assert_eq!(Observed { angles: true, rates: false }.index(&s), 56);
    /// assert_eq!(Observed::NONE.index(&s), 0);
    /// ```
    #[inline(always)]
    pub fn index(self, s: &ArmState) -> usize {
        let [q1, q2, dq1, dq2] = bins4(s.to_array());
        let angles = (q1 * 10 + q2) as usize;
        let rates = (dq1 * 10 + dq2) as usize;
        match (self.angles, self.rates) {
            (true, true) => angles * 100 + rates,
            (true, false) => angles,
            (false, true) => rates,
            (false, false) => 0,
        }
    }
}

/// The bins of four values at once.
#[inline(always)]
fn bins4(x: [f64; 4]) -> [u64; 4] {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        avx2::bins4(x)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        x.map(|v| u64::from(bin(v)))
    }
}

// The intrinsics are `unsafe` to call from functions without `#[target_feature]`; this
// module is compiled only when the whole build enables AVX2, so every instruction exists.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[allow(unsafe_code)]
mod avx2 {
    use std::arch::x86_64::{
        _CMP_LE_OQ, _mm256_add_epi64, _mm256_castpd_si256, _mm256_cmp_pd, _mm256_loadu_pd,
        _mm256_set1_pd, _mm256_setzero_si256, _mm256_storeu_si256, _mm256_sub_epi64,
    };

    use super::BIN_EDGES;

    /// One compare of the four values per edge; each true lane (all ones, −1 as an
    /// integer) counts one.
    #[inline(always)]
    pub fn bins4(x: [f64; 4]) -> [u64; 4] {
        let mut out = [0u64; 4];
        // SAFETY: AVX2 is enabled for the whole build (see the module's cfg); the load and
        // the store touch exactly the four elements of `x` and `out`.
        unsafe {
            let v = _mm256_loadu_pd(x.as_ptr());
            let le = BIN_EDGES
                .map(|e| _mm256_castpd_si256(_mm256_cmp_pd::<_CMP_LE_OQ>(_mm256_set1_pd(e), v)));
            // The nine masks summed as a tree (depth 4, not 9): the sum is −count.
            let add = |a, b| _mm256_add_epi64(a, b);
            let sum = add(
                add(add(le[0], le[1]), add(le[2], le[3])),
                add(add(le[4], le[5]), add(add(le[6], le[7]), le[8])),
            );
            let n = _mm256_sub_epi64(_mm256_setzero_si256(), sum);
            _mm256_storeu_si256(out.as_mut_ptr().cast(), n);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wide_bins_equal_the_scalar_ones() {
        let mut values: Vec<f64> = vec![f64::NEG_INFINITY, f64::INFINITY, -0.0, 0.0];
        for e in BIN_EDGES {
            values.extend([e, e.next_down(), e.next_up(), -e]);
        }
        for k in -200..=200 {
            values.push(f64::from(k) * 0.01);
        }
        for w in values.chunks(4).filter(|w| w.len() == 4) {
            let x = [w[0], w[1], w[2], w[3]];
            assert_eq!(bins4(x), x.map(|v| u64::from(bin(v))), "{x:?}");
        }
        for (i, &a) in values.iter().enumerate() {
            let x = [a, values[(i * 7 + 1) % values.len()], -a, a * 0.5];
            assert_eq!(bins4(x), x.map(|v| u64::from(bin(v))), "{x:?}");
        }
    }
}
