//! The Q-table, with each row's maximum and its tied actions kept up to date as values
//! change, so that greedy choice and random tie-breaking cost O(1) instead of a row scan.

/// Bookkeeping of one row (state).
///
/// Invariants: `max` is the row's maximum; `ties` holds exactly the actions whose value
/// equals `max`; `rest` is an upper bound of the values of every action not in `ties`
/// (−∞ if there is none).
#[derive(Debug, Clone, Copy)]
struct Row {
    max: f64,
    rest: f64,
    ties: u128,
}

/// A dense table of action values over `n_states × n_actions` (at most 128 actions).
#[derive(Debug, Clone)]
pub struct QTable {
    n_actions: usize,
    values: Vec<f64>,
    rows: Vec<Row>,
    rescans: u64,
}

/// The largest number of actions a [`QTable`] supports.
pub const MAX_ACTIONS: usize = 128;

impl QTable {
    /// A table of zeros (assumption A6): every action of every state tied at 0.
    ///
    /// # Panics
    /// If `n_actions` is 0 or above [`MAX_ACTIONS`]; callers pass an action set's size.
    pub fn new(n_states: usize, n_actions: usize) -> Self {
        assert!((1..=MAX_ACTIONS).contains(&n_actions));
        let all = if n_actions == 128 {
            u128::MAX
        } else {
            (1u128 << n_actions) - 1
        };
        Self {
            n_actions,
            values: vec![0.0; n_states * n_actions],
            rows: vec![
                Row {
                    max: 0.0,
                    rest: f64::NEG_INFINITY,
                    ties: all,
                };
                n_states
            ],
            rescans: 0,
        }
    }

    /// Number of actions per state.
    pub const fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// Q(s, a).
    #[inline(always)]
    pub fn get(&self, s: usize, a: usize) -> f64 {
        self.values[s * self.n_actions + a]
    }

    /// max_a Q(s, a), in O(1).
    #[inline(always)]
    pub fn max(&self, s: usize) -> f64 {
        self.rows[s].max
    }

    /// The actions tied at the row's maximum, as a bit set (bit a = action a).
    #[inline(always)]
    pub fn ties(&self, s: usize) -> u128 {
        self.rows[s].ties
    }

    /// How many times a row had to be scanned because its only maximal action fell below
    /// the bound of the others. A measure of the bookkeeping's cost; not part of results.
    pub const fn rescans(&self) -> u64 {
        self.rescans
    }

    /// The values of row `s`.
    pub fn row(&self, s: usize) -> &[f64] {
        &self.values[s * self.n_actions..(s + 1) * self.n_actions]
    }

    /// Sets Q(s, a) = v and restores the row's invariants.
    #[inline(always)]
    pub fn set(&mut self, s: usize, a: usize, v: f64) {
        self.values[s * self.n_actions + a] = v;
        let bit = 1u128 << a;
        let row = &mut self.rows[s];
        if v > row.max {
            // Anything still tied at the old maximum now counts among the rest.
            if row.ties & !bit != 0 {
                row.rest = row.max;
            }
            row.max = v;
            row.ties = bit;
        } else if v == row.max {
            row.ties |= bit;
        } else if row.ties & bit == 0 {
            row.rest = row.rest.max(v);
        } else if row.ties != bit {
            row.ties &= !bit;
            row.rest = row.rest.max(v);
        } else if v > row.rest {
            // The only maximal action fell but stays above every other action.
            row.max = v;
        } else {
            self.rescan(s);
        }
    }

    #[cold]
    fn rescan(&mut self, s: usize) {
        self.rescans += 1;
        let n = self.n_actions;
        let vals = &self.values[s * n..(s + 1) * n];
        // Eight independent lanes so the compares vectorise instead of forming one chain.
        const LANES: usize = 8;
        let mut acc = [f64::NEG_INFINITY; LANES];
        let chunks = vals.chunks_exact(LANES);
        let tail = chunks.remainder();
        for c in chunks {
            for (m, &v) in acc.iter_mut().zip(c) {
                *m = if v > *m { v } else { *m };
            }
        }
        let mut max = tail
            .iter()
            .fold(f64::NEG_INFINITY, |m, &v| if v > m { v } else { m });
        for m in acc {
            max = if m > max { m } else { max };
        }
        let mut ties = 0u128;
        let mut rest = [f64::NEG_INFINITY; LANES];
        for (i, c) in vals.chunks(LANES).enumerate() {
            let mut bits = 0u128;
            for (j, (&v, r)) in c.iter().zip(rest.iter_mut()).enumerate() {
                let tie = v == max;
                bits |= u128::from(tie) << j;
                let below = if tie { f64::NEG_INFINITY } else { v };
                *r = if below > *r { below } else { *r };
            }
            ties |= bits << (i * LANES);
        }
        let rest = rest
            .iter()
            .fold(f64::NEG_INFINITY, |m, &v| if v > m { v } else { m });
        self.rows[s] = Row { max, rest, ties };
    }
}

/// The position of the `r`-th set bit (0-based, from the least significant) of `x`.
/// `r` must be below `x.count_ones()`.
#[inline]
pub fn select_bit(x: u128, r: u32) -> u32 {
    let lo = x as u64;
    let n_lo = lo.count_ones();
    if r < n_lo {
        select_bit_u64(lo, r)
    } else {
        64 + select_bit_u64((x >> 64) as u64, r - n_lo)
    }
}

const ONES: u64 = 0x0101_0101_0101_0101;
const HIGHS: u64 = 0x8080_8080_8080_8080;

/// `SELECT_IN_BYTE[r][b]`: position of the `r`-th set bit of byte `b` (8 when absent).
const SELECT_IN_BYTE: [[u8; 256]; 8] = {
    let mut t = [[8u8; 256]; 8];
    let mut b = 0;
    while b < 256 {
        let mut r = 0;
        let mut bit = 0;
        while bit < 8 {
            if b >> bit & 1 == 1 {
                t[r][b] = bit as u8;
                r += 1;
            }
            bit += 1;
        }
        b += 1;
    }
    t
};

/// Branch-free select in a word: byte popcounts, their running sums by one multiply, the
/// byte holding the bit by a lane-wise compare, then a table lookup within that byte.
#[inline]
fn select_bit_u64(x: u64, r: u32) -> u32 {
    let mut c = x - ((x >> 1) & 0x5555_5555_5555_5555);
    c = (c & 0x3333_3333_3333_3333) + ((c >> 2) & 0x3333_3333_3333_3333);
    c = (c + (c >> 4)) & 0x0f0f_0f0f_0f0f_0f0f;
    // Byte i of `cum` holds the number of set bits in bytes 0..=i (at most 64).
    let cum = c.wrapping_mul(ONES);
    // High bit of lane i set where cum_i <= r; their count is the index of the target byte.
    let le = ((u64::from(r) * ONES) | HIGHS).wrapping_sub(cum) & HIGHS;
    let byte = le.count_ones();
    let shift = byte * 8;
    let before = ((cum << 8) >> shift) as u32 & 0xff;
    let within = (x >> shift) as usize & 0xff;
    shift + u32::from(SELECT_IN_BYTE[(r - before) as usize][within])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(t: &QTable, s: usize) {
        let row = t.row(s);
        let max = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(t.max(s), max);
        let mut ties = 0u128;
        for (a, &v) in row.iter().enumerate() {
            if v == max {
                ties |= 1 << a;
            } else {
                assert!(v <= t.rows[s].rest, "rest bound broken");
            }
        }
        assert_eq!(t.ties(s), ties);
    }

    #[test]
    fn bookkeeping_matches_a_scan_under_random_updates() {
        // A small deterministic generator so this test needs nothing else.
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for n in [1usize, 2, 9, 100, 128] {
            let mut t = QTable::new(3, n);
            for _ in 0..20_000 {
                let s = (next() % 3) as usize;
                let a = (next() % n as u64) as usize;
                // Few distinct values, so ties and exact equalities are common.
                let v = f64::from((next() % 7) as u8) - 3.0;
                t.set(s, a, v);
                check(&t, s);
            }
        }
    }

    #[test]
    fn select_bit_finds_each_set_bit() {
        let x: u128 = (1 << 3) | (1 << 64) | (1 << 99) | (1 << 127) | 0xf0;
        let want: Vec<u32> = (0..128).filter(|&b| x >> b & 1 == 1).collect();
        for (r, &b) in want.iter().enumerate() {
            assert_eq!(select_bit(x, r as u32), b);
        }
        let all = u128::MAX;
        for r in 0..128 {
            assert_eq!(select_bit(all, r), r);
        }
    }
}
