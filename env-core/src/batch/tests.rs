//! Tests of the env's options (frame skip, start noise, snapshots, observation modes) and of
//! the vector env, each of whose sub-envs is held to a single [`crate::Env`], on any number
//! of threads, and which refuses bad actions before anything moves.

use super::*;
use crate::Step;
use crate::actions::ActionSet;
use crate::modes::ObsMode;
use crate::observation::Observed;
use crate::task::Outcome;

fn passive() -> EnvConfig {
    EnvConfig {
        params: ArmParams::default()
            .with_dampers(0.7, 0.8)
            .with_springs(0.4, 0.5),
        action_mode: ActionMode::Discrete(ActionSet::None),
        obs_mode: ObsMode::Index,
        ..EnvConfig::default()
    }
}

#[test]
fn frame_skip_sums_rewards_and_stops_at_the_end() {
    let mut one = Env::new(passive()).unwrap();
    let mut skip = Env::new(EnvConfig {
        frame_skip: 7,
        ..passive()
    })
    .unwrap();
    one.reset();
    skip.reset();
    let mut n = 0;
    let last = loop {
        let s = skip.step([0.0, 0.0]);
        n += 1;
        if s.done() {
            break s;
        }
    };
    // The evolved body succeeds at step 2 800 (docs/MODEL.md, reference numbers); 2 800 = 7·400.
    assert_eq!(n, 400);
    assert_eq!(skip.arm().steps(), 2800);
    assert_eq!(last.outcome, Outcome::Success);
    assert_eq!(last.reward, 100.0);
    loop {
        if one.step([0.0, 0.0]).done() {
            break;
        }
    }
    assert_eq!(one.arm().state(), skip.arm().state());
}

#[test]
fn start_noise_is_seeded_and_bounded() {
    let cfg = EnvConfig {
        start_noise: 0.05,
        ..EnvConfig::default()
    };
    let (mut a, mut b) = (Env::new(cfg).unwrap(), Env::new(cfg).unwrap());
    a.seed(7);
    b.seed(7);
    for _ in 0..10 {
        let (sa, sb) = (*a.reset(), *b.reset());
        assert_eq!(sa, sb);
        for (x, x0) in sa.to_array().iter().zip(ArmState::PAPER_START.to_array()) {
            assert!((x - x0).abs() <= 0.05);
        }
    }
    b.seed(8);
    assert_ne!(a.reset(), b.reset());
}

#[test]
fn a_snapshot_continues_exactly() {
    let cfg = EnvConfig {
        start_noise: 0.01,
        ..EnvConfig::default()
    };
    let mut a = Env::new(cfg).unwrap();
    a.seed(3);
    a.reset();
    for _ in 0..100 {
        a.step([0.3, -0.3]);
    }
    let (s, n, rng) = a.snapshot();
    let mut b = Env::new(cfg).unwrap();
    b.restore(s, n, rng).unwrap();
    for _ in 0..50 {
        assert_eq!(a.step([0.0, 0.3]), b.step([0.0, 0.3]));
    }
    assert_eq!(a.reset(), b.reset());
    assert_eq!(a.arm().steps(), 0);
}

#[test]
fn observations_stay_within_their_bounds() {
    // Full torque in the worst directions from many starts: every observation, the
    // terminal ones included, lies within the bounds.
    for (k, c) in [(0.0, 0.0), (0.9, 0.9), (0.4, 0.0)] {
        let cfg = EnvConfig {
            params: ArmParams::default().with_springs(k, k).with_dampers(c, c),
            obs_mode: ObsMode::Continuous,
            action_mode: ActionMode::Continuous,
            start_noise: 0.15,
            ..EnvConfig::default()
        };
        let bounds = cfg.obs_bounds().unwrap();
        let mut e = Env::new(cfg).unwrap();
        e.seed(1);
        for trial in 0..200 {
            e.reset();
            let tau = [[0.5, 0.5], [-0.5, 0.5], [0.5, -0.5], [-0.5, -0.5]][trial % 4];
            loop {
                let st = e.step(tau);
                for (x, &(lo, hi)) in e.arm().state().to_array().iter().zip(&bounds) {
                    assert!(lo <= *x && *x <= hi, "{x} outside [{lo}, {hi}]");
                }
                if st.done() {
                    break;
                }
            }
        }
        assert!(bounds[2].0 > -5.0 && bounds[2].1 < 5.0, "{bounds:?}");
    }
}

#[test]
fn reset_to_rejects_a_start_outside_the_box() {
    let mut e = Env::new(EnvConfig::default()).unwrap();
    assert!(
        e.reset_to(ArmState::from_array([0.0, 0.7, 0.0, 0.0]))
            .is_err()
    );
    assert!(
        e.reset_to(ArmState::from_array([0.0, f64::NAN, 0.0, 0.0]))
            .is_err()
    );
    assert!(
        e.reset_to(ArmState::from_array([0.0, 0.1, -0.9, 0.0]))
            .is_ok()
    );
}

#[test]
fn observations_follow_the_mode() {
    let s = ArmState::from_array([0.0, 0.2, -0.5, 0.69]);
    let mut obs = [0i64; 4];
    for (obs_mode, observed, want) in [
        (ObsMode::Discrete, Observed::ALL, vec![5, 6, 3, 8]),
        (ObsMode::Index, Observed::ALL, vec![5638]),
        (ObsMode::Discrete, Observed::NONE, vec![0]),
        (
            ObsMode::Discrete,
            Observed {
                angles: false,
                rates: true,
            },
            vec![3, 8],
        ),
    ] {
        let mut e = Env::new(EnvConfig {
            obs_mode,
            observed,
            ..EnvConfig::default()
        })
        .unwrap();
        e.reset_to(s).unwrap();
        let w = e.config().obs_width();
        e.write_int_obs(&mut obs[..w]);
        assert_eq!(&obs[..w], &want[..]);
    }
    let mut e = Env::new(EnvConfig {
        obs_mode: ObsMode::Continuous,
        ..EnvConfig::default()
    })
    .unwrap();
    e.reset_to(s).unwrap();
    let mut f = [0f32; 4];
    e.write_float_obs(&mut f);
    assert_eq!(f, [0.0, 0.2, -0.5, 0.69]);
}

/// Integer observations and the per-sub-env outputs of a batch's steps.
struct IntOut {
    obs: Vec<i64>,
    r: Vec<f64>,
    te: Vec<bool>,
    tr: Vec<bool>,
}

impl IntOut {
    /// Buffers for the sub-envs of `b`, filled by a reset of it.
    fn reset(b: &mut Batch, seeds: Option<&[u64]>) -> Self {
        let n = b.len();
        let mut out = Self {
            obs: vec![0; n * b.obs_width()],
            r: vec![0.0; n],
            te: vec![false; n],
            tr: vec![false; n],
        };
        b.reset(seeds, ObsBuf::Int(&mut out.obs)).unwrap();
        out
    }

    /// One step of `b` under discrete actions.
    fn step(&mut self, b: &mut Batch, acts: &[i64]) {
        b.step(
            Actions::Discrete(acts),
            Outputs {
                obs: ObsBuf::Int(&mut self.obs),
                reward: &mut self.r,
                terminated: &mut self.te,
                truncated: &mut self.tr,
            },
        )
        .unwrap();
    }

    /// What sub-env `i` reported: reward, terminated, truncated.
    fn of(&self, i: usize) -> (f64, bool, bool) {
        (self.r[i], self.te[i], self.tr[i])
    }
}

fn run_batch(n: usize, threads: usize, steps: usize) -> (Vec<i64>, Vec<f64>, Vec<bool>) {
    let cfgs: Vec<EnvConfig> = (0..n)
        .map(|i| EnvConfig {
            params: ArmParams::default()
                .with_springs(0.1 * (i % 10) as f64, 0.5)
                .with_dampers(0.8, 0.1 * (i % 7) as f64),
            start_noise: 0.02,
            ..EnvConfig::default()
        })
        .collect();
    let mut b = Batch::new(&cfgs, threads).unwrap();
    let seeds: Vec<u64> = (0..n as u64).collect();
    let mut out = IntOut::reset(&mut b, Some(&seeds));
    let mut sum_r = vec![0.0; n];
    let mut ends = vec![false; n];
    for t in 0..steps {
        let acts: Vec<i64> = (0..n).map(|i| ((i + t / 50) % 9) as i64).collect();
        out.step(&mut b, &acts);
        for i in 0..n {
            sum_r[i] += out.r[i];
            ends[i] |= out.te[i];
        }
    }
    (out.obs, sum_r, ends)
}

#[test]
fn batch_is_the_same_on_any_thread_count() {
    let n = PARALLEL_MIN + 37;
    let a = run_batch(n, 1, 600);
    let b = run_batch(n, 2, 600);
    assert_eq!(a, b);
    assert!(a.2.iter().any(|&e| e), "some sub-env should end");
}

/// The single env's side of one batch step of its sub-env, with next-step autoreset:
/// a reset if its last trial ended (the batch then reports reward 0, neither
/// terminated nor truncated), else a step under `tau`. Returns what the batch must
/// report, and the step if there was one.
fn single_side(
    e: &mut Env,
    pending: &mut bool,
    tau: impl FnOnce(&Env) -> [f64; 2],
) -> ((f64, bool, bool), Option<Step>) {
    if std::mem::take(pending) {
        e.reset();
        return ((0.0, false, false), None);
    }
    let s = e.step(tau(e));
    *pending = s.done();
    ((s.reward, s.outcome.is_terminal(), s.truncated), Some(s))
}

/// Steps a batch and the same sub-envs as single [`Env`]s side by side for `steps`
/// steps of varied actions, checking that every output and state agree exactly.
fn agree_with_single_envs(cfgs: &[EnvConfig], threads: usize, steps: usize) -> usize {
    let n = cfgs.len();
    let mut b = Batch::new(cfgs, threads).unwrap();
    let mut singles: Vec<Env> = cfgs.iter().map(|c| Env::new(*c).unwrap()).collect();
    let seeds: Vec<u64> = (0..n as u64).map(|i| 100 + i).collect();
    let w = b.obs_width();
    let int = cfgs[0].obs_mode.is_integer();
    let (mut oi, mut of) = (vec![0i64; n * w], vec![0f32; n * w]);
    if int {
        b.reset(Some(&seeds), ObsBuf::Int(&mut oi)).unwrap();
    } else {
        b.reset(Some(&seeds), ObsBuf::Float(&mut of)).unwrap();
    }
    for (e, &s) in singles.iter_mut().zip(&seeds) {
        e.seed(s);
        e.reset();
    }
    let (mut r, mut te, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
    let mut need_reset = vec![false; n];
    let mut ends = 0;
    let (mut want_i, mut want_f) = (vec![0i64; w], vec![0f32; w]);
    for t in 0..steps {
        let disc: Vec<i64> = (0..n)
            .map(|i| {
                let k = b.shared.pairs.len().max(1);
                ((i * 7 + t / 13) % k) as i64
            })
            .collect();
        let cont: Vec<f64> = (0..2 * n)
            .map(|j| 0.7 * (((j * 5 + t / 17) % 9) as f64 / 4.0 - 1.0))
            .collect();
        let actions = match cfgs[0].action_mode {
            ActionMode::Discrete(_) => Actions::Discrete(&disc),
            ActionMode::Continuous => Actions::Continuous(&cont),
        };
        let obs = if int {
            ObsBuf::Int(&mut oi)
        } else {
            ObsBuf::Float(&mut of)
        };
        b.step(
            actions,
            Outputs {
                obs,
                reward: &mut r,
                terminated: &mut te,
                truncated: &mut tr,
            },
        )
        .unwrap();
        for i in 0..n {
            let (want, step) = single_side(&mut singles[i], &mut need_reset[i], |e| {
                match cfgs[0].action_mode {
                    ActionMode::Discrete(_) => e.discrete_torque(disc[i]).unwrap(),
                    ActionMode::Continuous => {
                        e.continuous_torque([cont[2 * i], cont[2 * i + 1]]).unwrap()
                    }
                }
            });
            ends += usize::from(step.is_some_and(|s| s.done()));
            assert_eq!((r[i], te[i], tr[i]), want, "sub-env {i}, step {t}");
            let e = b.env(i).unwrap();
            assert_eq!(e.arm().state(), singles[i].arm().state());
            assert_eq!(e.arm().steps(), singles[i].arm().steps());
            if int {
                singles[i].write_int_obs(&mut want_i);
                assert_eq!(&oi[i * w..(i + 1) * w], &want_i[..]);
            } else {
                singles[i].write_float_obs(&mut want_f);
                assert_eq!(&of[i * w..(i + 1) * w], &want_f[..]);
            }
        }
    }
    ends
}

#[test]
fn batch_matches_single_envs_in_every_mode() {
    use crate::integrator::Integrator;
    let observed = Observed::EVERY;
    let mut cases = Vec::new();
    for obs_mode in [ObsMode::Discrete, ObsMode::Index, ObsMode::Continuous] {
        for o in observed {
            cases.push((obs_mode, o, ActionMode::default(), Integrator::default(), 1));
        }
    }
    cases.push((
        ObsMode::Continuous,
        Observed::ALL,
        ActionMode::Continuous,
        Integrator::Rk4,
        1,
    ));
    cases.push((
        ObsMode::Index,
        Observed::ALL,
        ActionMode::Discrete(ActionSet::Table5),
        Integrator::default(),
        7,
    ));
    cases.push((
        ObsMode::Discrete,
        Observed::ALL,
        ActionMode::Discrete(ActionSet::None),
        Integrator::Rk4,
        3,
    ));
    for (obs_mode, observed, action_mode, integrator, frame_skip) in cases {
        let cfgs: Vec<EnvConfig> = (0..5)
            .map(|i| EnvConfig {
                params: ArmParams::default()
                    .with_springs(0.2 * i as f64, 0.5)
                    .with_dampers(0.7, 0.15 * i as f64),
                task: crate::task::TaskParams {
                    // Short trials: truncations happen too.
                    max_steps: 400,
                    ..Default::default()
                },
                integrator,
                observed,
                obs_mode,
                action_mode,
                frame_skip,
                start_noise: 0.05,
            })
            .collect();
        let ends = agree_with_single_envs(&cfgs, 1, 1500);
        assert!(
            ends >= 5,
            "{obs_mode}/{action_mode}: only {ends} trials ended"
        );
    }
}

/// `n` sub-envs of short trials; body `body(i)` for sub-env `i`.
fn bodies_cfgs(n: usize, body: impl Fn(usize) -> ArmParams) -> Vec<EnvConfig> {
    (0..n)
        .map(|i| EnvConfig {
            params: body(i),
            task: crate::task::TaskParams {
                max_steps: 400,
                ..Default::default()
            },
            start_noise: 0.05,
            ..EnvConfig::default()
        })
        .collect()
}

#[test]
fn batch_matches_single_envs_with_many_distinct_bodies_or_one() {
    use crate::integrator::Integrator;
    // Up to 80 distinct bodies, repeated in a large batch; or one body for all.
    let distinct = |i: usize| {
        let x = (i % 80) as f64;
        ArmParams::default()
            .with_springs(0.013 * x, 0.9 - 0.011 * x)
            .with_dampers(0.2 + 0.007 * x, 0.017 * x)
    };
    let same = |_| ArmParams::default().with_springs(0.4, 0.5);
    for (n, threads) in [(61, 1), (PARALLEL_MIN + 7, 2)] {
        for (many, integrator) in [
            (true, Integrator::default()),
            (true, Integrator::Rk4),
            (false, Integrator::default()),
            (false, Integrator::Rk4),
        ] {
            let cfgs: Vec<EnvConfig> = bodies_cfgs(n, |i| if many { distinct(i) } else { same(i) })
                .into_iter()
                .map(|c| EnvConfig { integrator, ..c })
                .collect();
            let b = Batch::new(&cfgs, threads).unwrap();
            assert_eq!(b.bodies.entries(), if many { n.min(80) } else { 1 });
            let steps = if n > 100 { 450 } else { 1200 };
            let ends = agree_with_single_envs(&cfgs, threads, steps);
            assert!(ends >= n, "{n} sub-envs: only {ends} trials ended");
        }
    }
}

#[test]
fn bodies_changed_between_steps_match_single_envs() {
    let n = 9;
    let cfgs = bodies_cfgs(n, |i| {
        ArmParams::default().with_springs(0.1 * (i % 3) as f64, 0.5)
    });
    let mut b = Batch::new(&cfgs, 1).unwrap();
    let mut singles: Vec<Env> = cfgs.iter().map(|c| Env::new(*c).unwrap()).collect();
    let seeds: Vec<u64> = (0..n as u64).collect();
    let mut out = IntOut::reset(&mut b, Some(&seeds));
    for (e, &s) in singles.iter_mut().zip(&seeds) {
        e.seed(s);
        e.reset();
    }
    let mut need_reset = vec![false; n];
    for t in 0..3000 {
        if t % 250 == 100 {
            // A new body for some, another sub-env's body for others, the same for one.
            for i in 0..n {
                let p = match (i + t / 250) % 4 {
                    0 => ArmParams::default().with_dampers(0.01 * t as f64 / 250.0, 0.3),
                    1 => *singles[(i + 1) % n].arm().params(),
                    2 => *singles[i].arm().params(),
                    _ => continue,
                };
                b.set_params(i, p).unwrap();
                singles[i].set_params(p).unwrap();
            }
            assert!(b.bodies.entries() <= n + 1, "{}", b.bodies.entries());
        }
        let acts: Vec<i64> = (0..n).map(|i| ((i + t / 40) % 9) as i64).collect();
        out.step(&mut b, &acts);
        for i in 0..n {
            let (want, _) = single_side(&mut singles[i], &mut need_reset[i], |e| {
                e.discrete_torque(acts[i]).unwrap()
            });
            assert_eq!(out.of(i), want, "sub-env {i}, step {t}");
            assert_eq!(b.states().nth(i).unwrap(), singles[i].arm().state());
            assert_eq!(b.configs().nth(i).unwrap(), singles[i].config());
        }
    }
}

#[test]
fn batch_matches_single_envs_with_next_step_autoreset() {
    let cfg = EnvConfig {
        start_noise: 0.03,
        ..passive()
    };
    let n = 3;
    let mut b = Batch::new(&[cfg; 3], 1).unwrap();
    let mut singles: Vec<Env> = (0..n).map(|_| Env::new(cfg).unwrap()).collect();
    let seeds = [11u64, 12, 13];
    let mut out = IntOut::reset(&mut b, Some(&seeds));
    for (e, &s) in singles.iter_mut().zip(&seeds) {
        e.seed(s);
        e.reset();
    }
    let mut need_reset = vec![false; n];
    let mut resets = 0;
    for _ in 0..7000 {
        out.step(&mut b, &[0, 0, 0]);
        for i in 0..n {
            let (want, step) = single_side(&mut singles[i], &mut need_reset[i], |_| [0.0; 2]);
            resets += usize::from(step.is_none());
            assert_eq!(out.of(i), want);
            assert_eq!(b.states().nth(i).unwrap(), singles[i].arm().state());
        }
    }
    assert!(resets >= 3);
}

#[test]
fn sub_envs_must_share_their_step_settings() {
    let a = EnvConfig::default();
    for b in [
        EnvConfig { frame_skip: 2, ..a },
        EnvConfig {
            integrator: crate::integrator::Integrator::Rk4,
            ..a
        },
        EnvConfig {
            obs_mode: ObsMode::Index,
            ..a
        },
    ] {
        let err = Batch::new(&[a, a, b], 1).unwrap_err();
        assert_eq!(err.index, 2);
        assert!(err.to_string().contains("of sub-env 0"), "{err}");
    }
    let noisy = EnvConfig {
        start_noise: 0.1,
        ..a
    };
    assert_eq!(Batch::new(&[a, noisy], 1).unwrap_err().index, 1);
    // Bodies may differ.
    let b = EnvConfig {
        params: ArmParams::default().with_springs(0.3, 0.1),
        ..a
    };
    assert!(Batch::new(&[a, b], 1).is_ok());
    // A bad body is named as a bad body, even sub-env 0's (a NaN is unequal to itself).
    let nan = EnvConfig {
        params: ArmParams::default().with_springs(f64::NAN, 0.1),
        ..a
    };
    let err = Batch::new(&[nan, a], 1).unwrap_err();
    assert_eq!(err.index, 0);
    assert!(err.to_string().contains("`k1` = NaN"), "{err}");
}

#[test]
fn bad_actions_are_reported_before_anything_moves() {
    let mut b = Batch::new(&[EnvConfig::default(); 2], 1).unwrap();
    let mut obs = vec![0i64; 8];
    b.reset(None, ObsBuf::Int(&mut obs)).unwrap();
    let (mut r, mut te, mut tr) = (vec![0.0; 2], vec![false; 2], vec![false; 2]);
    let mut refused = |b: &mut Batch, actions| {
        let outputs = Outputs {
            obs: ObsBuf::Int(&mut obs),
            reward: &mut r,
            terminated: &mut te,
            truncated: &mut tr,
        };
        b.step(actions, outputs).unwrap_err()
    };
    let err = refused(&mut b, Actions::Discrete(&[3, 9]));
    assert_eq!(err.index, 1);
    assert_eq!(b.env(0).unwrap().arm().steps(), 0);
    let err = refused(&mut b, Actions::Continuous(&[0.0, 0.0, 0.0, 0.0]));
    assert!(err.to_string().contains("action"));
}

#[test]
fn names_parse() {
    assert_eq!("index".parse::<ObsMode>().unwrap(), ObsMode::Index);
    assert!("bins".parse::<ObsMode>().is_err());
    assert_eq!(
        "continuous".parse::<ActionMode>().unwrap(),
        ActionMode::Continuous
    );
    assert_eq!(
        "table5".parse::<ActionMode>().unwrap(),
        ActionMode::Discrete(ActionSet::Table5)
    );
    let e = "table9".parse::<ActionMode>().unwrap_err().to_string();
    assert!(e.contains("table9") && e.contains("continuous"), "{e}");
}
