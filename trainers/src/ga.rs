//! The simple genetic algorithm of Table 6: roulette-wheel selection, one-point crossover,
//! per-gene mutation, optional elitism (docs/MODEL.md, the GA).
//!
//! The GA is driven ask/tell style: [`Ga::population`] gives the genomes to evaluate and
//! [`Ga::tell`] takes their fitness and breeds the next generation. The random numbers of
//! generation g come from a generator seeded by `(seed, g)` alone, so a run resumed from any
//! generation continues exactly as an uninterrupted one.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{TrainError, in_range};
use crate::genome::{ALLELES, GENOME_LEN, Genome};
use crate::seeds::mix;

/// The largest population a run takes (2^20 individuals): a generation is held in memory
/// several times over, and a larger one would not fit a common machine.
pub const MAX_POPULATION: usize = 1 << 20;

/// The largest seed or generation count a run takes (2^63 − 1): the largest integer a TOML
/// file holds, so that a run's `config.toml` reads back as the run.
pub const MAX_SETTING: u64 = i64::MAX as u64;

/// Settings of the GA (Table 6; mutation and roulette as docs/MODEL.md words them).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaConfig {
    /// Individuals per generation (default: 100).
    pub population: usize,
    /// Generations, the first included (default: 100).
    pub generations: usize,
    /// Probability that a selected pair is crossed at one point (default: 0.3).
    pub crossover: f64,
    /// Probability that a gene mutates to a uniformly random other allele (default: 0.1).
    pub mutation: f64,
    /// Best individuals copied unchanged into the next generation (default: 0; the paper
    /// names no elitism).
    pub elitism: usize,
    /// What evolution may do with gene 3 (may act, i.e. learn): breed it freely (default,
    /// the paper) or hold it at one allele. Left out of a written config when free, so the
    /// files of runs made before it existed stay as they are.
    #[serde(skip_serializing_if = "Learning::is_free")]
    pub learning: Learning,
}

/// Gene 3 in a run: free to evolve, or fixed for every individual of every generation (the
/// ablation of the paper's claim that evolution switches learning off).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Learning {
    /// Gene 3 evolves like every other gene (the paper).
    #[default]
    Free,
    /// Gene 3 is 0 for all: bodies only, nothing learns.
    Off,
    /// Gene 3 is 1 for all: every individual learns.
    On,
}

impl Learning {
    /// The names `--learning` and a config file accept.
    pub const NAMES: &'static str = "free, off or on";

    /// Whether gene 3 evolves (the default).
    pub fn is_free(&self) -> bool {
        *self == Learning::Free
    }

    /// The allele gene 3 is held at, if it is held.
    pub const fn fixed_allele(self) -> Option<u8> {
        match self {
            Learning::Free => None,
            Learning::Off => Some(0),
            Learning::On => Some(1),
        }
    }
}

impl std::fmt::Display for Learning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Learning::Free => "free",
            Learning::Off => "off",
            Learning::On => "on",
        })
    }
}

impl std::str::FromStr for Learning {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        [Learning::Free, Learning::Off, Learning::On]
            .into_iter()
            .find(|l| l.to_string() == s)
            .ok_or_else(|| format!("expected {}, got `{s}`", Self::NAMES))
    }
}

/// Index of gene 3 (may act) in a genome.
const ACT_GENE: usize = 2;

impl Default for GaConfig {
    fn default() -> Self {
        Self {
            population: 100,
            generations: 100,
            crossover: 0.3,
            mutation: 0.1,
            elitism: 0,
            learning: Learning::Free,
        }
    }
}

impl GaConfig {
    /// Checks population from 1 to [`MAX_POPULATION`], generations from 1 to 2⁶³ − 1 (what
    /// a TOML file holds), probabilities in
    /// [0, 1] and elitism ≤ population.
    pub fn validate(&self) -> Result<(), TrainError> {
        if self.population == 0 || self.population > MAX_POPULATION {
            return Err(TrainError::InvalidSetting {
                name: "population",
                value: self.population.to_string(),
                expected: "a whole number from 1 to 1048576",
            });
        }
        if self.generations == 0 || self.generations as u64 > MAX_SETTING {
            return Err(TrainError::InvalidSetting {
                name: "generations",
                value: self.generations.to_string(),
                expected: "a whole number from 1 to 9223372036854775807 (the largest integer a TOML \
                           file holds)",
            });
        }
        for (name, p) in [("crossover", self.crossover), ("mutation", self.mutation)] {
            in_range(name, p, 0.0, 1.0, "a probability in [0, 1]")?;
        }
        if self.elitism > self.population {
            return Err(TrainError::InvalidSetting {
                name: "elitism",
                value: self.elitism.to_string(),
                expected: "an integer no larger than the population",
            });
        }
        Ok(())
    }
}

/// One generation's figures (a row of `generations.csv`, timing aside).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GenerationStats {
    /// Generation number, from 1.
    pub generation: usize,
    /// Mean fitness of the population.
    pub mean_fitness: f64,
    /// Best fitness.
    pub best_fitness: i64,
    /// Worst fitness.
    pub min_fitness: i64,
    /// The first individual with the best fitness.
    pub best_genome: Genome,
    /// Individuals whose gene 3 gives them actions, i.e. that learn.
    pub learners: usize,
    /// Distinct genomes in the population.
    pub unique_genomes: usize,
}

impl GenerationStats {
    /// Figures of a population and its fitness (same order).
    pub fn of(generation: usize, population: &[Genome], fitness: &[i64]) -> Self {
        // The best is the first of the highest fitness, as in the elites' order of `breed`.
        let (best_i, &best) = (fitness.iter().enumerate())
            .min_by_key(|&(i, &f)| (std::cmp::Reverse(f), i))
            .unwrap_or((0, &i64::MIN));
        let mut unique = population.to_vec();
        unique.sort_unstable();
        unique.dedup();
        Self {
            generation,
            mean_fitness: fitness.iter().map(|&f| f as f64).sum::<f64>() / fitness.len() as f64,
            best_fitness: best,
            min_fitness: fitness.iter().copied().min().unwrap_or(i64::MAX),
            best_genome: population[best_i],
            learners: population.iter().filter(|g| g.learns()).count(),
            unique_genomes: unique.len(),
        }
    }
}

/// The GA's state: the current generation and its population.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ga {
    config: GaConfig,
    seed: u64,
    generation: usize,
    population: Vec<Genome>,
}

impl Ga {
    /// Generation 1: `population` genomes with every gene drawn uniformly from its alleles.
    pub fn new(config: GaConfig, seed: u64) -> Result<Self, TrainError> {
        config.validate()?;
        let mut rng = generation_rng(seed, 1);
        let population = (0..config.population)
            .map(|_| {
                let mut g = ALLELES.map(|n| rng.random_range(0..n));
                if let Some(a) = config.learning.fixed_allele() {
                    g[ACT_GENE] = a;
                }
                Genome::new(g).expect("alleles in range by construction")
            })
            .collect();
        Ok(Self {
            config,
            seed,
            generation: 1,
            population,
        })
    }

    /// Rebuilds a GA at a given generation, e.g. from a checkpoint.
    pub fn from_parts(
        config: GaConfig,
        seed: u64,
        generation: usize,
        population: Vec<Genome>,
    ) -> Result<Self, TrainError> {
        config.validate()?;
        if population.len() != config.population {
            return Err(TrainError::PopulationSize {
                got: population.len(),
                expected: config.population,
            });
        }
        if let Some(a) = config.learning.fixed_allele()
            && let Some(g) = population.iter().find(|g| g.genes()[ACT_GENE] != a)
        {
            return Err(TrainError::InvalidSetting {
                name: "population",
                value: format!("with genome {g}"),
                expected: match config.learning {
                    Learning::On => "gene 3 = 1 in every genome (learning = on)",
                    _ => "gene 3 = 0 in every genome (learning = off)",
                },
            });
        }
        Ok(Self {
            config,
            seed,
            generation,
            population,
        })
    }

    /// The current generation, from 1.
    pub const fn generation(&self) -> usize {
        self.generation
    }

    /// Whether the last generation has been told its fitness.
    pub const fn finished(&self) -> bool {
        self.generation > self.config.generations
    }

    /// The genomes of the current generation, to be evaluated.
    pub fn population(&self) -> &[Genome] {
        &self.population
    }

    /// Takes the fitness of the current population (same order), returns its figures and
    /// breeds the next generation.
    pub fn tell(&mut self, fitness: &[i64]) -> Result<GenerationStats, TrainError> {
        if fitness.len() != self.population.len() {
            return Err(TrainError::FitnessCount {
                got: fitness.len(),
                expected: self.population.len(),
            });
        }
        let weights = roulette_weights(fitness)?;
        let stats = GenerationStats::of(self.generation, &self.population, fitness);
        self.generation += 1;
        let mut rng = generation_rng(self.seed, self.generation);
        self.population = breed(&self.config, &self.population, fitness, &weights, &mut rng);
        Ok(stats)
    }
}

fn generation_rng(seed: u64, generation: usize) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(mix(seed, generation as u64))
}

/// Roulette wheel on `F − F_min`; uniform when every weight is zero.
fn roulette(weights: &[u64], total: u64, rng: &mut ChaCha8Rng) -> usize {
    if total == 0 {
        return rng.random_range(0..weights.len());
    }
    let mut r = rng.random_range(0..total);
    for (i, &w) in weights.iter().enumerate() {
        if r < w {
            return i;
        }
        r -= w;
    }
    unreachable!("r < total = sum of weights")
}

/// Mutates each gene with probability `p`; a held gene 3 (`hold_act`) never mutates and
/// draws no random number.
fn mutate(g: &mut [u8; GENOME_LEN], p: f64, hold_act: bool, rng: &mut ChaCha8Rng) {
    for (i, (x, n)) in g.iter_mut().zip(ALLELES).enumerate() {
        if hold_act && i == ACT_GENE {
            continue;
        }
        if rng.random_bool(p) {
            // A uniformly random allele other than the current one.
            let other = rng.random_range(0..n - 1);
            *x = if other >= *x { other + 1 } else { other };
        }
    }
}

/// The roulette's weights `F − F_min` and their sum, in checked arithmetic: fitness
/// values so far apart that the sum does not fit 64 bits are refused, not wrapped.
fn roulette_weights(fitness: &[i64]) -> Result<(Vec<u64>, u64), TrainError> {
    let f_min = *fitness.iter().min().ok_or(TrainError::FitnessCount {
        got: 0,
        expected: 1,
    })?;
    let too_far = |f: i64| TrainError::InvalidSetting {
        name: "fitness",
        value: format!("{f} with a minimum of {f_min}"),
        expected: "fitness values whose distances to the generation's minimum add up to at most 18446744073709551615",
    };
    let mut total = 0u64;
    let mut weights = Vec::with_capacity(fitness.len());
    for &f in fitness {
        // f ≥ f_min, so the difference is 0 or more and fits 64 unsigned bits.
        let w = (i128::from(f) - i128::from(f_min)) as u64;
        total = total.checked_add(w).ok_or_else(|| too_far(f))?;
        weights.push(w);
    }
    Ok((weights, total))
}

fn breed(
    config: &GaConfig,
    parents: &[Genome],
    fitness: &[i64],
    (weights, total): &(Vec<u64>, u64),
    rng: &mut ChaCha8Rng,
) -> Vec<Genome> {
    let (weights, total) = (weights.as_slice(), *total);
    let n = parents.len();
    let mut next = Vec::with_capacity(n + 1);
    // Elites first, in order of fitness (ties: lower index first).
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| (std::cmp::Reverse(fitness[i]), i));
    next.extend(order.iter().take(config.elitism).map(|&i| parents[i]));
    while next.len() < n {
        let mut a = parents[roulette(weights, total, rng)].genes();
        let mut b = parents[roulette(weights, total, rng)].genes();
        if rng.random_bool(config.crossover) {
            // The cut falls uniformly between two genes.
            let cut = rng.random_range(1..GENOME_LEN);
            a[cut..].swap_with_slice(&mut b[cut..]);
        }
        // Crossover cannot change a held gene 3 (both parents carry the same allele).
        let hold = config.learning.fixed_allele().is_some();
        mutate(&mut a, config.mutation, hold, rng);
        mutate(&mut b, config.mutation, hold, rng);
        next.push(Genome::new(a).expect("alleles in range"));
        next.push(Genome::new(b).expect("alleles in range"));
    }
    next.truncate(n);
    next
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;

    #[test]
    fn mutation_always_changes_the_gene_and_covers_other_alleles() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut seen = [[false; 10]; GENOME_LEN];
        for _ in 0..2000 {
            let mut g = [1, 0, 1, 5, 0, 9, 3];
            let before = g;
            mutate(&mut g, 1.0, false, &mut rng);
            for i in 0..GENOME_LEN {
                assert_ne!(g[i], before[i]);
                assert!(g[i] < ALLELES[i]);
                seen[i][usize::from(g[i])] = true;
            }
        }
        for i in 3..GENOME_LEN {
            assert_eq!(seen[i].iter().filter(|&&s| s).count(), 9, "gene {i}");
        }
    }

    #[test]
    fn roulette_follows_the_weights() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let w = [0u64, 1, 3];
        let mut counts = [0u32; 3];
        for _ in 0..40_000 {
            counts[roulette(&w, 4, &mut rng)] += 1;
        }
        assert_eq!(counts[0], 0, "the worst individual has weight 0");
        let ratio = f64::from(counts[2]) / f64::from(counts[1]);
        assert!((2.8..3.2).contains(&ratio), "{counts:?}");
        let mut uniform = [0u32; 3];
        for _ in 0..30_000 {
            uniform[roulette(&[0, 0, 0], 0, &mut rng)] += 1;
        }
        assert!(
            uniform.iter().all(|&c| (9_000..11_000).contains(&c)),
            "{uniform:?}"
        );
    }

    #[test]
    fn elites_survive_and_the_population_keeps_its_size() {
        let cfg = GaConfig {
            population: 7,
            elitism: 2,
            mutation: 1.0,
            ..GaConfig::default()
        };
        let mut ga = Ga::new(cfg, 5).unwrap();
        let fitness = [5, 9, 1, 9, 0, 3, 2];
        let before = ga.population().to_vec();
        let stats = ga.tell(&fitness).unwrap();
        assert_eq!(stats.best_fitness, 9);
        assert_eq!(stats.best_genome, before[1]);
        assert_eq!(stats.min_fitness, 0);
        assert_eq!(ga.population().len(), 7);
        assert_eq!(&ga.population()[..2], &[before[1], before[3]]);
        assert_eq!(ga.generation(), 2);
        assert!(ga.tell(&[1, 2]).is_err());
    }

    #[test]
    fn the_same_seed_breeds_the_same_generations() {
        let run = |seed| {
            let mut ga = Ga::new(GaConfig::default(), seed).unwrap();
            for _ in 0..5 {
                let f: Vec<i64> = ga
                    .population()
                    .iter()
                    .map(|g| i64::from(g.code() % 1000))
                    .collect();
                ga.tell(&f).unwrap();
            }
            ga.population().to_vec()
        };
        assert_eq!(run(11), run(11));
        assert_ne!(run(11), run(12));
    }

    /// Runs `generations` generations of a GA that crosses and mutates as much as it can, with
    /// made-up fitness, and returns every population.
    fn populations(learning: Learning, seed: u64, generations: usize) -> Vec<Vec<Genome>> {
        let cfg = GaConfig {
            population: 30,
            crossover: 1.0,
            mutation: 0.5,
            learning,
            ..GaConfig::default()
        };
        let mut ga = Ga::new(cfg, seed).unwrap();
        let mut all = vec![ga.population().to_vec()];
        for _ in 0..generations {
            let f: Vec<i64> = ga
                .population()
                .iter()
                .map(|g| i64::from(g.code() % 997))
                .collect();
            ga.tell(&f).unwrap();
            all.push(ga.population().to_vec());
        }
        all
    }

    #[test]
    fn a_held_gene_3_never_breeds_the_other_allele() {
        for seed in 0..20 {
            for (learning, allele) in [(Learning::Off, 0), (Learning::On, 1)] {
                for (g, pop) in populations(learning, seed, 15).iter().enumerate() {
                    for genome in pop {
                        assert_eq!(
                            genome.genes()[ACT_GENE],
                            allele,
                            "{learning}, seed {seed}, generation {}: {genome}",
                            g + 1
                        );
                    }
                }
            }
            // Free: both alleles occur (so the check above could fail), and every other gene
            // still mutates under a held gene 3.
            let free = populations(Learning::Free, seed, 15);
            let acts: std::collections::HashSet<u8> =
                free.iter().flatten().map(|g| g.genes()[ACT_GENE]).collect();
            assert_eq!(acts.len(), 2, "seed {seed}");
            let off = populations(Learning::Off, seed, 15);
            let gains: std::collections::HashSet<u8> =
                off.iter().flatten().map(|g| g.genes()[6]).collect();
            assert_eq!(gains.len(), 10, "seed {seed}");
        }
    }

    #[test]
    fn a_checkpointed_population_must_hold_gene_3() {
        let cfg = GaConfig {
            population: 2,
            learning: Learning::Off,
            ..GaConfig::default()
        };
        let pop = vec![Genome::PAPER_BEST, "1110000".parse().unwrap()];
        let e = Ga::from_parts(cfg, 0, 3, pop.clone()).unwrap_err();
        assert!(e.to_string().contains("1110000"), "{e}");
        let free = GaConfig {
            learning: Learning::Free,
            ..cfg
        };
        assert!(Ga::from_parts(free, 0, 3, pop).is_ok());
    }

    #[test]
    fn learning_names_round_trip_and_bad_ones_are_named() {
        for l in [Learning::Free, Learning::Off, Learning::On] {
            assert_eq!(l.to_string().parse::<Learning>(), Ok(l));
        }
        let e = "sometimes".parse::<Learning>().unwrap_err();
        assert_eq!(e, "expected free, off or on, got `sometimes`");
    }

    #[test]
    fn bad_settings_are_named() {
        let e = GaConfig {
            population: 0,
            ..GaConfig::default()
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("`population`"), "{e}");
        let e = GaConfig {
            crossover: 1.5,
            ..GaConfig::default()
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("`crossover` = 1.5"), "{e}");
    }
}
