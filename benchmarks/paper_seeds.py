"""The paper's experiment at its own scale for several seeds, and a table of what each found.

    python3 benchmarks/paper_seeds.py [--seeds 0 1 2] [--threads 2] [--evolve PATH]
                                      [--table-only]

Runs `evolve --seed S` with the paper's settings (100 generations x 100 individuals x
20 000 trials) into `benchmarks/results/evolve_paper_seedS` for every seed, then writes the
table of what each found to `benchmarks/results/paper_seeds.md`. It resumes as
`machine.evolve_into` says, so it can be killed and started again at any point and loses at
most the generation in progress. `--table-only` writes the table from the folders as they are
(an unfinished run is marked so). Only the standard library is used.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from ablation import learning_free_from
from machine import EVOLVE, RESULTS, cargo, cores, cpu_model, evolve_into, generations

GENERATIONS = 100
TRIALS = 20_000
MAX_FITNESS = 100 * TRIALS


def folder(seed: int) -> Path:
    return RESULTS / f"evolve_paper_seed{seed}"


def row(seed: int) -> str:
    d = folder(seed)
    hist = generations(d)
    name = f"[{seed}]({d.name}/)"
    if len(hist) != GENERATIONS or not (d / "best.json").exists():
        return f"| {name} | unfinished: {len(hist)} of {GENERATIONS} generations | | | | | |"
    best = json.loads((d / "best.json").read_text())
    genome = "".join(map(str, best["genome"]))
    learns = "learns" if best["genome"][2] == 1 else "learning-free"
    free_from = learning_free_from(hist)
    seconds = sum(float(r["seconds"]) for r in hist)
    steps = sum(int(r["steps"]) for r in hist)
    return (
        f"| {name} | `{genome}` | {learns} | {best['fitness'] / MAX_FITNESS:.3f} "
        f"| {'never' if free_from is None else free_from} "
        f"| {float(hist[-1]['mean_fitness']) / MAX_FITNESS:.3f} "
        f"| {steps / 1e9:.1f} × 10⁹ steps, {seconds / 60:.1f} min |"
    )


def table(seeds: list[int]) -> str:
    lines = [
        "# The paper's experiment for several seeds",
        "",
        "Made by `python3 benchmarks/paper_seeds.py --seeds "
        + " ".join(map(str, seeds))
        + "`: the paper's GA and learner at the paper's scale (100 generations × 100 "
        "individuals × 20 000 trials per learning run, `evolve`'s defaults) with each seed; "
        f"table written on {time.strftime('%Y-%m-%d', time.gmtime())} on {cpu_model()}, "
        f"{cores()} cores. Every run folder holds its figures (`fitness.png`, "
        "`genes.png`, `response.png`, `response.gif`) and resumes with `evolve --resume`.",
        "",
        "Fitness is a share of the maximum, 100 × 20 000 (every trial a success). "
        '"Learning-free from": the best individual listed in `generations.csv` has gene 3 = 0 '
        "(it may not act, so it learns nothing) in that generation and every later one. The "
        "minutes are the generations' wall time as `generations.csv` records it, on a "
        "machine shared with other work.",
        "",
        "| seed | best genome | learns? | its fitness | best learning-free from generation "
        "| mean fitness, last generation | cost |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [row(s) for s in seeds if (folder(s) / "generations.csv").exists()]
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--evolve", type=Path, default=EVOLVE)
    ap.add_argument("--table-only", action="store_true")
    a = ap.parse_args()
    if not a.table_only:
        if not a.evolve.exists():
            cargo("build", "--release", "--bin", "evolve")
        for seed in a.seeds:
            want = {"seed": seed, "generations": GENERATIONS}
            evolve_into(a.evolve, folder(seed), ["--seed", str(seed)], a.threads, want)
    out = RESULTS / "paper_seeds.md"
    out.write_text(table(a.seeds))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
