//! `evolve`: the paper's experiment end to end — evolve bodies and learners with the simple
//! GA (default), learn one genome (`eval`), run the comparison without evolution
//! (`compare`), or every body of the gain grid without torque (`landscape`).

use std::process::ExitCode;

fn main() -> ExitCode {
    ExitCode::from(twolink_ve_app::evolve_cli::main(
        std::env::args_os(),
        "evolve",
    ))
}
