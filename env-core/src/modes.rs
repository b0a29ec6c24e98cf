//! The shape of a Gymnasium-style env on the arm: observation and action modes and the
//! whole configuration of one env ([`EnvConfig`]).

use std::str::FromStr;

use crate::actions::ActionSet;
use crate::error::{EnvError, Result, at_least_one, by_name, finite_and};
use crate::integrator::Integrator;
use crate::observation::{N_BINS, Observed};
use crate::params::ArmParams;
use crate::reach::one_step_reach;
use crate::task::{FAILURE_BOX, TaskParams};

/// `Display` for option enums: each is written as its canonical `name()`.
macro_rules! display_as_name {
    ($($t:ty),+) => {
        $(impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        })+
    };
}

display_as_name!(ObsMode, ActionMode, ActionSet, Integrator);

/// How an observation is presented.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ObsMode {
    /// The Table 4 bins (0..=9) of the observed variables, one integer each.
    #[default]
    Discrete,
    /// The tabular state index (docs/MODEL.md, Table 4), one integer.
    Index,
    /// The raw observed variables (rad, rad/s) as `f32`.
    Continuous,
}

impl ObsMode {
    /// Accepted names, as shown in error messages.
    pub const NAMES: &'static str = "\"discrete\", \"index\", \"continuous\"";

    /// The canonical name.
    pub const fn name(self) -> &'static str {
        match self {
            ObsMode::Discrete => "discrete",
            ObsMode::Index => "index",
            ObsMode::Continuous => "continuous",
        }
    }

    /// Values per observation. With nothing observed, `Discrete` and `Continuous` still write
    /// one constant 0 so that every space has a non-empty shape.
    pub const fn width(self, observed: Observed) -> usize {
        match self {
            ObsMode::Index => 1,
            ObsMode::Discrete | ObsMode::Continuous => {
                let n = observed.n_vars();
                if n == 0 { 1 } else { n }
            }
        }
    }

    /// Whether observations are integers (`Discrete`, `Index`) rather than floats.
    pub const fn is_integer(self) -> bool {
        !matches!(self, ObsMode::Continuous)
    }
}

impl FromStr for ObsMode {
    type Err = EnvError;

    fn from_str(s: &str) -> Result<Self> {
        let all = [ObsMode::Discrete, ObsMode::Index, ObsMode::Continuous];
        by_name(&all, Self::name, s, "observation mode", Self::NAMES)
    }
}

/// How actions are given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ActionMode {
    /// An index into a discrete torque set.
    Discrete(ActionSet),
    /// Two torques (N·m), checked finite and clipped to ±[`TORQUE_LIMIT`](crate::TORQUE_LIMIT).
    Continuous,
}

impl Default for ActionMode {
    fn default() -> Self {
        ActionMode::Discrete(ActionSet::Table8)
    }
}

impl ActionMode {
    /// Accepted names, as shown in error messages.
    pub const NAMES: &'static str = "\"table8\", \"table5\", \"none\", \"continuous\"";

    /// The canonical name.
    pub const fn name(self) -> &'static str {
        match self {
            ActionMode::Discrete(set) => set.name(),
            ActionMode::Continuous => "continuous",
        }
    }

    /// Number of discrete actions, or `None` for continuous torques.
    pub const fn n_actions(self) -> Option<usize> {
        match self {
            ActionMode::Discrete(set) => Some(set.len()),
            ActionMode::Continuous => None,
        }
    }
}

impl FromStr for ActionMode {
    type Err = EnvError;

    fn from_str(s: &str) -> Result<Self> {
        let all = [
            ActionMode::Discrete(ActionSet::Table8),
            ActionMode::Discrete(ActionSet::Table5),
            ActionMode::Discrete(ActionSet::None),
            ActionMode::Continuous,
        ];
        by_name(&all, Self::name, s, "action mode", Self::NAMES)
    }
}

/// Everything that defines one environment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvConfig {
    /// The body (default: the bare arm of the paper's comparison).
    pub params: ArmParams,
    /// Time step, time limit and start state (default: the paper's).
    pub task: TaskParams,
    /// Integration scheme (default: semi-implicit Euler).
    pub integrator: Integrator,
    /// Which variables the observation holds (default: all four).
    pub observed: Observed,
    /// How the observation is presented (default: Table 4 bins).
    pub obs_mode: ObsMode,
    /// How actions are given (default: Table 8, 9 actions).
    pub action_mode: ActionMode,
    /// Simulation steps per env step, the action held throughout (steps, default: 1).
    pub frame_skip: u32,
    /// Half-width of the uniform noise added to each start variable at reset
    /// (rad and rad/s, default: 0.0: the paper's exact start).
    pub start_noise: f64,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            params: ArmParams::default(),
            task: TaskParams::default(),
            integrator: Integrator::default(),
            observed: Observed::ALL,
            obs_mode: ObsMode::Discrete,
            action_mode: ActionMode::default(),
            frame_skip: 1,
            start_noise: 0.0,
        }
    }
}

impl EnvConfig {
    /// Checks body, task, frame skip (≥ 1), start noise (finite, ≥ 0) and that one step of
    /// this body at this `dt` stays finite (its one-step reach is bounded).
    pub fn validate(&self) -> Result<()> {
        self.params.validate()?;
        self.task.validate()?;
        one_step_reach(&self.params, self.task.dt, self.integrator)?;
        at_least_one("frame_skip", self.frame_skip)?;
        let (lo, hi, noise) = (FAILURE_BOX.0, FAILURE_BOX.1, self.start_noise);
        let start = self.task.start.to_array();
        let inside = start.iter().all(|&x| lo <= x - noise && x + noise < hi);
        let expected = "a finite number >= 0 keeping every start variable ± noise inside the \
                        allowed box -0.9 <= x < 0.7";
        finite_and(noise >= 0.0 && inside, "start_noise", noise, expected)?;
        Ok(())
    }

    /// Values per observation (see [`ObsMode::width`]).
    pub const fn obs_width(&self) -> usize {
        self.obs_mode.width(self.observed)
    }

    /// Upper bounds (exclusive) of each integer observation: 10 per bin, `10^n` for the index.
    pub fn obs_nvec(&self) -> Vec<u64> {
        match self.obs_mode {
            ObsMode::Index => vec![self.observed.n_states() as u64],
            ObsMode::Discrete if self.observed.n_vars() == 0 => vec![1],
            _ => vec![N_BINS as u64; self.obs_width()],
        }
    }

    /// Bounds `(low, high)` of each continuous observation value (rad, rad/s), in
    /// observation order.
    ///
    /// Every state of a trial before its end lies in the allowed box `[−0.9, 0.7)` (Table 3);
    /// the terminal state may leave it by one simulation step. The bounds add to the box
    /// twice what one step of this body, time step and integrator can move a variable
    /// (its one-step reach): true bounds for every integrator and every
    /// accepted `dt`, with no clipping.
    pub fn obs_bounds(&self) -> Result<Vec<(f64, f64)>> {
        let (lo, hi) = FAILURE_BOX;
        let (dq, dv) = one_step_reach(&self.params, self.task.dt, self.integrator)?;
        let (angle, rate) = ((lo - dq, hi + dq), (lo - dv, hi + dv));
        let mut out = self.observed.pick([angle, angle, rate, rate]);
        if out.is_empty() {
            out.push((0.0, 0.0));
        }
        Ok(out)
    }
}
