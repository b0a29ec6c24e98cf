//! # twolink-trainers
//!
//! The learners of the TwoLinkVE experiment: tabular Q-learning of the paper's equation (3)
//! over any observed-variable subset and action set, the seven-gene genome of Fig. 3, the
//! simple genetic algorithm of Table 6, and a whole run of it with its settings and
//! checkpoint. Physics and the task come from `twolink-env-core`; the `evolve` binary, its
//! run folders, files and figures live in `twolink-ve-app`.

mod error;
mod evolution;
mod fitness;
mod ga;
pub mod genes;
mod genome;
pub mod landscape;
mod lockstep;
mod qlearning;
mod qtable;
mod seeds;
mod simd;

pub use error::{GenomeError, TrainError};
pub use evolution::{
    CHECKPOINT_VERSION, Checkpoint, Evaluate, Evolution, EvolveSettings, GenerationRecord,
};
pub use fitness::{
    BatchCost, Evaluation, Evaluator, MAX_THREADS, MAX_TRIALS, evaluate_genome, genome_seed,
};
pub use ga::{Ga, GaConfig, GenerationStats, Learning, MAX_POPULATION, MAX_SETTING};
pub use genome::{ALLELES, GENOME_LEN, Genome};
pub use lockstep::{Job, learn_all};
pub use qlearning::{
    Budget, GreedyTrial, LearnConfig, LearnReport, Learner, Sample, learn, learn_for,
};
pub use qtable::{MAX_ACTIONS, QTable};
pub use seeds::{mix, splitmix64};
