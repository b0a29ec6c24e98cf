//! What each command does. Bad input is refused (exit code 2) before anything is written.

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::Instant;

use crate::output::{self, DirLock, GenomeSummary};
use crate::run_dir::{RunDir, RunError, default_base};
use crate::{plots, run_figures};
use anyhow::Context;
use serde::Serialize;
use twolink_trainers::{
    Evaluation, Evolution, Genome, LearnConfig, Learner, TrainError, evaluate_genome, learn, mix,
};

use super::cli::{Cli, Command, CompareArgs, EvalArgs, LearnFlags, RunArgs};
use super::progress::{Progress, note, result};
use crate::run_flags::RunRequest;

/// An error and the exit code it earns: 2 for bad input, 1 for a failure while running.
pub struct Failure {
    pub error: anyhow::Error,
    pub code: u8,
}

fn bad_input(error: impl Into<anyhow::Error>) -> Failure {
    Failure {
        error: error.into(),
        code: 2,
    }
}

pub(super) fn failed(error: impl Into<anyhow::Error>) -> Failure {
    Failure {
        error: error.into(),
        code: 1,
    }
}

/// An error of making or opening the output folder: bad input (exit code 2) unless the
/// machine failed (a full disk, an I/O error: exit code 1).
pub fn folder_err(e: impl Into<RunError>) -> Failure {
    let e = e.into();
    if matches!(&e, RunError::Output(o) if o.machine_failed()) {
        failed(e)
    } else {
        bad_input(e)
    }
}

/// A learning run that failed while the GA ran.
impl From<TrainError> for Failure {
    fn from(error: TrainError) -> Self {
        failed(error)
    }
}

pub fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        None => evolve(&cli.run),
        Some(Command::Eval(a)) => eval(&a),
        Some(Command::Compare(a)) => compare(&a),
        Some(Command::Landscape(a)) => super::landscape::landscape(&a),
    }
}

fn evolve(args: &RunArgs) -> Result<(), Failure> {
    let (run, mut evo) = match args.request().map_err(bad_input)? {
        RunRequest::Resume(dir) => RunDir::resume(&dir, args.threads).map_err(folder_err)?,
        RunRequest::New { settings, out } => {
            let evo = Evolution::new(settings, args.threads).map_err(bad_input)?;
            let run = match &out {
                Some(dir) => RunDir::create(dir, &settings),
                None => {
                    RunDir::create_unique(&default_base("evolve", Some(settings.seed)), &settings)
                }
            };
            (run.map_err(folder_err)?, evo)
        }
    };
    let total = evo.settings().ga.generations;
    if !args.quiet {
        note(format_args!(
            "evolve: {} generations × {} individuals × {} trials, seed {}, {} threads → {}",
            total,
            evo.settings().ga.population,
            evo.settings().learning.trials,
            evo.settings().seed,
            evo.threads(),
            run.path().display()
        ));
    }
    let progress = Progress::new(total, evo.history().len(), args.quiet);
    let started = Instant::now();
    evo.run::<Failure>(None, |evo| {
        run.save_generation(evo).map_err(failed)?;
        let row = evo
            .history()
            .last()
            .expect("run() calls after a generation");
        progress.generation(row, total);
        Ok(ControlFlow::Continue(()))
    })?;
    progress.finish();
    run.finish(&evo).map_err(failed)?;
    if !args.quiet {
        let runs: usize = evo.history().iter().map(|r| r.learning_runs).sum();
        let (best, e) = evo.best().expect("at least one generation");
        note(format_args!(
            "done in {:.1} s: {} learning runs; best of the last generation {} with fitness {} → {}",
            started.elapsed().as_secs_f64(),
            runs,
            best,
            e.fitness,
            run.path().display()
        ));
    }
    Ok(())
}

#[derive(Serialize)]
struct RunSummary {
    #[serde(flatten)]
    summary: GenomeSummary,
    seed: u64,
    trials: u32,
    seconds: f64,
}

/// The settings and seed of one learning run from the flags, checked before anything is
/// written (the flags' parser has held `--trials` to what a run keeps in memory).
fn learning(flags: &LearnFlags) -> Result<(LearnConfig, u64), Failure> {
    let (mut cfg, mut seed) = (LearnConfig::default(), 0);
    flags.apply(&mut cfg, &mut seed);
    cfg.validate().map_err(bad_input)?;
    Ok((cfg, seed))
}

/// The folder `out`, or else a new one named after `base`, created empty and locked.
pub(super) fn claim(
    out: Option<&PathBuf>,
    base: impl FnOnce() -> PathBuf,
) -> Result<(PathBuf, DirLock), Failure> {
    match out {
        Some(dir) => output::claim_dir(dir).map(|lock| (dir.clone(), lock)),
        None => output::claim_unique_dir(&base()),
    }
    .map_err(folder_err)
}

/// A result line on stdout (see [`result`]): a closed stdout fails the command.
pub(super) fn say(line: std::fmt::Arguments<'_>) -> Result<(), Failure> {
    result(line)
        .context("writing the result to stdout")
        .map_err(failed)
}

/// Prints `summary` on stdout as one JSON object with `json`, else the line `text`.
fn print(
    summary: &impl Serialize,
    json: bool,
    text: impl FnOnce() -> String,
) -> Result<(), Failure> {
    if json {
        let text = serde_json::to_string(summary)
            .context("encoding the summary")
            .map_err(failed)?;
        say(format_args!("{text}"))
    } else {
        say(format_args!("{}", text()))
    }
}

fn eval(args: &EvalArgs) -> Result<(), Failure> {
    let (cfg, seed) = learning(&args.learn)?;
    let _lock = args
        .out
        .as_deref()
        .map(output::claim_dir)
        .transpose()
        .map_err(folder_err)?;
    let start = Instant::now();
    let report = evaluate_genome(&args.genome, &cfg, seed, args.out.is_some()).map_err(failed)?;
    let seconds = start.elapsed().as_secs_f64();
    let summary = RunSummary {
        summary: GenomeSummary::new(args.genome, &report.figures),
        seed,
        trials: cfg.trials,
        seconds,
    };
    if let Some(dir) = &args.out {
        output::write_json(&dir.join("summary.json"), &summary).map_err(failed)?;
        let title = format!("Genome {}: last of {} trials", args.genome, cfg.trials);
        run_figures::write_response(
            dir,
            &args.genome.phenotype().body,
            &report,
            &cfg.task,
            &title,
            &run_figures::genome_caption(&args.genome),
        )
        .map_err(failed)?;
    }
    print(&summary, args.json, || {
        let (g, e) = (args.genome, &summary.summary.figures);
        format!(
            "genome {g}: fitness {} over {} trials ({} successes, {} failures, {} timeouts), {} steps simulated in {seconds:.3} s",
            e.fitness, cfg.trials, e.successes, e.failures, e.timeouts, e.steps
        )
    })
}

/// Seed stream of the comparison learner, apart from every genome's.
const COMPARE_STREAM: u64 = 2 << 32;

fn compare(args: &CompareArgs) -> Result<(), Failure> {
    let (cfg, seed) = learning(&args.learn)?;
    let (dir, _lock) = claim(args.out.as_ref(), || default_base("compare", Some(seed)))?;
    let start = Instant::now();
    let learner = Learner::paper_comparison();
    let report = learn(&learner, &cfg, mix(seed, COMPARE_STREAM), true).map_err(failed)?;
    let seconds = start.elapsed().as_secs_f64();
    let rates = report.success_rate(args.window);
    output::write_atomic(
        &dir.join("success_rate.csv"),
        output::success_rate_csv(&rates),
    )
    .map_err(failed)?;
    plots::success_rate_png(&dir.join("success_rate.png"), &rates, args.window).map_err(failed)?;
    let title = format!(
        "Bare arm after {} trials of Q-learning: the last trial (cf. Fig. 8)",
        cfg.trials
    );
    let caption = format!(
        "bare arm (no springs, no dampers), trial {} of Q-learning",
        cfg.trials
    );
    run_figures::write_response(&dir, &learner.body, &report, &cfg.task, &title, &caption)
        .map_err(failed)?;
    #[derive(Serialize)]
    struct CompareSummary {
        genome: Option<Genome>,
        learner: &'static str,
        #[serde(flatten)]
        figures: Evaluation,
        seed: u64,
        trials: u32,
        window: usize,
        success_rate: Vec<(usize, f64)>,
        seconds: f64,
    }
    let summary = CompareSummary {
        genome: None,
        learner: "bare arm, all four variables observed, Table 8 actions",
        figures: report.figures,
        seed,
        trials: cfg.trials,
        window: args.window,
        success_rate: rates,
        seconds,
    };
    output::write_json(&dir.join("summary.json"), &summary).map_err(failed)?;
    print(&summary, args.json, || {
        format!(
            "compare: {} trials, {} successes, {} failures, {} timeouts, {} steps in {:.3} s → {}",
            cfg.trials,
            report.figures.successes,
            report.figures.failures,
            report.figures.timeouts,
            report.figures.steps,
            seconds,
            dir.display()
        )
    })
}
