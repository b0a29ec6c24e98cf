//! Cost of one physics step and of one classified task step.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use twolink_env_core::{Arm, ArmParams, ArmState, Dynamics, Integrator, Observed, TaskParams};

fn physics(c: &mut Criterion) {
    let body = ArmParams::default()
        .with_dampers(0.7, 0.8)
        .with_springs(0.4, 0.5);
    let dynamics = Dynamics::new(&body).unwrap();
    let mut g = c.benchmark_group("physics");
    for integrator in [Integrator::SemiImplicitEuler, Integrator::Rk4] {
        g.bench_function(format!("integrate/{integrator}"), |b| {
            let mut s = ArmState::PAPER_START;
            b.iter(|| {
                integrator.step(&dynamics, &mut s, black_box([0.1, -0.1]), 0.001);
                black_box(&s);
            })
        });
    }
    g.bench_function("arm_step+index/semi-implicit-euler", |b| {
        let mut arm = Arm::new(body, TaskParams::default(), Integrator::default()).unwrap();
        b.iter(|| {
            let st = arm.step(black_box([0.0, 0.0]));
            if st.done() {
                arm.reset();
            }
            black_box(Observed::ALL.index(arm.state()))
        })
    });
    g.finish();
}

criterion_group!(benches, physics);
criterion_main!(benches);
