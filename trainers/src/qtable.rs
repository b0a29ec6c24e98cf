//! The Q-table, with a tournament tree over each row so that the greedy action, the number
//! of actions tied at the maximum and a uniformly chosen one of them are read in O(1) or
//! O(log n), and an update costs log₂ n branch-free steps. No row is ever scanned.
//!
//! A plain table would scan the row at every step (100 values with the Table 5 actions).
//! Bookkeeping only the maximum is not enough: in this task the arm stays in one state for
//! hundreds of steps, and each self-loop update lowers the greedy action's value a little,
//! so the maximum passes from action to action among near-equal values almost every step.

/// One internal node: the maximum of its subtree, how many leaves hold it, and the first
/// (lowest-index) of them.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Node {
    max: f64,
    count: u32,
    arg: u32,
}

/// A dense table of action values over `n_states × n_actions`.
#[derive(Debug, Clone)]
pub struct QTable {
    n_actions: usize,
    /// Leaves per row: `n_actions` rounded up to a power of two; padding holds −∞.
    leaves: usize,
    values: Vec<f64>,
    /// Per row, nodes `1..leaves` in heap order (children of i: 2i, 2i + 1); index 0 unused.
    nodes: Vec<Node>,
}

/// The largest number of actions a [`QTable`] supports.
pub const MAX_ACTIONS: usize = 1 << 16;

impl QTable {
    /// A table of zeros (assumption A6): every action of every state tied at 0.
    ///
    /// # Panics
    /// If `n_actions` is 0 or above [`MAX_ACTIONS`]; callers pass an action set's size.
    pub fn new(n_states: usize, n_actions: usize) -> Self {
        assert!((1..=MAX_ACTIONS).contains(&n_actions));
        let leaves = n_actions.next_power_of_two().max(2);
        let mut row = vec![f64::NEG_INFINITY; leaves];
        row[..n_actions].fill(0.0);
        // Build one row's tree bottom-up, then repeat it for every state.
        let mut tree = vec![
            Node {
                max: f64::NEG_INFINITY,
                count: 0,
                arg: 0
            };
            leaves
        ];
        for i in (1..leaves).rev() {
            let child = |c: usize| {
                if c >= leaves {
                    leaf(&row, c - leaves)
                } else {
                    tree[c]
                }
            };
            tree[i] = combine(child(2 * i), child(2 * i + 1));
        }
        Self {
            n_actions,
            leaves,
            values: row.repeat(n_states),
            nodes: tree.repeat(n_states),
        }
    }

    /// Number of actions per state.
    pub const fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// Q(s, a).
    #[inline(always)]
    pub fn get(&self, s: usize, a: usize) -> f64 {
        self.values[s * self.leaves + a]
    }

    /// The values of row `s`.
    pub fn row(&self, s: usize) -> &[f64] {
        &self.values[s * self.leaves..s * self.leaves + self.n_actions]
    }

    #[inline(always)]
    fn root(&self, s: usize) -> Node {
        self.nodes[s * self.leaves + 1]
    }

    /// max_a Q(s, a).
    #[inline(always)]
    pub fn max(&self, s: usize) -> f64 {
        self.root(s).max
    }

    /// How many actions of state `s` hold its maximum.
    #[inline(always)]
    pub fn ties(&self, s: usize) -> u32 {
        self.root(s).count
    }

    /// The lowest-index action holding the maximum of state `s`.
    #[inline(always)]
    pub fn first_greedy(&self, s: usize) -> usize {
        self.root(s).arg as usize
    }

    /// The `r`-th (0-based, in action order) of the actions tied at the maximum of state
    /// `s`; `r` must be below [`QTable::ties`].
    pub fn tied(&self, s: usize, mut r: u32) -> usize {
        let (values, nodes) = self.row_parts(s);
        let leaves = self.leaves;
        let max = nodes[1].max;
        let mut i = 1;
        while i < leaves {
            let left = 2 * i;
            let l = if left >= leaves {
                leaf(values, left - leaves)
            } else {
                nodes[left]
            };
            let lc = if l.max == max { l.count } else { 0 };
            if r < lc {
                i = left;
            } else {
                r -= lc;
                i = left + 1;
            }
        }
        i - leaves
    }

    fn row_parts(&self, s: usize) -> (&[f64], &[Node]) {
        let at = s * self.leaves;
        (
            &self.values[at..at + self.leaves],
            &self.nodes[at..at + self.leaves],
        )
    }

    /// Sets Q(s, a) = v and updates the path from that leaf to the root.
    #[inline(always)]
    pub fn set(&mut self, s: usize, a: usize, v: f64) {
        let leaves = self.leaves;
        let at = s * leaves;
        let values = &mut self.values[at..at + leaves];
        let nodes = &mut self.nodes[at..at + leaves];
        let old = values[a];
        if old == v {
            // Common while a state is new: 0 stays 0. The tree is unchanged.
            return;
        }
        values[a] = v;
        let root = nodes[1];
        if v > old && root.count == 1 && root.arg as usize == a {
            // The only maximal action grows (the common update of a greedy action whose
            // value rises): it is the maximum of every subtree on its path, alone.
            let only = Node {
                max: v,
                count: 1,
                arg: a as u32,
            };
            let mut i = (leaves + a) >> 1;
            while i >= 1 {
                nodes[i] = only;
                i >>= 1;
            }
            return;
        }
        let mut up = Node {
            max: v,
            count: 1,
            arg: a as u32,
        };
        // The leaf level: the sibling is a value.
        let sib = leaf(values, a ^ 1);
        up = if a & 1 == 0 {
            combine(up, sib)
        } else {
            combine(sib, up)
        };
        let mut i = (leaves + a) >> 1;
        nodes[i] = up;
        while i > 1 {
            let sib = nodes[i ^ 1];
            up = if i & 1 == 0 {
                combine(up, sib)
            } else {
                combine(sib, up)
            };
            i >>= 1;
            nodes[i] = up;
        }
    }
}

#[inline(always)]
fn leaf(values: &[f64], a: usize) -> Node {
    Node {
        max: values[a],
        count: 1,
        arg: a as u32,
    }
}

/// Merges a left and a right subtree; ties keep the left's first index. Branch-free.
#[inline(always)]
fn combine(l: Node, r: Node) -> Node {
    let max = if r.max > l.max { r.max } else { l.max };
    let lc = if l.max == max { l.count } else { 0 };
    let rc = if r.max == max { r.count } else { 0 };
    Node {
        max,
        count: lc + rc,
        arg: if l.max >= r.max { l.arg } else { r.arg },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What a plain table computes by scanning the row.
    fn scan(t: &QTable, s: usize) -> (f64, Vec<usize>) {
        let row = t.row(s);
        let max = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let ties = (0..row.len()).filter(|&a| row[a] == max).collect();
        (max, ties)
    }

    fn check(t: &QTable, s: usize) {
        let (max, ties) = scan(t, s);
        assert_eq!(t.max(s), max);
        assert_eq!(t.ties(s) as usize, ties.len());
        assert_eq!(t.first_greedy(s), ties[0]);
        for (r, &a) in ties.iter().enumerate() {
            assert_eq!(t.tied(s, r as u32), a);
        }
    }

    #[test]
    fn a_new_table_ties_every_action_at_zero() {
        for n in [1usize, 2, 9, 100, 128] {
            let t = QTable::new(2, n);
            for s in 0..2 {
                check(&t, s);
                assert_eq!(t.ties(s) as usize, n);
            }
        }
    }

    #[test]
    fn the_tree_matches_a_scan_under_random_updates() {
        // A small deterministic generator so this test needs nothing else.
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for n in [1usize, 2, 3, 9, 100, 128] {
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
    fn decaying_maxima_pass_between_actions() {
        // The self-loop pattern: the greedy value shrinks a little at every update.
        let mut t = QTable::new(1, 100);
        for a in 0..100 {
            t.set(0, a, 50.0 + f64::from(a as u32 % 7) * 1e-4);
        }
        for _ in 0..5_000 {
            let a = t.first_greedy(0);
            t.set(0, a, t.get(0, a) * 0.99995);
            check(&t, 0);
        }
    }
}
