//! Q-learning written the plain way, as docs/MODEL.md words it: a flat table whose row is scanned
//! at every step. It is the oracle the native learner is tested against (trial for trial,
//! drawing the same random numbers) and, with textbook physics, the "naive implementation"
//! anchor of the learning benchmark, which includes this file too. It is no part of the
//! library: it is slow on purpose.

use rand::{Rng, RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use twolink_env_core::{Arm, ArmState, Dynamics, Outcome};

use twolink_trainers::{LearnConfig, Learner, TrainError};

/// Explore when a uniform `u64` draw is below ε · 2⁶⁴ (every draw, at ε = 1).
fn epsilon_threshold(epsilon: f64) -> u64 {
    if epsilon >= 1.0 {
        u64::MAX
    } else {
        (epsilon * 18_446_744_073_709_551_616.0) as u64
    }
}

/// Which physics the plain learner steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Physics {
    /// The project's [`Arm`]: results equal the native learner's exactly.
    Native,
    /// Inertia matrix and bias as matrices, a linear solve and the C library's sine and
    /// cosine at every step, then semi-implicit Euler: what a first implementation does.
    Textbook,
}

/// What a plain learning run gives.
#[derive(Debug, Clone, PartialEq)]
pub struct PlainRun {
    /// Outcome of every trial, in order (`Running` marks a timeout).
    pub outcomes: Vec<Outcome>,
    /// Integration steps simulated.
    pub steps: u64,
    /// The arm's state at the end of the last trial: it tells apart runs whose outcomes
    /// agree (learners that time out in every trial).
    pub last: ArmState,
}

/// Runs `cfg.trials` trials the plain way.
pub fn plain_learn(
    learner: &Learner,
    cfg: &LearnConfig,
    seed: u64,
    physics: Physics,
) -> Result<PlainRun, TrainError> {
    cfg.validate()?;
    let n_a = learner.actions.len();
    let pairs = learner.actions.pairs();
    let mut q = vec![0.0f64; learner.observed.n_states() * n_a];
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let explore_below = epsilon_threshold(cfg.epsilon);
    let mut arm = Arm::new(learner.body, cfg.task, cfg.integrator)?;
    let dynamics = Dynamics::new(&learner.body)?;
    let (mut outcomes, mut steps) = (Vec::with_capacity(cfg.trials as usize), 0u64);
    let mut last = cfg.task.start;
    let row_max = |q: &[f64], s: usize| {
        q[s * n_a..(s + 1) * n_a]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    };
    for _ in 0..cfg.trials {
        arm.reset();
        let mut state: ArmState = cfg.task.start;
        let mut k = 0u32;
        let mut s = learner.observed.index(&state);
        loop {
            let a = if rng.next_u64() < explore_below {
                rng.random_range(0..n_a)
            } else {
                let max = row_max(&q, s);
                let ties: Vec<usize> = (0..n_a).filter(|&a| q[s * n_a + a] == max).collect();
                if ties.len() == 1 {
                    ties[0]
                } else {
                    ties[rng.random_range(0..ties.len() as u32) as usize]
                }
            };
            let (outcome, truncated) = match physics {
                Physics::Native => {
                    let st = arm.step(pairs[a]);
                    state = *arm.state();
                    (st.outcome, st.truncated)
                }
                Physics::Textbook => {
                    let acc = dynamics.acceleration_reference(&state, pairs[a]);
                    state.dq1 += acc.x * cfg.task.dt;
                    state.dq2 += acc.y * cfg.task.dt;
                    state.q1 += state.dq1 * cfg.task.dt;
                    state.q2 += state.dq2 * cfg.task.dt;
                    let o = Outcome::of(&state);
                    (o, !o.is_terminal() && k + 1 >= cfg.task.max_steps)
                }
            };
            k += 1;
            let s2 = learner.observed.index(&state);
            let target = if outcome.is_terminal() {
                outcome.reward()
            } else {
                outcome.reward() + cfg.gamma * row_max(&q, s2)
            };
            q[s * n_a + a] = (1.0 - cfg.alpha) * q[s * n_a + a] + cfg.alpha * target;
            if outcome.is_terminal() || truncated {
                last = state;
                outcomes.push(outcome);
                steps += u64::from(k);
                break;
            }
            s = s2;
        }
    }
    Ok(PlainRun {
        outcomes,
        steps,
        last,
    })
}
