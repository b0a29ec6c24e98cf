//! `evolve landscape`: every body of the gain grid in one passive trial (no torque, no
//! learning), as `landscape.csv` and `landscape.png`.

use std::path::PathBuf;
use std::time::Instant;

use crate::{output, plots};
use clap::Args;
use twolink_env_core::Integrator;
use twolink_trainers::landscape::{landscape_csv, passive_landscape, shares};
use twolink_trainers::{LearnConfig, MAX_THREADS};

use super::cli::whole;
use super::commands::{Failure, claim, failed, say};
use crate::run_dir::default_base;

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct LandscapeArgs {
    /// Folder to write landscape.csv and landscape.png into; it must not exist or be empty
    /// [default: runs/landscape__T, T the Unix time].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Integrator of the arm: semi-implicit-euler (default) or rk4.
    #[arg(long, value_name = "NAME")]
    pub integrator: Option<Integrator>,
    /// Worker threads; 0 uses every core. Results do not depend on it.
    #[arg(long, value_name = "N", value_parser = whole::<usize>(0, MAX_THREADS as u64), default_value_t = 0)]
    pub threads: usize,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

pub fn landscape(args: &LandscapeArgs) -> Result<(), Failure> {
    let cfg = LearnConfig {
        integrator: args.integrator.unwrap_or_default(),
        ..LearnConfig::default()
    };
    let (dir, _lock) = claim(args.out.as_ref(), || default_base("landscape", None))?;
    let start = Instant::now();
    let bodies = passive_landscape(&cfg, args.threads).map_err(failed)?;
    let seconds = start.elapsed().as_secs_f64();
    output::write_atomic(&dir.join("landscape.csv"), landscape_csv(&bodies)).map_err(failed)?;
    let subtitle = format!(
        "genome 0 0 0 c1 c2 k1 k2: no state, no torque; start q1 = q2 = π/6 rad at rest; {} integrator, dt = {} s",
        cfg.integrator, cfg.task.dt
    );
    plots::landscape_png(
        &dir.join("landscape.png"),
        &bodies,
        cfg.task.max_steps,
        cfg.task.dt,
        &subtitle,
    )
    .map_err(failed)?;
    if !args.quiet {
        let [s, f, t] = shares(&bodies).map(|x| 100.0 * x);
        say(format_args!(
            "landscape: {} bodies in {seconds:.2} s: {s:.1} % success, {f:.1} % failure, {t:.1} % timeout → {}",
            bodies.len(),
            dir.display()
        ))?;
    }
    Ok(())
}
