//! Progress of a run: a bar with an ETA on a terminal, plain log lines otherwise.

use std::io::{IsTerminal, Write};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use twolink_trainers::GenerationRecord;

pub struct Progress {
    bar: Option<ProgressBar>,
    quiet: bool,
}

impl Progress {
    /// A bar over `total` generations, `done` of them already done; hidden when stderr is not
    /// a terminal (log lines are printed instead) or when `quiet`.
    pub fn new(total: usize, done: usize, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let bar = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
            bar.set_style(
                ProgressStyle::with_template(
                    "{spinner} generation {pos}/{len} [{bar:30}] {elapsed_precise} ETA {eta_precise}  {msg}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            bar.set_position(done as u64);
            bar
        });
        Self { bar, quiet }
    }

    pub fn generation(&self, r: &GenerationRecord, total: usize) {
        match &self.bar {
            Some(bar) => {
                bar.set_message(r.summary());
                bar.inc(1);
            }
            None if !self.quiet => note(format_args!("{}", r.log_line(total))),
            None => {}
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish();
        }
    }
}

/// A line for the user on stderr (progress, notes, the error): a closed or full stderr
/// (`2>&1 | head`) loses the line, never the run.
pub fn note(line: std::fmt::Arguments<'_>) {
    let _ = writeln!(std::io::stderr(), "{line}");
}

/// A result on stdout, its files already written: a closed or full stdout is a failure
/// of the command (exit code 1), said on stderr.
pub fn result(line: std::fmt::Arguments<'_>) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "{line}")?;
    out.flush()
}
