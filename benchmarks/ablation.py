"""The ablation of gene 3: evolution with learning free, off and on, over several seeds.

    python3 benchmarks/ablation.py [--seeds 0 1 2] [--generations 20] [--population 20]
                                   [--trials 2000] [--threads 2] [--out DIR] [--evolve PATH]

Runs `evolve --learning MODE --seed S` for every mode and seed into `DIR/runs/MODE__seedS`,
then writes `DIR/README.md` (the table, and what the modes and columns are), `DIR/curves.csv`
and `DIR/fitness.png` (drawn by the app crate's `fitness_bands` example). It resumes as
`machine.evolve_into` says, so a killed script loses at most the generation in progress. Only
the standard library is used.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path

import machine

MODES = ("free", "off", "on")
SIZES = ("generations", "population", "trials")


def learning_free_from(history: list[dict]) -> int | None:
    """The first generation from which the listed best individual never learns again."""
    first = None
    for r in history:
        learns = r["best_genome"][2] == "1"
        first = None if learns else first or int(r["generation"])
    return first


def spread(values: list[float], scale: float = 1.0) -> str:
    lo, hi = min(values) / scale, max(values) / scale
    mean = sum(values) / len(values) / scale
    return f"{mean:.3f}" if len(values) == 1 else f"{mean:.3f} ({lo:.3f} … {hi:.3f})"


def table_row(name: str, hist: list[list[dict]], best: list[dict], max_f: float) -> str:
    free_from = [learning_free_from(h) for h in hist]
    return "| {} | {} | {} | {} | {} | {} |".format(
        name,
        spread([float(h[-1]["best_fitness"]) for h in hist], max_f),
        spread([float(h[-1]["mean_fitness"]) for h in hist], max_f),
        ", ".join("never" if g is None else str(g) for g in free_from),
        ", ".join("`" + "".join(map(str, b["genome"])) + "`" for b in best),
        sum(int(r["learning_runs"]) for h in hist for r in h),
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--generations", type=int, default=20)
    ap.add_argument("--population", type=int, default=20)
    ap.add_argument("--trials", type=int, default=2000)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", type=Path, default=machine.RESULTS / "ablation")
    ap.add_argument(
        "--evolve",
        type=Path,
        help="the evolve binary (default: build and use target/release/evolve)",
    )
    a = ap.parse_args()
    for name in ("generations", "population", "trials", "threads"):
        if getattr(a, name) < 1:
            ap.error(f"--{name} must be an integer of at least 1, got {getattr(a, name)}")
    if min(a.seeds) < 0:
        ap.error(f"--seeds must be whole numbers (0, 1, 2, ...), got {a.seeds}")
    if a.evolve is None:
        machine.cargo("build", "-q", "--release", "--bin", "evolve")
        a.evolve = machine.EVOLVE
    runs = a.out / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    sizes = [f for k in SIZES for f in (f"--{k}", str(getattr(a, k)))]
    # The settings a run folder must hold, in the order a refusal names them.
    scale = {k: getattr(a, k) for k in ("population", "generations", "trials")}
    for mode in MODES:
        for seed in a.seeds:
            start = ["--learning", mode, "--seed", str(seed), *sizes]
            wanted = {"seed": seed, **scale, "learning": mode}
            machine.evolve_into(a.evolve, runs / f"{mode}__seed{seed}", start, a.threads, wanted)

    max_f = 100 * a.trials
    hist = {m: {s: machine.generations(runs / f"{m}__seed{s}") for s in a.seeds} for m in MODES}
    curves = [
        {"mode": m, "seed": s, **{k: r[k] for k in ("generation", "mean_fitness", "best_fitness")}}
        for m in MODES
        for s, h in hist[m].items()
        for r in h
    ]
    best = {
        m: [json.loads((runs / f"{m}__seed{s}" / "best.json").read_text()) for s in a.seeds]
        for m in MODES
    }
    table = [table_row(m, list(hist[m].values()), best[m], max_f) for m in MODES]
    paper = machine.RESULTS / "evolve_paper_seed0"
    if (paper / "best.json").exists():
        cfg = json.loads((paper / "checkpoint.json").read_text())["settings"]
        name = "free, the paper's scale (seed 0, `../evolve_paper_seed0`)"
        best_json = json.loads((paper / "best.json").read_text())
        max_paper = 100 * cfg["learning"]["trials"]
        table.append(table_row(name, [machine.generations(paper)], [best_json], max_paper))
    every = [hist[m][s] for m in MODES for s in a.seeds]
    steps = sum(float(r["steps"]) for h in every for r in h)
    runs_total = sum(int(r["learning_runs"]) for h in every for r in h)
    wall = sum(float(r["seconds"]) for h in every for r in h)
    wall_by_mode = {
        m: sum(float(r["seconds"]) for s in a.seeds for r in hist[m][s]) for m in MODES
    }
    final_mean = {
        m: sum(float(hist[m][s][-1]["mean_fitness"]) for s in a.seeds) / len(a.seeds) / max_f
        for m in MODES
    }
    ranking = ", ".join(
        f"{m} {v:.3f}" for m, v in sorted(final_mean.items(), key=lambda kv: -kv[1])
    )
    csv_path = a.out / "curves.csv"
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(curves[0]))
        w.writeheader()
        w.writerows(curves)
    machine.example("fitness_bands", str(csv_path), str(a.out / "fitness.png"), str(a.trials))
    commit, cpu = machine.commit(), machine.cpu_model()
    version = machine.output(str(a.evolve), "--version", cwd=None).strip()
    seeds = " ".join(map(str, a.seeds))
    command = (
        f"python3 benchmarks/ablation.py --seeds {seeds} {' '.join(sizes)} --threads {a.threads}"
    )
    day = time.strftime("%Y-%m-%d", time.gmtime())
    readme = (
        f"""# Ablation of gene 3: learning free, off and on

Made by

```sh
{command}
```

with {version} at commit {commit} on {day}, on {cpu} ({machine.cores()} cores,
shared with other jobs: the wall times below are no benchmark). Every mode runs the paper's
GA and learner on a reduced scale: {a.generations} generations × {a.population} individuals
× {a.trials} trials per learning run (the paper: 100 × 100 × 20 000), seeds {seeds}. The
modes: **free** — gene 3 evolves like every other gene (the paper); **off** — gene 3 held at
0, bodies only, nothing learns; **on** — gene 3 held at 1, every individual learns.

Fitness is given as a share of the maximum, 100 × {a.trials} = {max_f} (every trial a
success): the mean over the seeds, with the lowest and highest seed in brackets.

| learning | best fitness, last generation | mean fitness, last generation \
| best individual learning-free from generation (per seed) \
| best of the last generation (per seed) | learning runs (all seeds) |
|---|---|---|---|---|---|
"""
        + "\n".join(table)
        + f"""

Final mean fitness, highest first: {ranking}.

"learning-free from generation g": the best individual listed in `generations.csv` (the first
with the best fitness) has gene 3 = 0 in generation g and in every later one; "never": the
best of the last generation learns.

![fitness](fitness.png)

`fitness.png`: the mean fitness of the population (left) and the best (right) per
generation of each mode: the mean over the seeds, the band from the lowest to the highest
seed. `curves.csv` holds the numbers, `runs/` the run folders (without their figures and
`response.csv`, which `evolve --resume runs/MODE__seedS` draws again).

Cost of the reduced runs: {steps / 1e9:.2f} × 10⁹ integration steps and {runs_total} learning
runs in all; the generations took {wall:.0f} s of wall time as the runs' `generations.csv`
records it ({", ".join(f"{m} {t:.0f} s" for m, t in wall_by_mode.items())}, over all seeds),
at `nice -n 10` beside the other jobs of the machine (load 10–15 on 2 cores): at the 30 ns
a step a thread of `../evolve_paper_seed0`, the same steps take about
{steps * 30e-9 / 2 / 60:.1f} min on 2 idle cores.
"""
    )
    (a.out / "README.md").write_text(readme)
    print(f"wrote {a.out / 'README.md'} and {a.out / 'fitness.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
