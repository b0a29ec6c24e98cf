//! The genes of a run, generation by generation: the share of the population that observes
//! the angles (gene 1), the rates (gene 2) and may act (gene 3), and the spread of the four
//! gains (genes 4–7) — `genes.csv` and `genes.png` of a run folder.
//!
//! A checkpoint holds the current population only. The earlier ones follow from it: the GA
//! draws the random numbers of generation g from `(seed, g)` alone and breeds from the
//! fitness of the population, and the checkpoint keeps the fitness of every genome the run
//! evaluated. So the populations are replayed from generation 1 with the run's own seed and
//! fitness, no learning needed; each replayed generation must give the figures its
//! `generations.csv` row holds, and the last must breed the checkpoint's population, or the
//! replay is refused.

use std::fmt::Write as _;

use serde::Serialize;

use crate::error::TrainError;
use crate::evolution::{EvolveSettings, GenerationRecord};
use crate::ga::Ga;
use crate::genome::{ALLELES, Genome};

/// The populations of generations 1 to `history.len()`, replayed with the run's seed and
/// the fitness `fitness_of` gives every genome; `next` is the population bred after the
/// last of them (the checkpoint's), checked when given.
pub fn replay_populations(
    settings: &EvolveSettings,
    history: &[GenerationRecord],
    next: Option<&[Genome]>,
    fitness_of: impl Fn(&Genome) -> Option<i64>,
) -> Result<Vec<Vec<Genome>>, TrainError> {
    let refuse = |generation: usize, expected: &'static str| TrainError::InvalidSetting {
        name: "history",
        value: format!("generation {generation}"),
        expected,
    };
    let mut ga = Ga::new(settings.ga, settings.seed)?;
    let mut out = Vec::with_capacity(history.len());
    for row in history {
        let population = ga.population().to_vec();
        let fitness = population
            .iter()
            .map(&fitness_of)
            .collect::<Option<Vec<i64>>>()
            .ok_or_else(|| {
                refuse(
                    row.stats.generation,
                    "a known fitness for every genome of the replayed population",
                )
            })?;
        let stats = ga.tell(&fitness)?;
        if stats != row.stats {
            return Err(refuse(
                row.stats.generation,
                "a replay with the run's seed that gives the recorded figures",
            ));
        }
        out.push(population);
    }
    if let Some(next) = next
        && next != ga.population()
    {
        return Err(refuse(
            history.len() + 1,
            "a replay that breeds the checkpoint's population",
        ));
    }
    Ok(out)
}

/// Mean, standard deviation (of the population, not of a sample), least and greatest value
/// of one gain over a population, in its unit (N·m·s/rad or N·m/rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub sd: f64,
    /// Least value.
    pub min: f64,
    /// Greatest value.
    pub max: f64,
}

/// One generation's genes: a row of `genes.csv`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GeneRow {
    /// Generation, from 1.
    pub generation: usize,
    /// Share of the population (0…1) with gene 1 = 1: observes q1, q2.
    pub observes_angles: f64,
    /// Share with gene 2 = 1: observes q̇1, q̇2.
    pub observes_rates: f64,
    /// Share with gene 3 = 1: may act, i.e. learns.
    pub acts: f64,
    /// c1, c2 (N·m·s/rad), k1, k2 (N·m/rad).
    pub gains: [Spread; 4],
    /// Share of each value 0.0 … 0.9 of each gain (c1, c2, k1, k2).
    pub gain_shares: [[f64; 10]; 4],
}

impl GeneRow {
    /// The genes of one generation's population.
    pub fn of(generation: usize, population: &[Genome]) -> Self {
        let n = population.len().max(1) as f64;
        let share = |i: usize| population.iter().filter(|g| g.genes()[i] == 1).count() as f64 / n;
        let gains = std::array::from_fn(|k| {
            let values: Vec<f64> = population
                .iter()
                .map(|g| f64::from(g.genes()[3 + k]) / 10.0)
                .collect();
            let mean = values.iter().sum::<f64>() / n;
            let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
            Spread {
                mean,
                sd: var.sqrt(),
                min: values.iter().copied().fold(f64::INFINITY, f64::min),
                max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            }
        });
        let mut gain_shares = [[0.0; 10]; 4];
        for g in population {
            for (shares, &v) in gain_shares.iter_mut().zip(&g.genes()[3..]) {
                shares[usize::from(v)] += 1.0 / n;
            }
        }
        debug_assert!(ALLELES[3..].iter().all(|&a| a == 10));
        Self {
            generation,
            observes_angles: share(0),
            observes_rates: share(1),
            acts: share(2),
            gains,
            gain_shares,
        }
    }
}

/// The rows of every replayed generation.
pub fn gene_rows(populations: &[Vec<Genome>]) -> Vec<GeneRow> {
    populations
        .iter()
        .enumerate()
        .map(|(i, p)| GeneRow::of(i + 1, p))
        .collect()
}

/// Names of the gains, in genome order.
pub const GAIN_NAMES: [&str; 4] = ["c1", "c2", "k1", "k2"];

/// `genes.csv`: per generation the three shares, then mean, sd, min and max of each gain.
pub fn genes_csv(rows: &[GeneRow]) -> String {
    let mut s = String::from("generation,observes_angles,observes_rates,acts");
    for g in GAIN_NAMES {
        let _ = write!(s, ",{g}_mean,{g}_sd,{g}_min,{g}_max");
    }
    s.push('\n');
    for r in rows {
        let _ = write!(
            s,
            "{},{},{},{}",
            r.generation, r.observes_angles, r.observes_rates, r.acts
        );
        for g in &r.gains {
            let _ = write!(s, ",{:.4},{:.4},{:.1},{:.1}", g.mean, g.sd, g.min, g.max);
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_counts_alleles_and_gains() {
        let pop: Vec<Genome> = ["0007845", "1110000", "0109999", "0000000"]
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        let r = GeneRow::of(3, &pop);
        assert_eq!(
            (r.observes_angles, r.observes_rates, r.acts),
            (0.25, 0.5, 0.25)
        );
        let c1 = r.gains[0];
        assert!((c1.mean - 0.4).abs() < 1e-12, "{c1:?}");
        assert_eq!((c1.min, c1.max), (0.0, 0.9));
        assert!((c1.sd - 0.165_f64.sqrt()).abs() < 1e-12, "{c1:?}");
        assert_eq!(r.gain_shares[0][0], 0.5);
        assert_eq!(r.gain_shares[3][9], 0.25);
        let csv = genes_csv(&[r]);
        assert!(csv.starts_with("generation,observes_angles,observes_rates,acts,c1_mean,c1_sd"));
        assert!(
            csv.lines()
                .nth(1)
                .unwrap()
                .starts_with("3,0.25,0.5,0.25,0.4000,")
        );
    }
}
