//! Cost of one [`Batch::step`] per sub-env: the vector env's native work, without Python.
//! Table 8 actions drawn once, all four bins observed, at batch sizes that fit in the cache
//! and sizes that do not, on one thread and on two; every sub-env with the same body, and
//! (`distinct_bodies`) every sub-env with its own.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use twolink_env_core::{Actions, ArmParams, Batch, EnvConfig, ObsBuf, Outputs, splitmix64};

fn batch(c: &mut Criterion) {
    let same =
        [(256, 1), (4096, 1), (4096, 2), (65_536, 1), (65_536, 2)].map(|(n, t)| (n, t, false));
    for (n, threads, distinct) in same
        .into_iter()
        .chain([(65_536, 1, true), (65_536, 2, true)])
    {
        let mut g = c.benchmark_group(if distinct {
            "batch_step_distinct_bodies"
        } else {
            "batch_step"
        });
        let cfgs: Vec<EnvConfig> = (0..n)
            .map(|i| EnvConfig {
                params: if distinct {
                    let x = i as f64 / n as f64;
                    ArmParams::default()
                        .with_springs(0.5 * x, 0.2)
                        .with_dampers(0.3, x)
                } else {
                    ArmParams::default()
                },
                start_noise: 0.05,
                ..EnvConfig::default()
            })
            .collect();
        let mut b = Batch::new(&cfgs, threads).unwrap();
        let seeds: Vec<u64> = (0..n as u64).collect();
        let mut obs = vec![0i64; 4 * n];
        let (mut r, mut te, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
        b.reset(Some(&seeds), ObsBuf::Int(&mut obs)).unwrap();
        let mut x = 1u64;
        let acts: Vec<Vec<i64>> = (0..8)
            .map(|_| {
                (0..n)
                    .map(|_| {
                        x = splitmix64(x);
                        (x % 9) as i64
                    })
                    .collect()
            })
            .collect();
        g.throughput(Throughput::Elements(n as u64));
        let id = BenchmarkId::new(format!("threads_{threads}"), n);
        let mut t = 0;
        g.bench_function(id, |bench| {
            bench.iter(|| {
                t += 1;
                b.step(
                    Actions::Discrete(&acts[t & 7]),
                    Outputs {
                        obs: ObsBuf::Int(&mut obs),
                        reward: &mut r,
                        terminated: &mut te,
                        truncated: &mut tr,
                    },
                )
                .unwrap();
                black_box(&obs);
            })
        });
        g.finish();
    }
}

criterion_group!(benches, batch);
criterion_main!(benches);
