#!/usr/bin/env python3
"""The env benchmark of two installs of the package, in turns, in one run: A/B of a change.

    python3 benchmarks/env_ab.py --a PYTHON_A --b PYTHON_B [--label-a TEXT] [--label-b TEXT]
        [--rounds N] [--sizes N ...] [--out FILE]

``PYTHON_A`` and ``PYTHON_B`` are the interpreters of two venvs, each with its own build of
``twolink_ve`` installed (e.g. today's main and a branch). Each round runs
``benchmarks/bench_env.py`` once under each, in turns; the results file
(``benchmarks/results/env_speed_ab.md``, or ``--out``) says what its table holds.
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from machine import RESULTS, ROOT, cores, cpu_model, in_turns, load_span, utc_now, write_whole

BENCH = ROOT / "benchmarks" / "bench_env.py"
ACROBOT = ("single", "Acrobot-v1", 1)
SINGLE = ("single", "TwoLinkVE-v0", 1)


def one_round(python: str, sizes: list[int], repeats: int) -> dict[tuple, float]:
    """Steps per second of every row of one bench_env.py run under ``python``."""
    with tempfile.TemporaryDirectory() as out:
        subprocess.run(
            [python, str(BENCH), "--out", out, "--max-sync", "1", "--repeats", str(repeats),
             "--sizes", *map(str, sizes)],
            check=True, capture_output=True, text=True, cwd=ROOT,
        )  # fmt: skip
        with open(Path(out) / "env_speed.csv", newline="") as f:
            return {
                (r["kind"], r["env"], int(r["num_envs"])): float(r["steps_per_s"])
                for r in csv.DictReader(f)
            }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--a", required=True, help="the interpreter of install A (the anchor)")
    ap.add_argument("--b", required=True, help="the interpreter of install B (the change)")
    ap.add_argument("--label-a", default="A")
    ap.add_argument("--label-b", default="B")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=5, help="timed windows per figure and run")
    ap.add_argument("--sizes", type=int, nargs="*", default=[1, 64, 4096, 65536])
    ap.add_argument("--out", type=Path, default=RESULTS / "env_speed_ab.md")
    a = ap.parse_args()
    if a.rounds < 1:
        ap.error(f"invalid --rounds {a.rounds}: expected at least 1")
    for name in ("a", "b"):
        try:  # the package and the benchmark's dependencies
            cmd = [getattr(a, name), "-c", "import twolink_ve, numpy, gymnasium"]
            subprocess.run(cmd, check=True, capture_output=True, text=True)
        except (OSError, subprocess.CalledProcessError) as e:
            ap.error(f"invalid --{name} {getattr(a, name)}: cannot import twolink_ve there ({e})")
    load_start = os.getloadavg()
    runs: dict[str, list[dict[tuple, float]]] = {"a": [], "b": []}
    for k in range(a.rounds):
        for side in in_turns("ab", k):
            print(f"round {k + 1}/{a.rounds}: {getattr(a, 'label_' + side)}", file=sys.stderr)
            runs[side].append(one_round(getattr(a, side), a.sizes, a.repeats))
    load_end = os.getloadavg()
    keys = [k for k in runs["a"][0] if k in runs["b"][0]]
    lines = [
        "# Environment speed, A/B",
        "",
        f"Made by `python3 benchmarks/env_ab.py --label-a '{a.label_a}' --label-b "
        f"'{a.label_b}' --rounds {a.rounds} --repeats {a.repeats} --sizes "
        f"{' '.join(map(str, a.sizes))}` on {utc_now()}. Machine: {cpu_model()}, "
        f"{cores()} cores shared with other work, {load_span(load_start, load_end)}.",
        "",
        f"A: {a.label_a}. B: {a.label_b}. Each round runs `benchmarks/bench_env.py` under A "
        f"and under B, in alternating order; every figure is the best of {a.repeats} windows "
        "of 0.2 s within its run; the table gives the median over the rounds, the ratio of "
        "the medians and of the fastest rounds (on a shared machine the least disturbed).",
        "",
        "| env | sub-envs | A: steps/s | B: steps/s | B ÷ A | B ÷ A, fastest rounds |",
        "|---|---|---|---|---|---|",
    ]
    for key in keys:
        va, vb = ([r[key] for r in runs[side]] for side in "ab")
        ma, mb = statistics.median(va), statistics.median(vb)
        lines.append(
            f"| {key[1]} | {key[2]:,} | {ma:,.0f} | {mb:,.0f} | {mb / ma:.3f} | "
            f"{max(vb) / max(va):.3f} |"
        )
    if SINGLE in keys and ACROBOT in keys:
        lines += [
            "",
            "The single env against Acrobot-v1, round by round (the target is ≥ 25×):",
            "",
        ]
        for side in ("a", "b"):
            ratios = ", ".join(f"{r[SINGLE] / r[ACROBOT]:.1f}×" for r in runs[side])
            lines.append(f"- {getattr(a, 'label_' + side)}: {ratios}")
    lines.append("")
    write_whole(a.out, "\n".join(lines))
    print(f"wrote {a.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
