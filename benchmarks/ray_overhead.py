#!/usr/bin/env python3
"""What the Ray driver costs: one paper-scale generation through Ray against the native
binary, in the same run, written to a results file.

    .venv/bin/python benchmarks/ray_overhead.py [--generations N] [--population N]
        [--trials N] [--seed S] [--repeat N] [--binary PATH] [--out FILE]

Runs the native binary (``target/release/evolve``) and the Python driver (``python -m
twolink_ve.evolve --executor ray``, on a Ray instance it starts itself) on the same
generation(s) of benchmarks/configs/paper.toml (by default generation 1, seed 0), ``--repeat``
pairs in turns, and a tiny generation for the fixed costs alone. The results file
(benchmarks/results/ray_overhead.md, or --out) says what each figure is; the script exits 1
if the runs' generations.csv differ. Needs the package with the [ray] extra in this
interpreter; cargo builds the binary if it is missing.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import machine

CONFIG = machine.ROOT / "benchmarks" / "configs" / "paper.toml"


@dataclass
class Run:
    name: str
    generation_s: float
    wall_s: float
    load: tuple[float, float]
    rows: list[str]
    log: str


def timed(name: str, cmd: list[str], out: Path) -> Run:
    """Runs a command writing the run folder ``out``; its wall time, the 1-minute load
    average before and after, and generations.csv without the seconds column."""
    before = os.getloadavg()[0]
    run = [*cmd, "--out", str(out)]
    wall, p = machine.stopwatch(
        subprocess.run, run, cwd=machine.ROOT, capture_output=True, text=True
    )
    after = os.getloadavg()[0]
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stderr}")
    seconds = sum(float(r["seconds"]) for r in machine.generations(out))
    return Run(name, seconds, wall, (before, after), machine.without_seconds(out)[1:], p.stderr)


def pairs_of(commands: dict[str, list[str]], repeat: int, tmp: Path) -> list[tuple[Run, Run]]:
    """``repeat`` runs of the native and the Ray command, the order swapped each time."""
    pairs = []
    for i in range(repeat):
        order = machine.in_turns(list(commands), i)
        done = {
            name: timed(name, commands[name], tmp / f"{i}-{j}") for j, name in enumerate(order)
        }
        native, by_ray = (done[name] for name in commands)
        pairs.append((native, by_ray))
        g = (native.generation_s, by_ray.generation_s)
        print(f"pair {i + 1}: generation {g[0]:.1f} s native, {g[1]:.1f} s through Ray")
    return pairs


def table(pairs: list[tuple[Run, Run]]) -> str:
    return "\n".join(
        f"| {i + 1} | {r.name} | {r.generation_s:.2f} | {r.wall_s:.2f} "
        f"| {r.load[0]:.2f} → {r.load[1]:.2f} |"
        for i, pair in enumerate(pairs)
        for r in machine.in_turns(pair, i)
    )


def ratios(pairs: list[tuple[Run, Run]], field: str) -> str:
    values = [getattr(r, field) / getattr(n, field) for n, r in pairs]
    each = ", ".join(f"{v:.3f}" for v in values)
    return f"{statistics.median(values):.3f} | {each}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--generations", type=int, default=1)
    ap.add_argument("--population", type=int, default=100)
    ap.add_argument("--trials", type=int, default=20_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=2, help="pairs of runs [default: 2]")
    ap.add_argument("--binary", type=Path, default=machine.EVOLVE)
    ap.add_argument("--out", type=Path, default=machine.RESULTS / "ray_overhead.md")
    a = ap.parse_args()
    if not a.binary.exists():
        machine.cargo("build", "--release", "--bin", "evolve")
    import ray  # here, before minutes of work: fails at once when the extra is missing

    def commands(population: int, trials: int) -> dict[str, list[str]]:
        settings = [
            "--config", str(CONFIG), "--generations", str(a.generations),
            "--population", str(population), "--trials", str(trials), "--seed", str(a.seed),
        ]  # fmt: skip
        return {
            "`evolve` (native)": [str(a.binary), *settings],
            "`python -m twolink_ve.evolve --executor ray`": [
                sys.executable, "-m", "twolink_ve.evolve", "--executor", "ray", *settings,
            ],
        }  # fmt: skip

    started = machine.utc_now()
    with tempfile.TemporaryDirectory() as tmp:
        tiny = pairs_of(commands(20, 200), 2, Path(tmp) / "tiny")
        paper = pairs_of(commands(a.population, a.trials), a.repeat, Path(tmp) / "paper")
    runs = [r for pair in paper for r in pair]
    same = all(r.rows == runs[0].rows for r in runs)
    described = next((ln for ln in paper[0][1].log.splitlines() if ln.startswith("evolve:")), "")
    layout = described.split("Ray: ", 1)[-1].split(" → ")[0] if described else "?"
    learning = runs[0].rows[0].split(",")[8] if runs[0].rows else "?"
    fixed_gen = statistics.median(r.generation_s - n.generation_s for n, r in tiny)
    fixed_wall = statistics.median(r.wall_s - n.wall_s for n, r in tiny)
    native_gen = statistics.median(n.generation_s for n, _ in paper)
    native_wall = statistics.median(n.wall_s for n, _ in paper)
    gen_median = statistics.median(r.generation_s / n.generation_s for n, r in paper)
    if gen_median < 1:
        reading = (
            "The paper-scale pairs came out below 1: under this load the Ray worker got more of "
            "the shared CPU than the native binary did. We do not know why (the learning is the "
            "same native code on the same number of threads, and costs the same CPU time in a "
            "Python process as in the binary); read it as no overhead beyond the fixed costs, "
            "not as Ray learning faster. On an idle machine expect the ratio of the fixed costs."
        )
    else:
        reading = (
            "What the paper-scale pairs add to that is the change of load between runs of "
            "several minutes on a shared machine."
        )
    text = f"""# Overhead of the Ray driver

Made by `.venv/bin/python benchmarks/ray_overhead.py` on {started}, commit
{machine.commit()}.
Machine: {machine.cpu_model()}, {machine.cores()} cores, shared with other work: the 1-minute load
average is given before and after each command (about 2 while one of these runs alone on 2
cores; more means other work shared the machine and the wall times measure that too).
Versions: Python {platform.python_version()}, Ray {ray.__version__},
{machine.version("rustc", "--version")}; release build (fat LTO).

Settings: `benchmarks/configs/paper.toml` (Tables 2 and 6) with {a.generations} generation(s)
of {a.population} individuals, {a.trials} trials per learning run, seed {a.seed}
({learning} learning runs in generation 1). Ray: a private instance on this machine
(loopback only) started by the driver, with its default layout: {layout}.
{a.repeat} pairs of runs, the order swapped from one pair to the next.

## A paper-scale generation

| pair | command | generation wall s | whole command wall s | load before → after |
|---|---|---|---|---|
{table(paper)}

| ratio Ray ÷ native | median | each pair | target |
|---|---|---|---|
| generation wall time (with scheduling, transfer) | {ratios(paper, "generation_s")} | ≤ 1.2 |
| whole command wall time (also Ray's start and stop) | {ratios(paper, "wall_s")} | |

Same generations.csv in every run (all but the seconds column): {"yes" if same else "NO"}.

## The fixed costs alone

The same pair on a tiny generation (20 individuals, 200 trials), where nearly all that is
left is overhead:

| pair | command | generation wall s | whole command wall s | load before → after |
|---|---|---|---|---|
{table(tiny)}

Ray adds about {fixed_gen:.2f} s to a generation (sending the batch to a worker and the
answers back, the worker's first import of the package) and {fixed_wall:.1f} s to the whole
command (mostly starting and stopping its instance): the median differences of the pairs.

## Reading

These fixed costs alone would make the paper-scale generation through Ray
{1 + fixed_gen / native_gen:.3f}× the native one ({1 + fixed_wall / native_wall:.3f}× for the
whole command), against the median native figures above. {reading}

The generation's wall time is the `seconds` column of generations.csv, measured by each
driver from asking for the genomes to breeding the next generation. The whole command adds
the process start, for Ray the start and stop of its instance, and the final files (the best
genome learned once more, the figures), the same work for both.
"""
    a.out.write_text(text)
    print(text)
    if not same:
        sys.exit("the runs differ")


if __name__ == "__main__":
    main()
