//! # twolink-env-core
//!
//! The planar two-link arm of Yoshioka & Ito with evolvable joint springs and dampers, and
//! the paper's reaching task: start state, success and failure regions, rewards, the
//! discretised observation of Table 4 and the action sets of Tables 5 and 8.
//!
//! This crate knows nothing of learning or of Python. [`Arm`] is the one stepping API that
//! the trainers, the Gymnasium env and the vector env share; [`Batch`] steps many envs at
//! once. The equations of motion are written once, over a number type that is `f64` for
//! one arm or a vector of four lanes for four arms stepped in lockstep (the `simd` module,
//! which holds everything of the lanes and the instruction paths and is no part of the
//! public API).
//!
//! Numbers and decisions follow the project's model page, `docs/MODEL.md`: the spring acts
//! on the angle, the inertia matrix is symmetric, links are uniform rods, semi-implicit Euler
//! is the default integrator, trials are truncated at 10 s and observed bins form a base-10
//! state index.

mod actions;
mod arm;
mod batch;
mod dynamics;
mod env;
mod error;
mod integrator;
mod lanes;
mod lockstep;
mod modes;
mod observation;
mod params;
mod reach;
mod reading;
mod render;
mod rng;
#[doc(hidden)]
pub mod simd;
mod state;
mod task;
mod trig;

pub use actions::{ActionSet, TABLE5_TORQUES, TORQUE_LIMIT, clip_torque};
pub use arm::{Arm, Step};
pub use batch::{Actions, Batch, BatchError, ObsBuf, Outputs, PARALLEL_MIN};
pub use dynamics::Dynamics;
pub use env::Env;
pub use error::{EnvError, Result};
pub use integrator::Integrator;
pub use modes::{ActionMode, EnvConfig, ObsMode};
pub use observation::{BIN_EDGES, Observed, bin};
pub use params::ArmParams;
pub use reading::Reading;
pub use render::{Frame, IMAGE_SIDE, render};
pub use rng::splitmix64;
pub use state::ArmState;
pub use task::{FAILURE_REWARD, Outcome, SUCCESS_REWARD, TaskParams, max_steps_for};
