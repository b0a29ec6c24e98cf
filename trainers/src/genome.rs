//! The seven-gene genome of the paper's Fig. 3 and its phenotype (Table 7).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};
use twolink_env_core::{ActionSet, ArmParams, Observed};

use crate::error::GenomeError;
use crate::qlearning::Learner;

/// Number of genes.
pub const GENOME_LEN: usize = 7;

/// Number of alleles of each gene: three flags, then four gains in tenths.
pub const ALLELES: [u8; GENOME_LEN] = [2, 2, 2, 10, 10, 10, 10];

/// A genome: gene 1 observe q1, q2; gene 2 observe q̇1, q̇2; gene 3 act with the Table 5
/// torques; genes 4–7 c1, c2, k1, k2 in tenths (N·m·s/rad, N·m/rad).
///
/// ```
/// use twolink_trainers::Genome;
/// let g: Genome = "0,0,0,7,8,4,5".parse().unwrap();
/// assert_eq!(g, "0007845".parse().unwrap());
/// assert!(!g.learns());
/// assert_eq!(g.phenotype().body.c2, 0.8);
/// assert_eq!(g.to_string(), "0007845");
/// ```
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default, Serialize, Deserialize,
)]
#[serde(try_from = "Vec<i64>", into = "Vec<i64>")]
pub struct Genome([u8; GENOME_LEN]);

impl Genome {
    /// The paper's best individual of generation 100 (Fig. 5): no state, no action,
    /// c = (0.7, 0.8), k = (0.4, 0.5).
    pub const PAPER_BEST: Genome = Genome([0, 0, 0, 7, 8, 4, 5]);

    /// Checks every gene against its alleles.
    pub fn new(genes: [u8; GENOME_LEN]) -> Result<Self, GenomeError> {
        Self::from_ints(&genes.map(i64::from))
    }

    /// Builds a genome from integers, with the error naming the first bad gene.
    pub fn from_ints(genes: &[i64]) -> Result<Self, GenomeError> {
        if genes.len() != GENOME_LEN {
            return Err(GenomeError::WrongLength {
                text: format!("{genes:?}"),
                len: genes.len(),
            });
        }
        let mut out = [0u8; GENOME_LEN];
        for (i, (&g, o)) in genes.iter().zip(out.iter_mut()).enumerate() {
            let max = ALLELES[i] - 1;
            if !(0..=i64::from(max)).contains(&g) {
                return Err(GenomeError::GeneOutOfRange {
                    position: i + 1,
                    value: g,
                    max,
                });
            }
            *o = g as u8;
        }
        Ok(Genome(out))
    }

    /// The genes.
    pub const fn genes(&self) -> [u8; GENOME_LEN] {
        self.0
    }

    /// Whether gene 3 gives the learner actions; without them nothing is learned.
    pub const fn learns(&self) -> bool {
        self.0[2] == 1
    }

    /// A number unique to the genome (its genes as a mixed-radix integer, 0..80 000).
    pub fn code(&self) -> u32 {
        self.0
            .iter()
            .zip(ALLELES)
            .fold(0u32, |acc, (&g, n)| acc * u32::from(n) + u32::from(g))
    }

    /// What this genome builds, the learner of the paper's Table 7: the arm with the
    /// genome's dampers and springs, the variables it observes, and the Table 5 action set
    /// when gene 3 is set, else no actuation.
    pub fn phenotype(&self) -> Learner {
        let g = self.0.map(f64::from);
        Learner {
            observed: Observed {
                angles: self.0[0] == 1,
                rates: self.0[1] == 1,
            },
            actions: if self.learns() {
                ActionSet::Table5
            } else {
                ActionSet::None
            },
            body: ArmParams::default()
                .with_dampers(g[3] / 10.0, g[4] / 10.0)
                .with_springs(g[5] / 10.0, g[6] / 10.0),
        }
    }
}

impl fmt::Display for Genome {
    /// The seven digits without separators, e.g. `0007845`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for g in self.0 {
            write!(f, "{g}")?;
        }
        Ok(())
    }
}

impl FromStr for Genome {
    type Err = GenomeError;

    /// Accepts seven integers separated by commas or spaces (`0,0,0,7,8,4,5`, `0, 0, 0, 7,
    /// 8, 4, 5`, `0 0 0 7 8 4 5`), or seven digits (`0007845`); a comma with no gene
    /// before or after it (`0,0,0,7,8,4,5,`) is refused, as is a sign other than `-`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        let parts: Vec<&str> = if t.contains(',') {
            t.split(',').map(str::trim).collect()
        } else if t.contains(char::is_whitespace) {
            t.split_whitespace().collect()
        } else {
            t.split_inclusive(|_| true).collect()
        };
        if parts.len() != GENOME_LEN {
            return Err(GenomeError::WrongLength {
                text: s.to_owned(),
                len: parts.len(),
            });
        }
        let mut genes = [0i64; GENOME_LEN];
        for (i, p) in parts.iter().enumerate() {
            let digits = p.strip_prefix('-').unwrap_or(p);
            let number = !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit());
            genes[i] = number.then(|| p.parse().ok()).flatten().ok_or_else(|| {
                GenomeError::NotAnInteger {
                    position: i + 1,
                    text: (*p).to_owned(),
                }
            })?;
        }
        Genome::from_ints(&genes)
    }
}

impl TryFrom<Vec<i64>> for Genome {
    type Error = GenomeError;
    fn try_from(v: Vec<i64>) -> Result<Self, Self::Error> {
        Genome::from_ints(&v)
    }
}

impl From<Genome> for Vec<i64> {
    fn from(g: Genome) -> Self {
        g.0.iter().map(|&x| i64::from(x)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_accepted_forms() {
        let want = Genome([1, 0, 1, 9, 0, 3, 2]);
        for s in [
            "1,0,1,9,0,3,2",
            "1 0 1 9 0 3 2",
            "1019032",
            " 1, 0, 1, 9, 0, 3, 2 ",
        ] {
            assert_eq!(s.parse::<Genome>().unwrap(), want, "{s}");
        }
    }

    #[test]
    fn rejects_bad_genomes_with_the_position() {
        let e = "0,0,0,7,8,4".parse::<Genome>().unwrap_err();
        assert!(matches!(e, GenomeError::WrongLength { len: 6, .. }), "{e}");
        let e = "0,0,2,7,8,4,5".parse::<Genome>().unwrap_err();
        assert_eq!(
            e,
            GenomeError::GeneOutOfRange {
                position: 3,
                value: 2,
                max: 1
            }
        );
        let e = "0,0,0,7,x,4,5".parse::<Genome>().unwrap_err();
        assert!(e.to_string().contains("gene 5"), "{e}");
        let e = "0,0,0,7,8,4,-1".parse::<Genome>().unwrap_err();
        assert!(e.to_string().contains("gene 7 = -1"), "{e}");
        assert!("00078450".parse::<Genome>().is_err());
        assert!("".parse::<Genome>().is_err());
        for s in [
            "0,0,0,7,8,4,5,",
            ",0,0,0,7,8,4,5",
            "0,0,,0,7,8,4",
            ",,,,,,",
            "0,0,0,+7,8,4,5",
        ] {
            assert!(s.parse::<Genome>().is_err(), "{s}");
        }
    }

    #[test]
    fn phenotype_of_the_papers_best_is_table7() {
        let p = Genome::PAPER_BEST.phenotype();
        assert_eq!(p.observed, Observed::NONE);
        assert_eq!(p.actions, ActionSet::None);
        assert_eq!(
            (p.body.c1, p.body.c2, p.body.k1, p.body.k2),
            (0.7, 0.8, 0.4, 0.5)
        );
        let learner: Genome = "1,1,1,0,0,0,0".parse().unwrap();
        assert_eq!(learner.phenotype().observed, Observed::ALL);
        assert_eq!(learner.phenotype().actions, ActionSet::Table5);
    }

    #[test]
    fn codes_are_unique() {
        let mut seen = std::collections::HashSet::new();
        for a in 0..2 {
            for b in 0..2 {
                for c in 0..2 {
                    for g in 0..10_000u32 {
                        let d = |k: u32| ((g / k) % 10) as u8;
                        let g = Genome([a, b, c, d(1000), d(100), d(10), d(1)]);
                        assert!(seen.insert(g.code()));
                    }
                }
            }
        }
        assert_eq!(seen.len(), 80_000);
    }

    #[test]
    fn serde_round_trip_validates() {
        let g = Genome::PAPER_BEST;
        let s = serde_json::to_string(&g).unwrap();
        assert_eq!(s, "[0,0,0,7,8,4,5]");
        assert_eq!(serde_json::from_str::<Genome>(&s).unwrap(), g);
        assert!(serde_json::from_str::<Genome>("[0,0,0,7,8,4,10]").is_err());
    }
}
