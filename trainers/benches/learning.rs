//! Cost of one full learning step (physics, discretise, ε-greedy choice, update), measured
//! over short learning runs and reported per simulated step.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use twolink_trainers::{Genome, LearnConfig, Learner, learn};

fn learning(c: &mut Criterion) {
    let mut g = c.benchmark_group("learning_step");
    let genome: Genome = "1,1,1,7,8,4,5".parse().unwrap();
    let p = genome.phenotype();
    let cases = [
        ("table8_bare_arm_9_actions", Learner::paper_comparison()),
        (
            "table5_1117845_100_actions",
            Learner {
                body: p.body,
                observed: p.observed,
                actions: p.actions,
            },
        ),
    ];
    for (name, learner) in cases {
        let cfg = LearnConfig {
            trials: 2_000,
            ..LearnConfig::default()
        };
        let steps = learn(&learner, &cfg, 7, false).unwrap().steps;
        g.throughput(Throughput::Elements(steps));
        g.bench_function(name, |b| {
            b.iter(|| black_box(learn(&learner, &cfg, 7, false).unwrap().fitness))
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
