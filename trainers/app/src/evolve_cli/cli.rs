//! Command-line interface.

use std::path::PathBuf;

pub use crate::run_flags::{LearnFlags, RunArgs, whole};
use clap::{Args, Parser, Subcommand};
use twolink_trainers::Genome;

/// Evolve the springs, dampers and Q-learner of a two-link arm (Yoshioka & Ito), or learn a
/// single genome. With no subcommand, runs the GA with the paper's settings (Tables 2 and
/// 6) and writes a run folder: generations.csv, genes.csv, genes.png, best.json,
/// response.csv, fitness.png, response.png, response.gif, config.toml and a checkpoint per
/// generation.
#[derive(Debug, Parser)]
#[command(
    name = "evolve",
    version,
    args_conflicts_with_subcommands = true,
    allow_negative_numbers = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub run: RunArgs,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Learn one genome for N trials and report its fitness.
    Eval(EvalArgs),
    /// The comparison without evolution (section VII-4): Q-learning on the bare arm with
    /// all four variables observed and the nine Table 8 actions.
    Compare(CompareArgs),
    /// Every body of the gain grid (c1, c2, k1, k2 in 0.0 … 0.9) in one trial without
    /// torque or learning: landscape.csv and landscape.png.
    Landscape(super::landscape::LandscapeArgs),
}

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct EvalArgs {
    /// The seven genes, e.g. 0,0,0,7,8,4,5 or 0007845.
    #[arg(long, value_name = "GENES")]
    pub genome: Genome,
    #[command(flatten)]
    pub learn: LearnFlags,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Also write summary.json, response.csv, response.png and response.gif of the last
    /// trial into DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct CompareArgs {
    #[command(flatten)]
    pub learn: LearnFlags,
    /// Trials per point of the success-rate curve.
    #[arg(long, value_name = "N", value_parser = whole::<usize>(1, usize::MAX as u64), default_value_t = 500)]
    pub window: usize,
    /// Folder to write success_rate.csv/png, response.csv/png/gif and summary.json into
    /// [default: runs/compare__seedS__T, S the seed and T the Unix time].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}
