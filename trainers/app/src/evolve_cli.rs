//! The `evolve` command line: the GA run (the default), `eval`, `compare` and `landscape`,
//! with their exit codes (0 done, 1 a failure while running, 2 bad input with nothing
//! written). The binary is this module's [`main`]; the Python package runs `eval`, `compare`
//! and `landscape` through it too, so a wheel has every command.

mod cli;
mod commands;
mod landscape;
mod progress;

use std::ffi::OsString;

use clap::{CommandFactory, FromArgMatches};

/// The commands besides the run, each with its one-line description, as `--help` lists
/// them.
pub fn commands() -> Vec<(String, String)> {
    cli::Cli::command()
        .get_subcommands()
        .map(|c| {
            let about = c.get_about().map(ToString::to_string).unwrap_or_default();
            (c.get_name().to_owned(), about)
        })
        .collect()
}

/// Runs the command line `args` (the program's name first), printing as the binary does;
/// `prog` names the program in usage and help. Returns the exit code.
pub fn main(args: impl IntoIterator<Item = OsString>, prog: &str) -> u8 {
    let parsed = cli::Cli::command()
        .name(prog.to_owned())
        .bin_name(prog.to_owned())
        .try_get_matches_from(args)
        .and_then(|m| cli::Cli::from_arg_matches(&m));
    let args = match parsed {
        Ok(args) => args,
        // clap's own text: bad flags (2), --help and --version (0).
        Err(e) => {
            let _ = e.print();
            return u8::try_from(e.exit_code()).unwrap_or(2);
        }
    };
    match commands::run(args) {
        Ok(()) => 0,
        Err(e) => {
            progress::note(format_args!("Error: {:#}", e.error));
            e.code
        }
    }
}
