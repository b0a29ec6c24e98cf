//! Errors of the arm and its task. Every variant names the value that was wrong and what
//! was expected, so that a message can be shown to a user as it is.

use thiserror::Error;

/// A value as a message shows it: as Rust writes it, but with an exponent where that would
/// run to many digits (1e19, not 10000000000000000000; 1e-300, not 0.000…).
pub(crate) fn shown(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && a.is_finite() && !(1e-5..1e16).contains(&a) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

/// A count as a message shows it: with three significant digits where it is too large to
/// write out (about 1.00e301, not 9.999999999999999e300).
fn about(x: f64) -> String {
    if x.abs() >= 1e16 {
        format!("about {x:.2e}")
    } else {
        shown(x)
    }
}

/// What can go wrong when building or driving the arm.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EnvError {
    /// A physical or task parameter is out of its range (or NaN / infinite).
    #[error("invalid parameter `{name}` = {}: expected {expected}", shown(*.value))]
    InvalidParameter {
        /// Field name, as in [`crate::ArmParams`] or [`crate::TaskParams`].
        name: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range in words.
        expected: &'static str,
    },
    /// A time step too long for the body: one step from inside the allowed box could
    /// leave the float32 range of the observations (and soon be NaN). Either may be the
    /// value to change, so both are named.
    #[error(
        "invalid parameter `dt` = {} s is too long for the body (stiffness (k1, k2) = ({}, {}) \
         N·m/rad, damping (c1, c2) = ({}, {}) N·m·s/rad) with {integrator}: expected a time \
         step short enough, or gains small enough, that one step from inside the allowed box \
         stays within the float32 range (about 3.4e38)",
        shown(*.dt), shown(.body.k1), shown(.body.k2), shown(.body.c1), shown(.body.c2)
    )]
    StepTooLong {
        /// The time step (s).
        dt: f64,
        /// The body, its gains named in the message.
        body: crate::params::ArmParams,
        /// The integrator, whose reach the step exceeds.
        integrator: crate::integrator::Integrator,
    },
    /// A time limit of fewer than one step of `dt`, or of more than a trial counts. Either
    /// may be the value to change, so both are named.
    #[error(
        "invalid parameter `max_time` = {} s at `dt` = {} s: {} steps of dt, expected from 1 \
         to 4294967295",
        shown(*.max_time), shown(*.dt), about(*.steps)
    )]
    StepCount {
        /// The time limit (s).
        max_time: f64,
        /// The time step (s).
        dt: f64,
        /// `max_time / dt`.
        steps: f64,
    },
    /// A state variable that is NaN or infinite, or outside the range where it must lie: a
    /// start outside the allowed box, or a restored state that the trial it claims to be in
    /// cannot have reached.
    #[error("invalid state variable `{name}` = {}: expected {expected}", shown(*.value))]
    InvalidState {
        /// `q1`, `q2`, `dq1` or `dq2`.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What was expected in words.
        expected: &'static str,
    },
    /// A restored step count beyond the trial's length.
    #[error(
        "invalid step count {steps}: expected a step count from 0 to the trial's max_steps = {max_steps}"
    )]
    StepsOutOfRange {
        /// The step count given.
        steps: u32,
        /// The trial's length in steps.
        max_steps: u32,
    },
    /// A discrete action index outside the action set.
    #[error(
        "invalid action {action}: expected an integer from 0 to {max} for the {set} action set",
        max = .n.saturating_sub(1)
    )]
    InvalidAction {
        /// The index given.
        action: i64,
        /// Number of actions of the set.
        n: usize,
        /// Name of the action set.
        set: &'static str,
    },
    /// A continuous torque that is NaN or infinite.
    #[error("invalid torque tau{joint} = {}: expected a finite number (N·m)", shown(*.value))]
    InvalidTorque {
        /// 1 or 2.
        joint: u8,
        /// The value given.
        value: f64,
    },
    /// A count out of its range: no sub-envs, no threads, more distinct bodies than a
    /// batch can name.
    #[error("invalid count `{name}` = {value}: expected {expected}")]
    InvalidCount {
        /// What was counted (`num_envs`, `threads`, …).
        name: &'static str,
        /// The count given.
        value: usize,
        /// The allowed range in words.
        expected: &'static str,
    },
    /// A buffer or list whose length does not fit the batch.
    #[error("{name} holds {len} entries: expected {expected} ({per})")]
    WrongLength {
        /// The buffer (`obs buffer`, `reward buffer`, `seeds`, `actions`, …).
        name: &'static str,
        /// Its length.
        len: usize,
        /// The length needed.
        expected: usize,
        /// How the length needed is made up, in words.
        per: &'static str,
    },
    /// An observation buffer of the wrong element type for the observation mode.
    #[error(
        "the obs buffer holds {given} values: expected {expected} values for this observation mode"
    )]
    WrongObsType {
        /// The element type given (`i64` or `f32`).
        given: &'static str,
        /// The element type needed.
        expected: &'static str,
    },
    /// A sub-env of a batch configured otherwise than sub-env 0 in what they must share.
    #[error("mismatched sub-env configuration `{given}`: expected {expected}")]
    MismatchedConfig {
        /// The shared settings of the sub-env, in words.
        given: String,
        /// What must be the same, in words.
        expected: &'static str,
    },
    /// A sub-env index beyond the batch.
    #[error("sub-env index {index} is out of range: expected an index below num_envs = {len}")]
    IndexOutOfRange {
        /// The index given.
        index: usize,
        /// Number of sub-envs.
        len: usize,
    },
    /// An unknown name for an enumerated option (integrator, action set, …).
    #[error("unknown {what} `{given}`: expected one of {expected}")]
    UnknownName {
        /// What the name was for.
        what: &'static str,
        /// The name given.
        given: String,
        /// The accepted names.
        expected: &'static str,
    },
}

/// Shorthand for results of this crate.
pub type Result<T, E = EnvError> = std::result::Result<T, E>;

/// Checks that `value` is finite and at least zero.
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<f64> {
    finite_and(value >= 0.0, name, value, "a finite number >= 0")
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64> {
    finite_and(value > 0.0, name, value, "a finite number > 0")
}

/// Checks that a count is at least one (the value is shown as a number).
pub(crate) fn at_least_one(name: &'static str, value: u32) -> Result<()> {
    finite_and(value >= 1, name, f64::from(value), "an integer >= 1").map(|_| ())
}

/// Checks that `value` is finite and that `ok` holds of it; `expected` says both in words.
pub(crate) fn finite_and(
    ok: bool,
    name: &'static str,
    value: f64,
    expected: &'static str,
) -> Result<f64> {
    if value.is_finite() && ok {
        Ok(value)
    } else {
        Err(EnvError::InvalidParameter {
            name,
            value,
            expected,
        })
    }
}

/// The one of `all` whose `name` is `given`, or the error naming `given`, `what` it was for
/// and the `expected` names.
pub(crate) fn by_name<T: Copy>(
    all: &[T],
    name: fn(T) -> &'static str,
    given: &str,
    what: &'static str,
    expected: &'static str,
) -> Result<T> {
    (all.iter().copied().find(|&t| name(t) == given)).ok_or_else(|| EnvError::UnknownName {
        what,
        given: given.to_owned(),
        expected,
    })
}
