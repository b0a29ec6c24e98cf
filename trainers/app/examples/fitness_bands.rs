//! The figure of `benchmarks/ablation.py`: mean and best fitness per generation of each
//! group of runs, the mean over its seeds with a band from the lowest to the highest.
//!
//!     cargo run --release -p twolink-ve-app --example fitness_bands -- CURVES.csv OUT.png TRIALS
//!
//! `CURVES.csv` has the columns `mode,seed,generation,mean_fitness,best_fitness`; fitness
//! is drawn as a share of the maximum, 100 × TRIALS.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::ExitCode;

use twolink_ve_app::plots::{Band, Panel, bands_png};

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("Error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [csv, out, trials] = args.as_slice() else {
        return Err("expected three arguments: CURVES.csv OUT.png TRIALS".into());
    };
    let trials: f64 = trials
        .parse()
        .map_err(|_| format!("TRIALS: expected a whole number, got `{trials}`"))?;
    let text = std::fs::read_to_string(csv).map_err(|e| format!("cannot read `{csv}`: {e}"))?;
    // mode → generation → per seed (mean, best); modes in order of first appearance.
    let mut order: Vec<String> = Vec::new();
    let mut data: BTreeMap<(usize, u64), Vec<(f64, f64)>> = BTreeMap::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let bad = || {
            format!(
                "`{csv}` line {}: expected mode,seed,generation,mean,best",
                i + 1
            )
        };
        if f.len() != 5 {
            return Err(bad());
        }
        let mode = order.iter().position(|m| m == f[0]).unwrap_or_else(|| {
            order.push(f[0].to_owned());
            order.len() - 1
        });
        let g: u64 = f[2].parse().map_err(|_| bad())?;
        let mean: f64 = f[3].parse().map_err(|_| bad())?;
        let best: f64 = f[4].parse().map_err(|_| bad())?;
        let max = 100.0 * trials;
        data.entry((mode, g))
            .or_default()
            .push((mean / max, best / max));
    }
    let band = |k: usize, pick: fn(&(f64, f64)) -> f64| Band {
        name: format!("learning {}", order[k]),
        points: data
            .range((k, 0)..=(k, u64::MAX))
            .map(|((_, g), runs)| {
                let v: Vec<f64> = runs.iter().map(pick).collect();
                let mean = v.iter().sum::<f64>() / v.len() as f64;
                let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                (*g as f64, mean, lo, hi)
            })
            .collect(),
    };
    let panels: Vec<Panel> = vec![
        (
            "mean fitness of the population".into(),
            (0..order.len()).map(|k| band(k, |r| r.0)).collect(),
        ),
        (
            "best fitness of the population".into(),
            (0..order.len()).map(|k| band(k, |r| r.1)).collect(),
        ),
    ];
    let seeds = data.values().map(Vec::len).max().unwrap_or(0);
    bands_png(
        Path::new(out),
        &format!("Learning free, off and on: mean over {seeds} seeds, band from the lowest to the highest"),
        "fitness / maximum (100 × trials)",
        &panels,
    )
    .map_err(|e| e.to_string())
}
