//! The passive landscape: every body of the genome's gain grid (c1, c2, k1, k2 each 0.0 …
//! 0.9, 10 000 bodies) in one trial with no torque and no learning — where the springs and
//! dampers alone bring the arm to the target, where they let it fail, and where it is still
//! moving when the trial times out.
//!
//! Each body is the genome `0 0 0 c1 c2 k1 k2` evaluated for one trial by
//! [`evaluate_genome`], the same code `evolve eval --trials 1` runs; nothing of the task is
//! written a second time here.

use std::fmt::Write as _;

use rayon::prelude::*;
use serde::Serialize;
use twolink_env_core::Outcome;

use crate::error::TrainError;
use crate::fitness::{evaluate_genome, thread_pool};
use crate::genome::Genome;
use crate::qlearning::LearnConfig;

/// Values per gain (gene 4–7 alleles, tenths).
pub const GAIN_STEPS: u8 = 10;

/// How one passive trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Ending {
    /// All four variables reached the target box.
    Success,
    /// A variable left the allowed box.
    Failure,
    /// Neither within the trial's step limit.
    Timeout,
}

impl Ending {
    /// Its name in `landscape.csv`.
    pub const fn name(self) -> &'static str {
        match self {
            Ending::Success => "success",
            Ending::Failure => "failure",
            Ending::Timeout => "timeout",
        }
    }
}

/// One body of the landscape: a row of `landscape.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Body {
    /// The genome, learning-free (genes 1–3 are 0).
    pub genome: Genome,
    /// How its one trial ended.
    pub ending: Ending,
    /// Integration steps of the trial (one step is the task's `dt`, 1 ms by default): the
    /// step at which it succeeded or failed, or the step limit at a time-out.
    pub steps: u32,
}

impl Body {
    /// The four gains in tenths: c1, c2 (N·m·s/rad) and k1, k2 (N·m/rad) × 10.
    pub fn gains(&self) -> [u8; 4] {
        let g = self.genome.genes();
        [g[3], g[4], g[5], g[6]]
    }
}

/// Every body of the gain grid, in the order c1, c2, k1, k2 (k2 fastest), each learned for
/// one trial with `cfg` (its `trials` is ignored: one trial is the passive body's whole
/// fitness), on `threads` threads (0: one per core). The result does not depend on
/// `threads`.
pub fn passive_landscape(cfg: &LearnConfig, threads: usize) -> Result<Vec<Body>, TrainError> {
    let cfg = LearnConfig { trials: 1, ..*cfg };
    cfg.validate()?;
    let pool = thread_pool(threads)?;
    let n = u32::from(GAIN_STEPS);
    pool.install(|| {
        (0..n.pow(4))
            .into_par_iter()
            .map(|i| {
                let d = |k: u32| ((i / k) % n) as u8;
                let genome = Genome::new([0, 0, 0, d(n * n * n), d(n * n), d(n), d(1)])
                    .expect("gains below 10 by construction");
                body(genome, &cfg)
            })
            .collect()
    })
}

/// The one passive trial of a learning-free `genome`.
fn body(genome: Genome, cfg: &LearnConfig) -> Result<Body, TrainError> {
    // A learning-free genome's run is seed-free: one action, nothing random.
    let report = evaluate_genome(&genome, cfg, 0, false)?;
    let ending = match report.outcomes.first() {
        Some(Outcome::Success) => Ending::Success,
        Some(Outcome::Failure) => Ending::Failure,
        _ => Ending::Timeout,
    };
    Ok(Body {
        genome,
        ending,
        steps: u32::try_from(report.figures.steps).expect("one trial is at most u32::MAX steps"),
    })
}

/// Shares of success, failure and time-out (0…1), in that order.
pub fn shares(bodies: &[Body]) -> [f64; 3] {
    let n = bodies.len().max(1) as f64;
    let count = |e: Ending| bodies.iter().filter(|b| b.ending == e).count() as f64 / n;
    [Ending::Success, Ending::Failure, Ending::Timeout].map(count)
}

/// `landscape.csv`: c1, c2 (N·m·s/rad), k1, k2 (N·m/rad), outcome, and the trial's length
/// in integration steps.
pub fn landscape_csv(bodies: &[Body]) -> String {
    let mut s = String::from("c1,c2,k1,k2,outcome,steps\n");
    for b in bodies {
        let [c1, c2, k1, k2] = b.gains().map(|g| f64::from(g) / 10.0);
        let _ = writeln!(
            s,
            "{c1:.1},{c2:.1},{k1:.1},{k2:.1},{},{}",
            b.ending.name(),
            b.steps
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_body_succeeds_at_its_step_and_the_bare_arm_times_out() {
        let cfg = LearnConfig::default();
        let best = body(Genome::PAPER_BEST, &cfg).unwrap();
        assert_eq!((best.ending, best.steps), (Ending::Success, 2800));
        let bare = body(Genome::default(), &cfg).unwrap();
        assert_eq!((bare.ending, bare.steps), (Ending::Timeout, 10_000));
        let csv = landscape_csv(&[best, bare]);
        assert_eq!(
            csv,
            "c1,c2,k1,k2,outcome,steps\n0.7,0.8,0.4,0.5,success,2800\n\
             0.0,0.0,0.0,0.0,timeout,10000\n"
        );
    }

    #[test]
    fn a_thread_count_beyond_the_bound_is_refused_before_any_thread_starts() {
        let e = passive_landscape(&LearnConfig::default(), crate::MAX_THREADS + 1).unwrap_err();
        assert!(
            matches!(
                e,
                TrainError::InvalidSetting {
                    name: "threads",
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("from 0 to 1024"), "{e}");
    }
}
