//! Replays a finished run from its checkpoint and reports what bounds its wall time: per
//! generation, the learning runs it needed, their steps, the longest of them, and how long
//! two threads take under a few ways of ordering the runs. The model is one run per thread
//! at a time, its time proportional to its steps; the evaluator learns four at a time per
//! thread in lockstep, which this does not model.
//!
//! `cargo run --release -p twolink-ve-app --example schedule -- DIR [THREADS]`

use std::collections::HashMap;
use std::path::PathBuf;

use twolink_trainers::{Evaluation, Evolution, Genome};
use twolink_ve_app::run_dir::RunDir;

/// The makespan of `costs`, taken in the given order by `threads` workers from one queue.
fn list_schedule(costs: &[f64], threads: usize) -> f64 {
    let mut free = vec![0.0f64; threads];
    for &c in costs {
        let i = (0..threads)
            .min_by(|&a, &b| free[a].total_cmp(&free[b]))
            .expect("threads > 0");
        free[i] += c;
    }
    free.into_iter().fold(0.0, f64::max)
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(
        args.next()
            .ok_or_else(|| anyhow::anyhow!("usage: DIR [THREADS]"))?,
    );
    let threads: usize = args.next().map_or(Ok(2), |t| t.parse())?;
    let (_, cp) = RunDir::open(&dir)?;
    let known: HashMap<Genome, Evaluation> = cp.known.iter().copied().collect();
    let mut evo = Evolution::new(cp.settings, 1)?;
    // Over all generations: steps, longest runs, lower bounds, as ordered, longest first.
    let mut totals = [0.0; 5];
    let mut runs = 0usize;
    println!("generation,learning_runs,steps,longest,lower_bound,as_ordered,longest_first");
    while !evo.finished() {
        let asked = evo.ask();
        let costs: Vec<f64> = asked
            .iter()
            .filter(|g| g.learns())
            .map(|g| known[g].steps as f64)
            .collect();
        let total: f64 = costs.iter().sum();
        let max = costs.iter().copied().fold(0.0, f64::max);
        let lb = max.max(total / threads as f64);
        let ordered = list_schedule(&costs, threads);
        let mut sorted = costs.clone();
        sorted.sort_by(|a, b| b.total_cmp(a));
        let best = list_schedule(&sorted, threads);
        let generation = evo.ga().generation();
        println!(
            "{generation},{},{total},{max},{lb},{ordered},{best}",
            costs.len()
        );
        for (sum, x) in totals.iter_mut().zip([total, max, lb, ordered, best]) {
            *sum += x;
        }
        runs += costs.len();
        let evaluations = asked.iter().map(|g| (*g, known[g])).collect();
        evo.tell(evaluations, 0.0)?;
    }
    let [sum, longest, bound, given, lpt] = totals;
    let per = |x: f64| x / sum * threads as f64;
    eprintln!(
        "{runs} learning runs, {sum:.3e} steps. On {threads} threads, taking time as \
         proportional to steps and an even split of each generation as 1: the generations' \
         longest runs add up to {:.3}, no schedule can take less than {:.3}, the evaluator's order \
         taken from one queue to {:.3}, and longest first to {:.3}.",
        per(longest),
        per(bound),
        per(given),
        per(lpt)
    );
    Ok(())
}
