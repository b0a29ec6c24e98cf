//! A learning run on an env-step budget, and its greedy trials, against runs of whole trials.

use twolink_env_core::Arm;
use twolink_trainers::{
    Budget, Genome, Job, LearnConfig, Learner, TrainError, learn, learn_all, learn_for,
};

fn cfg(trials: u32) -> LearnConfig {
    LearnConfig {
        trials,
        ..LearnConfig::default()
    }
}

/// The finished trials of a budget run are the first trials of a run of whole trials, and
/// the budget is spent to the step.
#[test]
fn a_budget_run_is_a_prefix_of_a_run_of_trials() {
    let learner = Learner::paper_comparison();
    let full = learn(&learner, &cfg(300), 5, false).unwrap();
    assert_eq!(full.lengths.len(), 300);
    assert_eq!(
        full.lengths.iter().map(|&k| u64::from(k)).sum::<u64>(),
        full.figures.steps
    );
    for steps in [
        1,
        999,
        10_000,
        full.figures.steps / 3,
        full.figures.steps - 1,
        full.figures.steps,
    ] {
        let budget = Budget {
            steps,
            greedy_every: None,
        };
        let cut = learn_for(&learner, &cfg(u32::MAX), 5, &budget).unwrap();
        let n = cut.outcomes.len();
        assert_eq!(cut.figures.steps, steps, "budget {steps}");
        assert_eq!(cut.outcomes[..], full.outcomes[..n], "budget {steps}");
        assert_eq!(cut.lengths[..], full.lengths[..n], "budget {steps}");
        // Every trial that fits is finished; the next one did not.
        let used: u64 = full.lengths[..n].iter().map(|&k| u64::from(k)).sum();
        assert!(used <= steps);
        if n < full.lengths.len() {
            assert!(used + u64::from(full.lengths[n]) > steps, "budget {steps}");
        }
        assert!(cut.greedy.is_empty());
    }
    // The trial cap binds before the budget.
    let capped = learn_for(
        &learner,
        &cfg(40),
        5,
        &Budget {
            steps: u64::MAX,
            greedy_every: None,
        },
    )
    .unwrap();
    assert_eq!(capped.outcomes[..], full.outcomes[..40]);
    assert_eq!(
        capped.figures.steps,
        full.lengths[..40]
            .iter()
            .map(|&k| u64::from(k))
            .sum::<u64>()
    );
}

/// Greedy trials do not change what is learned; they fall at every multiple of the interval
/// and once at the end, as SB3's evaluation callback places its evaluations.
#[test]
fn greedy_trials_are_placed_like_sb3_evaluations_and_learn_nothing() {
    let learner = Learner::paper_comparison();
    let plain = Budget {
        steps: 250_000,
        greedy_every: None,
    };
    let watched = Budget {
        steps: 250_000,
        greedy_every: Some(60_000),
    };
    let a = learn_for(&learner, &cfg(u32::MAX), 3, &plain).unwrap();
    let b = learn_for(&learner, &cfg(u32::MAX), 3, &watched).unwrap();
    assert_eq!(a.outcomes, b.outcomes);
    assert_eq!(a.lengths, b.lengths);
    let at: Vec<u64> = b.greedy.iter().map(|g| g.env_steps).collect();
    assert_eq!(at, [60_000, 120_000, 180_000, 240_000, 250_000]);
    for g in &b.greedy {
        assert!(g.steps >= 1 && g.steps <= 10_000, "{g:?}");
    }
    // A budget that is a multiple of the interval gets no second trial at the end.
    let even = Budget {
        steps: 240_000,
        greedy_every: Some(60_000),
    };
    let c = learn_for(&learner, &cfg(u32::MAX), 3, &even).unwrap();
    let at: Vec<u64> = c.greedy.iter().map(|g| g.env_steps).collect();
    assert_eq!(at, [60_000, 120_000, 180_000, 240_000]);
    assert_eq!(c.greedy[..], b.greedy[..4]);
}

/// A body that cannot act is tried greedily as it moves alone: its greedy trial is its
/// passive trial.
#[test]
fn the_greedy_trial_of_a_body_that_cannot_act_is_its_passive_trial() {
    for genes in ["0000000", "0007845", "0009999", "0003311"] {
        let learner = genes.parse::<Genome>().unwrap().phenotype();
        let budget = Budget {
            steps: 30_000,
            greedy_every: Some(30_000),
        };
        let r = learn_for(&learner, &cfg(u32::MAX), 0, &budget).unwrap();
        let c = LearnConfig::default();
        let mut arm = Arm::new(learner.body, c.task, c.integrator).unwrap();
        let outcome = loop {
            let step = arm.step([0.0, 0.0]);
            if step.done() {
                break step.outcome;
            }
        };
        assert_eq!(r.greedy.len(), 1, "{genes}");
        assert_eq!(r.greedy[0].outcome, outcome, "{genes}");
        assert_eq!(r.greedy[0].steps, arm.steps(), "{genes}");
    }
}

/// The GA's lockstep learner reports the same trial lengths as the single learner.
#[test]
fn the_lockstep_learner_reports_the_same_lengths() {
    let genomes = ["1117845", "1017845", "0117845", "1112290", "0110503"];
    let jobs: Vec<Job> = genomes
        .iter()
        .enumerate()
        .map(|(i, g)| (g.parse::<Genome>().unwrap().phenotype(), i as u64 + 1))
        .collect();
    let c = cfg(150);
    for ((learner, seed), report) in jobs.iter().zip(learn_all(&jobs, &c)) {
        let report = report.unwrap();
        let alone = learn(learner, &c, *seed, false).unwrap();
        assert_eq!(report.lengths, alone.lengths);
        assert_eq!(report.outcomes, alone.outcomes);
    }
}

#[test]
fn a_budget_or_interval_of_zero_is_refused_by_name() {
    let learner = Learner::paper_comparison();
    for (steps, every, name) in [(0, None, "budget"), (10, Some(0), "greedy_every")] {
        let budget = Budget {
            steps,
            greedy_every: every,
        };
        match learn_for(&learner, &cfg(10), 0, &budget) {
            Err(TrainError::InvalidSetting { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{other:?}"),
        }
    }
}
