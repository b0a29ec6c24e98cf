//! The continuous observation bounds hold for every integrator at every accepted time step,
//! the terminal observation included; a body and time step whose one step could leave the
//! float32 range are refused; time limits convert to step counts with checks.

use twolink_env_core::{
    ActionMode, ArmParams, Env, EnvConfig, EnvError, Integrator, ObsMode, TaskParams, max_steps_for,
};

fn config(integrator: Integrator, dt: f64, k: f64, c: (f64, f64)) -> EnvConfig {
    EnvConfig {
        params: ArmParams::default()
            .with_springs(k, k)
            .with_dampers(c.0, c.1),
        task: TaskParams {
            dt,
            max_steps: 400,
            ..TaskParams::default()
        },
        integrator,
        obs_mode: ObsMode::Continuous,
        action_mode: ActionMode::Continuous,
        start_noise: 0.15,
        ..EnvConfig::default()
    }
}

#[test]
fn every_integrator_stays_inside_its_bounds_at_every_time_step() {
    let mut checked = 0;
    for integrator in [Integrator::SemiImplicitEuler, Integrator::Rk4] {
        for dt in [1e-4, 1e-3, 0.01, 0.05, 0.1, 0.3] {
            for (k, c) in [
                (0.0, (0.0, 0.0)),
                (0.0, (0.7, 0.8)),
                (0.9, (0.9, 0.9)),
                (5.0, (3.0, 0.0)),
            ] {
                let cfg = config(integrator, dt, k, c);
                let bounds = cfg.obs_bounds().unwrap();
                let mut e = Env::new(cfg).unwrap();
                e.seed(7);
                for trial in 0..40 {
                    e.reset();
                    let tau = [[0.5, 0.5], [-0.5, 0.5], [0.5, -0.5], [-0.5, -0.5]][trial % 4];
                    loop {
                        let st = e.step(tau);
                        let s = e.arm().state().to_array();
                        for (x, &(lo, hi)) in s.iter().zip(&bounds) {
                            assert!(
                                lo <= *x && *x <= hi,
                                "{integrator} dt {dt} k {k} c {c:?}: {x} outside [{lo}, {hi}]"
                            );
                        }
                        checked += 1;
                        if st.done() {
                            break;
                        }
                    }
                }
            }
        }
    }
    assert!(checked > 10_000, "{checked}");
}

#[test]
fn the_euler_bounds_are_those_of_before() {
    // The default env's box is unchanged: rates within about [-1.6, 1.4] rad/s.
    let b = EnvConfig {
        obs_mode: ObsMode::Continuous,
        ..EnvConfig::default()
    }
    .obs_bounds()
    .unwrap();
    assert!(
        (b[2].0 + 1.6).abs() < 0.1 && (b[2].1 - 1.4).abs() < 0.1,
        "{b:?}"
    );
}

#[test]
fn a_step_that_could_overflow_is_refused() {
    for (dt, c) in [(1e30, 0.0), (0.001, 1e300), (1e200, 1.0)] {
        for integrator in [Integrator::SemiImplicitEuler, Integrator::Rk4] {
            let cfg = config(integrator, dt, 0.0, (c, c));
            match cfg.validate() {
                Err(EnvError::StepTooLong { dt: d, body, .. }) => {
                    assert!(d == dt && body.c1 == c, "{dt}, {body:?}");
                }
                other => panic!("dt {dt}, c {c}: {other:?}"),
            }
            assert!(Env::new(cfg).is_err());
        }
    }
}

#[test]
fn time_limits_become_step_counts_or_errors() {
    assert_eq!(max_steps_for(10.0, 0.001), Ok(10_000));
    assert_eq!(max_steps_for(2.5, 1.0), Ok(2));
    assert_eq!(max_steps_for(0.001, 0.001), Ok(1));
    for (max_time, dt) in [
        (10.0, 1e-308),
        (1.7e308, 0.001),
        (f64::NAN, 0.001),
        (10.0, 0.0),
        (10.0, f64::NAN),
        (10.0, -1.0),
        (0.0, 0.001),
        (f64::INFINITY, 0.001),
    ] {
        let e = max_steps_for(max_time, dt).unwrap_err();
        assert!(
            e.to_string().contains("max_time") || e.to_string().contains("dt"),
            "{e}"
        );
    }
}
