//! The flags of an evolution run, declared once: `evolve` with no subcommand parses them,
//! and so does `python -m twolink_ve.evolve` (through the binding), which adds only the
//! flags of its executors.

use std::path::PathBuf;

use clap::{Args, Command, FromArgMatches};
use thiserror::Error;
use twolink_env_core::Integrator;
use twolink_trainers::{
    EvolveSettings, LearnConfig, Learning, MAX_POPULATION, MAX_SETTING, MAX_THREADS, MAX_TRIALS,
    TrainError,
};

use crate::output::{self, OutputError};

/// The parser of a count or a seed: a whole number from `lo` to `hi` (what `T` stores, or
/// the run's own cap), the range said alike of text that is no number, a negative one and
/// one too large. clap's own parser says only "invalid digit" of `-1`.
pub fn whole<T: TryFrom<u64>>(
    lo: u64,
    hi: u64,
) -> impl Fn(&str) -> Result<T, String> + Clone + Send + Sync + 'static {
    move |text| {
        text.parse::<u64>()
            .ok()
            .filter(|n| (lo..=hi).contains(n))
            .and_then(|n| T::try_from(n).ok())
            .ok_or_else(|| format!("expected a whole number from {lo} to {hi}, got `{text}`"))
    }
}

/// The parser of a probability flag: any number (the settings' check holds it to [0, 1]),
/// text that is none said in the same words.
fn probability(text: &str) -> Result<f64, String> {
    text.parse::<f64>()
        .map_err(|_| format!("expected a probability from 0 to 1, got `{text}`"))
}

/// Settings shared by every command; each overrides the config file.
#[derive(Debug, Args, Clone, Default)]
pub struct LearnFlags {
    /// Trials per learning run [default: 20000].
    #[arg(long, value_name = "N", value_parser = whole::<u32>(1, MAX_TRIALS.into()))]
    pub trials: Option<u32>,
    /// Seed of every random choice [default: 0].
    #[arg(long, value_name = "S", value_parser = whole::<u64>(0, MAX_SETTING))]
    pub seed: Option<u64>,
    /// Integrator of the arm: semi-implicit-euler (default) or rk4.
    #[arg(long, value_name = "NAME")]
    pub integrator: Option<Integrator>,
}

impl LearnFlags {
    /// Sets the learning settings and the seed that the flags give.
    pub fn apply(&self, cfg: &mut LearnConfig, seed: &mut u64) {
        cfg.trials = self.trials.unwrap_or(cfg.trials);
        *seed = self.seed.unwrap_or(*seed);
        cfg.integrator = self.integrator.unwrap_or(cfg.integrator);
    }
}

/// The flags of a run of the GA.
#[derive(Debug, Args, Clone, Default)]
pub struct RunArgs {
    /// TOML file of settings, as in a run folder's config.toml; flags override it.
    #[arg(long, value_name = "FILE", conflicts_with = "resume")]
    pub config: Option<PathBuf>,
    /// Run folder to create; it must not exist or be empty [default: runs/evolve__seedS__T, S the seed and T the Unix time].
    #[arg(long, value_name = "DIR", conflicts_with = "resume")]
    pub out: Option<PathBuf>,
    /// Continue the killed or finished run in DIR from its checkpoint.
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// Generations [default: 100].
    #[arg(long, value_name = "N", value_parser = whole::<usize>(1, MAX_SETTING), conflicts_with = "resume")]
    pub generations: Option<usize>,
    /// Individuals per generation [default: 100].
    #[arg(long, value_name = "N", value_parser = whole::<usize>(1, MAX_POPULATION as u64), conflicts_with = "resume")]
    pub population: Option<usize>,
    /// Best individuals copied unchanged to the next generation [default: 0].
    #[arg(long, value_name = "N", value_parser = whole::<usize>(0, usize::MAX as u64), conflicts_with = "resume")]
    pub elitism: Option<usize>,
    /// Crossover probability per selected pair [default: 0.3].
    #[arg(long, value_name = "P", value_parser = probability, conflicts_with = "resume")]
    pub crossover: Option<f64>,
    /// Mutation probability per gene [default: 0.1].
    #[arg(long, value_name = "P", value_parser = probability, conflicts_with = "resume")]
    pub mutation: Option<f64>,
    /// Gene 3 (may act, i.e. learn): free to evolve (the paper), off (held at 0: bodies
    /// only) or on (held at 1: every individual learns) [default: free].
    #[arg(long, value_name = "MODE", conflicts_with = "resume")]
    pub learning: Option<Learning>,
    /// Worker threads; 0 uses every core. Results do not depend on it.
    #[arg(long, value_name = "N", value_parser = whole::<usize>(0, MAX_THREADS as u64), default_value_t = 0)]
    pub threads: usize,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
    /// The learning settings (`--trials`, `--seed`, `--integrator`).
    #[command(flatten)]
    pub learn: LearnFlags,
}

/// What the flags of a run ask for.
#[derive(Debug, Clone, PartialEq)]
pub enum RunRequest {
    /// A new run of these settings, in the folder `out` (or a default one).
    New {
        /// The run's settings, checked.
        settings: EvolveSettings,
        /// The folder to create, if given.
        out: Option<PathBuf>,
    },
    /// The continuation of the run in this folder, with its own settings.
    Resume(PathBuf),
}

/// Flags that cannot make a run: the message names the flag and what was expected.
#[derive(Debug, Error)]
pub enum FlagError {
    /// The config file could not be read.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A setting is out of range.
    #[error(transparent)]
    Train(#[from] TrainError),
    /// Settings of a new run given with `--resume`.
    #[error(
        "--resume continues a run with its own settings: drop --trials, --seed and --integrator"
    )]
    ResumeKeepsSettings,
}

impl RunArgs {
    /// The run the flags ask for, every value checked before anything is written: the
    /// config file read and overridden by the flags given, the settings validated.
    pub fn request(&self) -> Result<RunRequest, FlagError> {
        if let Some(dir) = &self.resume {
            let f = &self.learn;
            if f.trials.is_some() || f.seed.is_some() || f.integrator.is_some() {
                return Err(FlagError::ResumeKeepsSettings);
            }
            return Ok(RunRequest::Resume(dir.clone()));
        }
        let mut s = match &self.config {
            Some(path) => output::read_settings(path)?,
            None => EvolveSettings::default(),
        };
        self.learn.apply(&mut s.learning, &mut s.seed);
        let ga = &mut s.ga;
        ga.generations = self.generations.unwrap_or(ga.generations);
        ga.population = self.population.unwrap_or(ga.population);
        ga.elitism = self.elitism.unwrap_or(ga.elitism);
        ga.crossover = self.crossover.unwrap_or(ga.crossover);
        ga.mutation = self.mutation.unwrap_or(ga.mutation);
        ga.learning = self.learning.unwrap_or(ga.learning);
        s.validate()?;
        Ok(RunRequest::New {
            settings: s,
            out: self.out.clone(),
        })
    }
}

/// Parses `args` (the program's name not among them) as the flags of a run, for a program
/// `prog` whose help starts with `about` and ends with `after_help`: what `evolve` with no
/// subcommand takes, for a driver that adds flags of its own. Bad flags, `--help` and
/// `--version` come back as clap's error, with its text and its exit code (2 for bad
/// flags, 0 for help).
pub fn parse(
    prog: &str,
    about: &str,
    after_help: &str,
    args: &[String],
) -> Result<RunArgs, clap::Error> {
    // The about text after the flags' own: `augment_args` sets the struct's doc comment.
    let cmd = RunArgs::augment_args(Command::new(prog.to_owned()))
        .version(env!("CARGO_PKG_VERSION"))
        .about(about.to_owned())
        .after_help(after_help.to_owned())
        // The binary's other commands, which the Python driver hands to `evolve_cli`.
        .override_usage(format!("{prog} [OPTIONS]\n       {prog} <COMMAND>"))
        .allow_negative_numbers(true);
    let matches =
        cmd.try_get_matches_from(std::iter::once(prog.to_owned()).chain(args.iter().cloned()))?;
    RunArgs::from_arg_matches(&matches)
}
