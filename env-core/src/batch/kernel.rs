//! The loop that steps one contiguous chunk of a [`Batch`](super::Batch), on compact
//! per-sub-env records.
//!
//! A whole [`Env`] is about 290 bytes, most of which a step never reads (the body's masses
//! and lengths, the start state); streaming all of it makes a batch that outgrows the cache
//! much slower per sub-env than one that fits. So a batch keeps what a step touches — the
//! state, the noise generator, the step count, the autoreset flag and the index of the
//! body — in one 64-byte [`SubEnvRecord`] per sub-env (one cache line), the bodies'
//! [`Dynamics`] in a table of the distinct ones (see [`super::bodies`]; usually a single
//! entry, always in the cache), and the settings every sub-env shares in one
//! [`SharedSettings`]. The physics and the classification are the shared
//! functions ([`Integrator::step`], [`Outcome::of`]); [`advance`] applies them exactly as
//! [`Env::step`] and [`crate::Arm::step`] do (tests hold the two bit for bit together).
//!
//! Everything that is the same for every sub-env (the kind of actions, the observation
//! layout, whether a step is a single Euler step) is resolved once per chunk and the loop is
//! compiled for each combination; the loop body is then short and free of data-dependent
//! branches in the common case, so the CPU overlaps the long dependency chains of
//! consecutive sub-envs' physics.

use crate::actions::TORQUE_LIMIT;
use crate::arm::Step;
use crate::dynamics::Dynamics;
use crate::env::{Held, ObsLayout, noisy_start, write_float_obs, write_int_obs};
use crate::integrator::Integrator;
use crate::observation::Observed;
use crate::reading::Reading;
use crate::rng::SplitMix64;
use crate::simd::{self, Isa, Kernel};
use crate::state::ArmState;

use super::{Actions, ObsBuf, Outputs};

/// What a step, an autoreset included, reads and writes of one sub-env, in one cache
/// line.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub(super) struct SubEnvRecord {
    /// The arm's state.
    pub state: ArmState,
    /// The start-noise generator.
    pub rng: SplitMix64,
    /// Simulation steps since the trial began.
    pub steps: u32,
    /// The body's index in the batch's table of [`Dynamics`].
    pub body: u32,
    /// The trial ended at the last step: the next one resets it.
    pub pending: bool,
}

impl SubEnvRecord {
    /// Starts a new trial, as [`Env::reset`] does.
    #[inline]
    pub fn reset(&mut self, shared: &SharedSettings) {
        self.state = noisy_start(&shared.start, shared.start_noise, &mut self.rng);
        self.steps = 0;
        self.pending = false;
    }
}

const _: () = assert!(size_of::<SubEnvRecord>() == 64);

/// What every sub-env of a batch shares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SharedSettings {
    pub integrator: Integrator,
    /// Sampling time (s).
    pub dt: f64,
    /// Steps after which a trial is truncated.
    pub max_steps: u32,
    /// Steps after which a trial that terminates is flagged truncated too (Gymnasium's
    /// `TimeLimit`; `u32::MAX`: never).
    pub time_limit_after: u32,
    /// Simulation steps per env step.
    pub frame_skip: u32,
    /// The start of every trial, before noise.
    pub start: ArmState,
    /// Half-width of the start noise (rad, rad/s).
    pub start_noise: f64,
    pub layout: ObsLayout,
    /// Values per observation.
    pub width: usize,
    pub observed: Observed,
    /// The discrete action set's torque pairs (N·m); empty for continuous actions.
    pub pairs: &'static [[f64; 2]],
}

/// One env step of a sub-env: up to `frame_skip` simulation steps holding `tau`, stopping
/// at the end of the trial, the reward summed — [`crate::Env::step`] over
/// [`crate::Arm::step`], on a [`SubEnvRecord`] record.
#[inline(always)]
fn advance<const PLAIN: bool, S: Isa>(
    isa: S,
    h: &mut SubEnvRecord,
    d: &Dynamics,
    shared: &SharedSettings,
    tau: [f64; 2],
) -> Step {
    let frame_skip = if PLAIN { 1 } else { shared.frame_skip };
    let mut held = Held::new(simulate::<PLAIN, S>(isa, h, d, shared, tau));
    while held.wants_more(frame_skip) {
        held.add(simulate::<PLAIN, S>(isa, h, d, shared, tau));
    }
    let mut step = held.step();
    if step.outcome.is_terminal() {
        // Rare: a trial ends. Gymnasium's `TimeLimit` flags the limit's step truncated too.
        step.truncated = h.steps > shared.time_limit_after;
    }
    step
}

/// One simulation step of body `d`, then the classification of the new state:
/// [`crate::Arm::step`].
#[inline(always)]
fn simulate<const PLAIN: bool, S: Isa>(
    isa: S,
    h: &mut SubEnvRecord,
    d: &Dynamics,
    shared: &SharedSettings,
    tau: [f64; 2],
) -> Step {
    let integrator = if PLAIN {
        Integrator::SemiImplicitEuler
    } else {
        shared.integrator
    };
    integrator.step(d, &mut h.state, tau, shared.dt);
    h.steps += 1;
    // Classified on the instructions of `isa`.
    let outcome = Reading::of_on(isa, &h.state).outcome;
    Step::with(outcome, h.steps, shared.max_steps)
}

/// One contiguous piece of a batch and its outputs: sub-envs `offset..offset + records.len()`.
pub(super) struct Chunk<'a> {
    pub records: &'a mut [SubEnvRecord],
    /// The whole batch's bodies, which [`SubEnvRecord::body`] indexes.
    pub bodies: &'a [Dynamics],
    pub out: Outputs<'a>,
    pub offset: usize,
}

impl<'a> Chunk<'a> {
    /// Cuts this chunk after its first `k` sub-envs and returns the rest; `w` is the
    /// observation width.
    pub fn split_off(&mut self, k: usize, w: usize) -> Chunk<'a> {
        let out = &mut self.out;
        let obs = match &mut out.obs {
            ObsBuf::Int(o) => ObsBuf::Int(tail(o, k * w)),
            ObsBuf::Float(o) => ObsBuf::Float(tail(o, k * w)),
        };
        Chunk {
            records: tail(&mut self.records, k),
            bodies: self.bodies,
            out: Outputs {
                obs,
                reward: tail(&mut out.reward, k),
                terminated: tail(&mut out.terminated, k),
                truncated: tail(&mut out.truncated, k),
            },
            offset: self.offset + k,
        }
    }

    /// Number of sub-envs.
    pub fn len(&self) -> usize {
        self.records.len()
    }
}

/// Cuts `s` after its first `k` entries and returns the rest.
fn tail<'a, T>(s: &mut &'a mut [T], k: usize) -> &'a mut [T] {
    s.split_off_mut(k..).unwrap_or_default()
}

/// Steps every sub-env of `chunk` once with next-step autoreset. `actions` are the whole
/// batch's, already checked. The loop runs on the instruction path chosen for this CPU.
pub(super) fn step_chunk(chunk: Chunk<'_>, shared: &SharedSettings, actions: &Actions<'_>) {
    simd::dispatch(StepChunk {
        chunk,
        shared,
        actions,
    });
}

/// [`step_chunk`] as a kernel.
struct StepChunk<'c, 'r> {
    chunk: Chunk<'c>,
    shared: &'r SharedSettings,
    actions: &'r Actions<'r>,
}

impl Kernel for StepChunk<'_, '_> {
    type Output = ();
    #[inline(always)]
    fn run<S: Isa>(self, isa: S) {
        let Self {
            chunk,
            shared,
            actions,
        } = self;
        let plain = shared.integrator == Integrator::SemiImplicitEuler && shared.frame_skip == 1;
        if plain {
            by_actions::<true, S>(isa, chunk, shared, actions);
        } else {
            by_actions::<false, S>(isa, chunk, shared, actions);
        }
    }
}

#[inline(always)]
fn by_actions<const PLAIN: bool, S: Isa>(
    isa: S,
    chunk: Chunk<'_>,
    shared: &SharedSettings,
    actions: &Actions<'_>,
) {
    let (n, at) = (chunk.len(), chunk.offset);
    match *actions {
        Actions::Discrete(a) => {
            let a = &a[at..at + n];
            by_layout::<PLAIN, S, _>(isa, chunk, shared, Table(a, shared.pairs));
        }
        Actions::Continuous(a) => {
            by_layout::<PLAIN, S, _>(isa, chunk, shared, Clipped(&a[2 * at..2 * (at + n)]));
        }
        Actions::Continuous32(a) => {
            by_layout::<PLAIN, S, _>(isa, chunk, shared, Clipped32(&a[2 * at..2 * (at + n)]));
        }
    }
}

/// The torques (N·m) of the `i`-th sub-env of a chunk.
trait Torques: Copy {
    fn at(self, i: usize) -> [f64; 2];
}

/// Discrete actions and their set's torque pairs.
#[derive(Clone, Copy)]
struct Table<'a>(&'a [i64], &'static [[f64; 2]]);

impl Torques for Table<'_> {
    #[inline(always)]
    fn at(self, i: usize) -> [f64; 2] {
        // In range: checked by `Batch::check_actions` (an index past the table would panic
        // here, never read out of bounds).
        self.1[self.0[i] as usize]
    }
}

/// Two `f64` torques per sub-env, clipped to the actuator range.
#[derive(Clone, Copy)]
struct Clipped<'a>(&'a [f64]);

impl Torques for Clipped<'_> {
    #[inline(always)]
    fn at(self, i: usize) -> [f64; 2] {
        let clip = |x: f64| x.clamp(-TORQUE_LIMIT, TORQUE_LIMIT);
        [clip(self.0[2 * i]), clip(self.0[2 * i + 1])]
    }
}

/// Two `f32` torques per sub-env, clipped to the actuator range.
#[derive(Clone, Copy)]
struct Clipped32<'a>(&'a [f32]);

impl Torques for Clipped32<'_> {
    #[inline(always)]
    fn at(self, i: usize) -> [f64; 2] {
        Clipped(&[f64::from(self.0[2 * i]), f64::from(self.0[2 * i + 1])]).at(0)
    }
}

/// Writes one sub-env's observation.
trait Writer<T>: Copy {
    fn write(self, s: &ArmState, out: &mut [T]);
}

/// An integer observation; with `ObsLayout` a constant the match inside folds away.
#[derive(Clone, Copy)]
struct Ints(ObsLayout, Observed);

impl Writer<i64> for Ints {
    #[inline(always)]
    fn write(self, s: &ArmState, out: &mut [i64]) {
        write_int_obs(self.0, self.1, s, out);
    }
}

/// A float observation.
#[derive(Clone, Copy)]
struct Floats(ObsLayout);

impl Writer<f32> for Floats {
    #[inline(always)]
    fn write(self, s: &ArmState, out: &mut [f32]) {
        write_float_obs(self.0, s, out);
    }
}

/// Picks the loop compiled for the layout: the writer gets it as a constant. The common
/// layouts have their own loops; the rest share one that reads the layout at run time.
#[inline(always)]
fn by_layout<const PLAIN: bool, S: Isa, A: Torques>(
    isa: S,
    chunk: Chunk<'_>,
    shared: &SharedSettings,
    tau: A,
) {
    let Chunk {
        records,
        bodies,
        out:
            Outputs {
                obs,
                reward,
                terminated,
                truncated,
            },
        ..
    } = chunk;
    let out = Flags {
        reward,
        terminated,
        truncated,
    };
    let (observed, layout, w) = (shared.observed, shared.layout, shared.width);
    // One call site per arm: the writer's type (and the width, where constant) is what
    // differs, and each arm is compiled for it.
    macro_rules! run {
        ($o:expr, $width:expr, $writer:expr) => {
            step_loop::<PLAIN, S, _, _, _>(
                isa, records, bodies, out, $o, $width, shared, tau, $writer,
            )
        };
    }
    match (obs, layout) {
        (ObsBuf::Int(o), ObsLayout::Bins) => run!(o, 4, Ints(ObsLayout::Bins, observed)),
        (ObsBuf::Int(o), ObsLayout::Index) => run!(o, 1, Ints(ObsLayout::Index, observed)),
        (ObsBuf::Float(o), ObsLayout::Raw) => run!(o, 4, Floats(ObsLayout::Raw)),
        (ObsBuf::Int(o), _) => run!(o, w, Ints(layout, observed)),
        (ObsBuf::Float(o), _) => run!(o, w, Floats(layout)),
    }
}

struct Flags<'a> {
    reward: &'a mut [f64],
    terminated: &'a mut [bool],
    truncated: &'a mut [bool],
}

/// An autoreset or a step of one sub-env: reward, terminated, truncated.
#[inline(always)]
fn step_one<const PLAIN: bool, S: Isa>(
    isa: S,
    h: &mut SubEnvRecord,
    bodies: &[Dynamics],
    shared: &SharedSettings,
    tau: [f64; 2],
) -> (f64, bool, bool) {
    if h.pending {
        autoreset(h, shared);
        (0.0, false, false)
    } else {
        // In range: the batch hands out body indices from its own table.
        let st = advance::<PLAIN, S>(isa, h, &bodies[h.body as usize], shared, tau);
        (st.reward, st.outcome.is_terminal(), st.truncated)
    }
}

/// The per-sub-env loop, `w` observation values each (a constant for the common layouts).
///
/// The sub-envs go in groups of [`GROUP`]: first the physics of the whole group, then its
/// outputs, so that independent dependency chains sit next to each other in the
/// instruction stream, where the CPU overlaps them best. Each sub-env's own work is done in
/// the same order as alone.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn step_loop<const PLAIN: bool, S: Isa, T, A: Torques, W: Writer<T>>(
    isa: S,
    records: &mut [SubEnvRecord],
    bodies: &[Dynamics],
    f: Flags<'_>,
    obs: &mut [T],
    w: usize,
    shared: &SharedSettings,
    tau: A,
    writer: W,
) {
    let n = records.len();
    // Equal lengths up front, so that the loop indexes without bounds checks.
    let (reward, terminated) = (&mut f.reward[..n], &mut f.terminated[..n]);
    let truncated = &mut f.truncated[..n];
    let obs = &mut obs[..n * w];
    let full = n - n % GROUP;
    let groups = records[..full]
        .chunks_exact_mut(GROUP)
        .zip(reward[..full].chunks_exact_mut(GROUP))
        .zip(terminated[..full].chunks_exact_mut(GROUP))
        .zip(truncated[..full].chunks_exact_mut(GROUP))
        .zip(obs[..full * w].chunks_exact_mut(GROUP * w));
    for (base, ((((g, rew), term), trunc), og)) in (0..).step_by(GROUP).zip(groups) {
        let [h0, h1, h2, h3] = g else {
            unreachable!("groups of GROUP sub-envs")
        };
        let res = [
            step_one::<PLAIN, S>(isa, h0, bodies, shared, tau.at(base)),
            step_one::<PLAIN, S>(isa, h1, bodies, shared, tau.at(base + 1)),
            step_one::<PLAIN, S>(isa, h2, bodies, shared, tau.at(base + 2)),
            step_one::<PLAIN, S>(isa, h3, bodies, shared, tau.at(base + 3)),
        ];
        let outs = g.iter_mut().zip(og.chunks_exact_mut(w));
        for (j, ((h, o), (r, te, tr))) in outs.zip(res).enumerate() {
            h.pending = te | tr;
            rew[j] = r;
            term[j] = te;
            trunc[j] = tr;
            writer.write(&h.state, o);
        }
    }
    for i in full..n {
        let h = &mut records[i];
        let (r, term, trunc) = step_one::<PLAIN, S>(isa, h, bodies, shared, tau.at(i));
        h.pending = term | trunc;
        reward[i] = r;
        terminated[i] = term;
        truncated[i] = trunc;
        writer.write(&h.state, &mut obs[i * w..(i + 1) * w]);
    }
}

/// Sub-envs per group whose physics run back to back (the loop names them one by one).
const GROUP: usize = 4;
const _: () = assert!(GROUP == 4);

/// Starts a new trial: once per trial, kept out of the loop body.
#[cold]
#[inline(never)]
fn autoreset(h: &mut SubEnvRecord, shared: &SharedSettings) {
    h.reset(shared);
}

#[cfg(test)]
mod tests {
    use crate::actions::ActionSet;
    use crate::batch::{Actions, Batch, ObsBuf, Outputs};
    use crate::integrator::Integrator;
    use crate::modes::{ActionMode, EnvConfig, ObsMode};
    use crate::params::ArmParams;
    use crate::rng::splitmix64;
    use crate::simd::{self, Path};

    /// Per step: the observations, the states' bits, the rewards' bits and the end flags.
    type Trajectory = Vec<(Vec<u64>, Vec<u64>, Vec<u64>, Vec<bool>)>;

    /// The observation buffer of the type the batch writes.
    fn obs<'a>(raw: bool, ints: &'a mut [i64], floats: &'a mut [f32]) -> ObsBuf<'a> {
        if raw {
            ObsBuf::Float(floats)
        } else {
            ObsBuf::Int(ints)
        }
    }

    /// 2 000 steps of a batch of seven sub-envs of `cfg` with different bodies, on `path`.
    fn trajectory(path: Path, cfg: EnvConfig) -> Trajectory {
        let cfgs: Vec<EnvConfig> = (0..7)
            .map(|i| EnvConfig {
                params: ArmParams::default()
                    .with_springs(0.1 * f64::from(i % 5), 0.2)
                    .with_dampers(0.3, 0.05 * f64::from(i % 3)),
                ..cfg
            })
            .collect();
        simd::with_path(path, || {
            let mut b = Batch::new(&cfgs, 1).unwrap();
            let (n, w) = (b.len(), b.obs_width());
            let continuous = cfg.action_mode == ActionMode::Continuous;
            let (mut ints, mut floats) = (vec![0i64; w * n], vec![0f32; w * n]);
            let (mut r, mut te, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
            let seeds: Vec<u64> = (0..n as u64).collect();
            let raw = cfg.obs_mode == ObsMode::Continuous;
            b.reset(Some(&seeds), obs(raw, &mut ints, &mut floats))
                .unwrap();
            let mut x = 5u64;
            let mut out = Vec::new();
            for _ in 0..2_000 {
                let draws: Vec<u64> = (0..2 * n)
                    .map(|_| {
                        x = splitmix64(x);
                        x
                    })
                    .collect();
                let discrete: Vec<i64> = draws[..n].iter().map(|d| (d % 100) as i64).collect();
                let torques: Vec<f64> = draws.iter().map(|d| (d % 11) as f64 * 0.1 - 0.5).collect();
                let actions = if continuous {
                    Actions::Continuous(&torques)
                } else {
                    Actions::Discrete(&discrete)
                };
                let outputs = Outputs {
                    obs: obs(raw, &mut ints, &mut floats),
                    reward: &mut r,
                    terminated: &mut te,
                    truncated: &mut tr,
                };
                b.step(actions, outputs).unwrap();
                let seen = ints.iter().map(|&v| v as u64);
                let seen = seen
                    .chain(floats.iter().map(|v| u64::from(v.to_bits())))
                    .collect();
                let bits = b
                    .states()
                    .flat_map(|s| s.to_array().map(f64::to_bits))
                    .collect();
                let rewards = r.iter().map(|v| v.to_bits()).collect();
                out.push((seen, bits, rewards, te.iter().chain(&tr).copied().collect()));
            }
            out
        })
        .expect("the path is available")
    }

    #[test]
    fn a_batch_steps_the_same_on_every_path() {
        let discrete = EnvConfig {
            action_mode: ActionMode::Discrete(ActionSet::Table5),
            start_noise: 0.05,
            ..EnvConfig::default()
        };
        let cfgs = [
            discrete,
            EnvConfig {
                obs_mode: ObsMode::Index,
                frame_skip: 3,
                ..discrete
            },
            EnvConfig {
                integrator: Integrator::Rk4,
                ..discrete
            },
            EnvConfig {
                action_mode: ActionMode::Continuous,
                obs_mode: ObsMode::Continuous,
                start_noise: 0.02,
                ..EnvConfig::default()
            },
        ];
        for cfg in cfgs {
            let want = trajectory(Path::Portable, cfg);
            assert!(want.iter().any(|(_, _, _, ended)| ended.iter().any(|&e| e)));
            for path in simd::available() {
                assert!(trajectory(path, cfg) == want, "{path:?} {cfg:?}");
            }
        }
    }
}
