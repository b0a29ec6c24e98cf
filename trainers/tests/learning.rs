//! The native learner against a plain re-statement of the model, and the reference numbers of docs/MODEL.md.

#[path = "support/plain.rs"]
#[allow(
    dead_code,
    reason = "the textbook physics is for the learning benchmark"
)]
mod plain;
use plain::{Physics, plain_learn};

use twolink_env_core::{ActionSet, Observed, Outcome};
use twolink_trainers::{
    Genome, LearnConfig, LearnReport, Learner, evaluate_genome, genome_seed, learn,
};

/// Learns natively and the plain way, holds every trial's outcome, the steps and the arm's
/// last state of the two to each other, and returns the native report.
fn assert_learns_as_plain(
    learner: &Learner,
    cfg: &LearnConfig,
    seed: u64,
    what: &str,
) -> LearnReport {
    let native = learn(learner, cfg, seed, true).unwrap();
    let plain = plain_learn(learner, cfg, seed, Physics::Native).unwrap();
    assert_eq!(native.outcomes, plain.outcomes, "{what}");
    assert_eq!(native.figures.steps, plain.steps, "{what}");
    let last = native.last_trial.as_ref().unwrap().last().unwrap().state;
    assert_eq!(last, plain.last, "{what}");
    native
}

#[test]
fn native_learner_equals_the_plain_statement_of_the_algorithm() {
    let cases = [
        ("1117845", 300),
        ("0017845", 200),
        ("1010000", 300),
        ("0110503", 300),
        ("1112290", 300),
    ];
    for (genes, trials) in cases {
        let learner = genes.parse::<Genome>().unwrap().phenotype();
        let cfg = LearnConfig {
            trials,
            ..LearnConfig::default()
        };
        assert_learns_as_plain(&learner, &cfg, 42, genes);
    }
    // The comparison learner with Table 8 actions.
    let learner = Learner::paper_comparison();
    let cfg = LearnConfig {
        trials: 400,
        ..LearnConfig::default()
    };
    assert_learns_as_plain(&learner, &cfg, 9, "comparison learner");
}

#[test]
fn learners_that_never_see_a_reward_equal_the_plain_statement() {
    // Bodies that time out in every trial, as many of the GA's do: their rows keep all
    // 100 actions tied at 0 (the learner reads the r-th tie as action r), and a few
    // failures leave rows with all but some actions tied. Every trial's outcome is the
    // same for any choice of actions here, so the arm's last state tells them apart.
    let cases = [
        ("0112722", 12, false),
        ("1112711", 12, false),
        ("0012817", 60, true),
    ];
    for (genes, trials, some_fail) in cases {
        let learner = genes.parse::<Genome>().unwrap().phenotype();
        let cfg = LearnConfig {
            trials,
            ..LearnConfig::default()
        };
        let native = assert_learns_as_plain(&learner, &cfg, 5, genes);
        assert_eq!(native.figures.successes, 0, "genome {genes}");
        assert_eq!(native.figures.failures > 0, some_fail, "genome {genes}");
    }
}

#[test]
fn the_passive_short_cut_is_exact() {
    // Without actions the full learning run and the single-trial short-cut agree on every
    // trial's outcome.
    for genes in [
        "0007845", "1107845", "0000000", "0005555", "1009900", "0109012",
    ] {
        let genome: Genome = genes.parse().unwrap();
        let p = genome.phenotype();
        assert_eq!(p.actions, ActionSet::None);
        let cfg = LearnConfig {
            trials: 40,
            ..LearnConfig::default()
        };
        let full = learn(&p, &cfg, genome_seed(3, &genome), false).unwrap();
        let short = evaluate_genome(&genome, &cfg, 3, false).unwrap();
        assert_eq!(full.outcomes, short.outcomes, "{genes}");
        assert_eq!(full.figures.fitness, short.figures.fitness, "{genes}");
        assert_eq!(
            short.figures.steps * 40,
            full.figures.steps,
            "{genes}: steps of one trial"
        );
    }
}

#[test]
fn reference_numbers_of_the_evolved_and_the_still_body() {
    let cfg = LearnConfig::default();
    let best = evaluate_genome(&Genome::PAPER_BEST, &cfg, 0, true).unwrap();
    assert_eq!(best.figures.fitness, 2_000_000);
    assert_eq!(
        (
            best.figures.successes,
            best.figures.failures,
            best.figures.timeouts
        ),
        (20_000, 0, 0)
    );
    assert_eq!(best.figures.steps, 2_800);
    let trial = best.last_trial.unwrap();
    assert_eq!(trial.len(), 2_800);
    assert!((trial.last().unwrap().t - 2.8).abs() < 1e-9);
    assert_eq!(Outcome::of(&trial.last().unwrap().state), Outcome::Success);

    let still = evaluate_genome(&"0000000".parse().unwrap(), &cfg, 0, false).unwrap();
    assert_eq!(still.figures.fitness, 0);
    assert_eq!(still.figures.timeouts, 20_000);
}

#[test]
fn the_comparison_learner_learns_fast_then_plateaus() {
    // Reference numbers: success rate about 0.1 over trials 1–1 000, about 0.6 over 1 001–2 000,
    // later about 0.8–0.9, about 40 million steps in all (one seed; seeds vary).
    let cfg = LearnConfig::default();
    let r = learn(&Learner::paper_comparison(), &cfg, 0, false).unwrap();
    let rate = r.success_rate(1000);
    eprintln!(
        "success rate per 1000 trials: {rate:?}; {} steps",
        r.figures.steps
    );
    assert!(rate[0].1 < 0.4, "first 1000 trials: {}", rate[0].1);
    assert!(
        (0.4..0.85).contains(&rate[1].1),
        "trials 1001–2000: {}",
        rate[1].1
    );
    let late: f64 = rate[10..].iter().map(|x| x.1).sum::<f64>() / 10.0;
    assert!((0.7..0.95).contains(&late), "trials 10 001–20 000: {late}");
    assert!(
        (30_000_000..55_000_000).contains(&r.figures.steps),
        "{} steps",
        r.figures.steps
    );
    assert_eq!(
        r.figures.fitness,
        100 * (i64::from(r.figures.successes) - i64::from(r.figures.failures))
    );
}

#[test]
fn observed_subsets_set_the_table_size() {
    assert_eq!(Observed::ALL.n_states(), 10_000);
    let cfg = LearnConfig {
        trials: 5,
        ..LearnConfig::default()
    };
    for genes in ["1017845", "0117845", "0017845", "1117845"] {
        let g: Genome = genes.parse().unwrap();
        let r = evaluate_genome(&g, &cfg, 1, false).unwrap();
        assert_eq!(r.outcomes.len(), 5);
        assert_eq!(
            r.figures.successes + r.figures.failures + r.figures.timeouts,
            5
        );
    }
}

#[test]
fn bad_learning_settings_are_named() {
    let learner = Learner::paper_comparison();
    for (cfg, name) in [
        (
            LearnConfig {
                trials: 0,
                ..LearnConfig::default()
            },
            "`trials`",
        ),
        (
            LearnConfig {
                alpha: f64::NAN,
                ..LearnConfig::default()
            },
            "`alpha`",
        ),
        (
            LearnConfig {
                gamma: 1.5,
                ..LearnConfig::default()
            },
            "`gamma`",
        ),
        (
            LearnConfig {
                epsilon: -0.1,
                ..LearnConfig::default()
            },
            "`epsilon`",
        ),
    ] {
        let e = learn(&learner, &cfg, 0, false).unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
    }
}
