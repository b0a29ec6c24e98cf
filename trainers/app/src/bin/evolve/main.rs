//! `evolve`: the paper's experiment end to end — evolve bodies and learners with the simple
//! GA (default), learn one genome (`eval`), or run the comparison without evolution
//! (`compare`).

mod cli;
mod commands;
mod landscape;
mod progress;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match commands::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            progress::note(format_args!("Error: {:#}", e.error));
            ExitCode::from(e.code)
        }
    }
}
