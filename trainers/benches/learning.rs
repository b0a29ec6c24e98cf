//! Cost of one full learning step (physics, discretise, ε-greedy choice, update) of the
//! native learner, beside the plain anchor (row scanned every step, textbook physics), over
//! short learning runs; reported per simulated step.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use twolink_trainers::reference::{Physics, plain_learn};
use twolink_trainers::{Genome, LearnConfig, Learner, learn};

fn learning(c: &mut Criterion) {
    let mut g = c.benchmark_group("learning_step");
    let p = "1117845".parse::<Genome>().unwrap().phenotype();
    let cases = [
        (
            "9_actions_bare_arm_table8",
            Learner::paper_comparison(),
            2_000,
        ),
        (
            "100_actions_1117845_table5",
            Learner {
                body: p.body,
                observed: p.observed,
                actions: p.actions,
            },
            600,
        ),
    ];
    for (name, learner, trials) in cases {
        let cfg = LearnConfig {
            trials,
            ..LearnConfig::default()
        };
        let steps = learn(&learner, &cfg, 7, false).unwrap().steps;
        g.throughput(Throughput::Elements(steps));
        g.bench_function(format!("native/{name}"), |b| {
            b.iter(|| black_box(learn(&learner, &cfg, 7, false).unwrap().fitness))
        });
        let (_, anchor_steps) = plain_learn(&learner, &cfg, 7, Physics::Textbook).unwrap();
        g.throughput(Throughput::Elements(anchor_steps));
        g.bench_function(format!("anchor_plain/{name}"), |b| {
            b.iter(|| black_box(plain_learn(&learner, &cfg, 7, Physics::Textbook).unwrap().1))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = learning
}
criterion_main!(benches);
