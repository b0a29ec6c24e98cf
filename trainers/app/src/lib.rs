//! # twolink-ve-app
//!
//! The application around the learners of `twolink-trainers`: the run folder of an
//! evolution (its lock, atomic files, checkpoints and repair after a kill), the CSV, JSON and
//! TOML files it holds, its figures (PNG plots and the response GIF), and the `evolve`
//! binary. The Python package writes the same folders through this crate.

pub mod evolve_cli;
pub mod output;
pub mod plots;
pub mod response_gif;
pub mod run_dir;
pub mod run_figures;
pub mod run_flags;
