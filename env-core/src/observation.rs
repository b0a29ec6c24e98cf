//! Discretised observations: the bins of Table 4 and the tabular state index (docs/MODEL.md).

use serde::{Deserialize, Serialize};

use crate::reading::Reading;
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

    /// The state index: the observed bins in the order q1, q2, q̇1, q̇2 as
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
        Reading::of(s).index(self.weights())
    }

    /// The entries of `all` (one per variable, in the order q1, q2, q̇1, q̇2) of the observed
    /// variables, in that order.
    pub(crate) fn pick<T>(self, all: [T; 4]) -> Vec<T> {
        let keep = [self.angles, self.angles, self.rates, self.rates];
        (all.into_iter().zip(keep))
            .filter_map(|(x, k)| k.then_some(x))
            .collect()
    }

    /// The place value of each variable's bin in the state index, in the order q1, q2,
    /// q̇1, q̇2; 0 for a variable not observed. The index is `Σ bin · weight`
    /// ([`Reading::index`]).
    ///
    /// ```
    /// use twolink_env_core::Observed;
    /// assert_eq!(Observed::ALL.weights(), [1000, 100, 10, 1]);
    /// assert_eq!(Observed { angles: false, rates: true }.weights(), [0, 0, 10, 1]);
    /// ```
    #[inline(always)]
    pub const fn weights(self) -> [u64; 4] {
        match (self.angles, self.rates) {
            (true, true) => [1000, 100, 10, 1],
            (true, false) => [10, 1, 0, 0],
            (false, true) => [0, 0, 10, 1],
            (false, false) => [0; 4],
        }
    }
}
