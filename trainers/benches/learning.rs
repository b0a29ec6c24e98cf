//! Cost of one full learning step (physics, discretise, ε-greedy choice, update) of the
//! native learner, beside the plain anchor (row scanned every step, textbook physics), over
//! short learning runs; reported per simulated step. The last pair is eight runs learned one
//! after another and four at a time in lockstep, as the GA learns them.

#[path = "../tests/support/plain.rs"]
#[allow(dead_code, reason = "the bench times the textbook physics only")]
mod plain;
use plain::{Physics, plain_learn};

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use twolink_trainers::{Genome, Job, LearnConfig, Learner, learn, learn_all};

fn learning(c: &mut Criterion) {
    let mut g = c.benchmark_group("learning_step");
    let ga_learner = "1117845".parse::<Genome>().unwrap().phenotype();
    let cases = [
        (
            "9_actions_bare_arm_table8",
            Learner::paper_comparison(),
            2_000,
        ),
        ("100_actions_1117845_table5", ga_learner, 600),
    ];
    for (name, learner, trials) in cases {
        let cfg = LearnConfig {
            trials,
            ..LearnConfig::default()
        };
        let steps = learn(&learner, &cfg, 7, false).unwrap().figures.steps;
        g.throughput(Throughput::Elements(steps));
        g.bench_function(format!("native/{name}"), |b| {
            b.iter(|| black_box(learn(&learner, &cfg, 7, false).unwrap().figures.fitness))
        });
        let anchor_steps = plain_learn(&learner, &cfg, 7, Physics::Textbook)
            .unwrap()
            .steps;
        g.throughput(Throughput::Elements(anchor_steps));
        g.bench_function(format!("anchor_plain/{name}"), |b| {
            b.iter(|| {
                black_box(
                    plain_learn(&learner, &cfg, 7, Physics::Textbook)
                        .unwrap()
                        .steps,
                )
            })
        });
    }
    // Eight learning runs of a GA learner: one after another, and four at a time in
    // lockstep as the GA runs them (same reports).
    let learner = ga_learner;
    let cfg = LearnConfig {
        trials: 600,
        ..LearnConfig::default()
    };
    let jobs: Vec<Job> = (0..8).map(|seed| (learner, seed)).collect();
    let steps: u64 = learn_all(&jobs, &cfg)
        .iter()
        .flatten()
        .map(|r| r.figures.steps)
        .sum();
    g.throughput(Throughput::Elements(steps));
    g.bench_function("one_at_a_time/8_runs_1117845_table5", |b| {
        b.iter(|| {
            let runs = jobs.iter().map(|(l, seed)| learn(l, &cfg, *seed, false));
            black_box(runs.map(|r| r.unwrap().figures.fitness).sum::<i64>())
        })
    });
    g.bench_function("lockstep/8_runs_1117845_table5", |b| {
        b.iter(|| {
            black_box(
                learn_all(&jobs, &cfg)
                    .iter()
                    .flatten()
                    .map(|r| r.figures.fitness)
                    .sum::<i64>(),
            )
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = learning
}
criterion_main!(benches);
