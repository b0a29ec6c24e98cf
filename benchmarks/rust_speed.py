#!/usr/bin/env python3
"""Speed of the native paths, measured in one run and written to a results file.

    python3 benchmarks/rust_speed.py [--quick] [--paper-run DIR] [--out FILE]
    python3 benchmarks/rust_speed.py --ab REV [--rounds N] [--same-build] [--out FILE]

Measures on this machine, in one run: one physics step and one learning step (criterion,
each beside its anchor); whole learning runs (`evolve eval`, `evolve compare` at the paper's
20 000 trials); a generation on 1 and on 2 threads (exit 1 if their results differ) and how a
small run's cost grows with trials and population; with --paper-run DIR, the figures of a
finished paper-scale run folder. With --ab REV, only the build comparison (REV built for
x86-64-v3, under target/ab/), which writes its own section of the results file and leaves
the rest as it is (exit 1 if the variants' results differ). The results file
(benchmarks/results/rust_speed.md, or --out) says what each row measures. Only the standard
library is used; cargo builds what is needed.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

import machine

LOCK_FLOOR = "lockstep_8_arms_classify_index/semi-implicit-euler"
N8 = "8_runs_1117845_table5"
#: The whole learning runs timed: the paper's genome at 20 000 trials, and `compare`.
EVAL = ["eval", "--genome", "1,1,1,7,8,4,5", "--json"]
COMPARE = ["compare", "--json"]


def criterion_means(home: Path, keep) -> dict[str, float]:
    """ns per element (per step) of every criterion benchmark under `home` whose
    benchmark.json `keep` accepts, by its full id."""
    out = {}
    for est in home.glob("**/new/estimates.json"):
        meta = json.loads((est.parent / "benchmark.json").read_text())
        if keep(meta):
            per = (meta.get("throughput") or {}).get("Elements", 1)
            out[meta["full_id"]] = json.loads(est.read_text())["mean"]["point_estimate"] / per
    return out


def criterion(package: str, bench: str, seconds: float) -> dict[str, float]:
    """Runs one criterion bench; returns ns per element (per step) for each benchmark."""
    machine.output(
        "cargo", "bench", "-q", "-p", package, "--bench", bench, "--",
        "--warm-up-time", "1", "--measurement-time", str(seconds),
    )  # fmt: skip
    home = machine.ROOT / "target" / "criterion"
    return criterion_means(home, lambda meta: meta.get("group_id") == f"{bench}_step")


def timed_run(
    args: list[str], repeat: int = 1, out: bool = False, exe: Path = machine.EVOLVE, env=None
) -> tuple[float, dict]:
    """Wall time (median of `repeat` runs) of `exe ARGS` and the JSON output of the last run;
    with `out`, each run writes its files into a new folder (`--out`), thrown away after."""
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeat):
            to = ["--out", f"{tmp}/{i}"] if out else []
            runs.append(machine.stopwatch(machine.output, str(exe), *args, *to, env=env))
    return statistics.median(t for t, _ in runs), json.loads(runs[-1][1])


def evolve_wall(extra: list[str]) -> tuple[float, int, str]:
    """Wall time of a small evolve run, the learning runs it performed, and its results:
    `generations.csv` without the `seconds` column, then `best.json`."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        wall, _ = machine.stopwatch(
            machine.output, str(machine.EVOLVE), "-q", "--out", str(out), *extra
        )
        runs = sum(int(r["learning_runs"]) for r in machine.generations(out))
        results = "\n".join([*machine.without_seconds(out), (out / "best.json").read_text()])
    return wall, runs, results


def sampled_step_cost(run: Path, n: int, seed: int) -> list[tuple[str, int, float]]:
    """ns per step on one thread of `n` of the run's learning genomes, drawn by their steps (so
    the plain mean estimates the run's) and learned in full (`evolve eval` with the run's seed
    and trials: a run's first trials cost more per step than the rest)."""
    cp = json.loads((run / "checkpoint.json").read_text())
    learners = [(g, f["steps"]) for g, f in cp["known"] if g[2] == 1]
    if not learners:
        return []
    rng = random.Random(seed)
    picked = rng.choices(learners, weights=[st for _, st in learners], k=n)
    out, run_seed = [], str(cp["settings"]["seed"])
    for genome, steps in picked:
        code = ",".join(map(str, genome))
        t, j = timed_run(["eval", "--genome", code, "--seed", run_seed, "--json"])
        out.append(("".join(map(str, genome)), steps, t / j["steps"] * 1e9))
    return out


def schedule_bound(run: Path) -> str:
    """The replay of the run's schedule (trainers/app/examples/schedule.rs), its summary line."""
    res = machine.example("schedule", str(run), "2", capture_output=True, text=True)
    return res.stderr.strip().splitlines()[-1]


def paper_run_summary(
    run: Path, step_ns: float, lock_gain: float, floors: dict[str, float]
) -> list[str]:
    """The figures of a paper-scale run folder, projected with `step_ns` (this build's ns per
    learning step on one thread, `evolve eval`), `lock_gain` (lockstep's speed-up) and
    `floors` (the per-arm cost of a learner's step before any learning, criterion)."""
    rows = machine.generations(run)
    best = (run / "best.json").exists()
    total_s = sum(float(r["seconds"]) for r in rows)
    runs = sum(int(r["learning_runs"]) for r in rows)
    evals = sum(int(r["evaluations"]) for r in rows)
    steps = sum(int(r["steps"]) for r in rows)
    lines = [
        f"Run folder `{run}`: {len(rows)} generations done.",
        "",
        *machine.table_head("figure", "value"),
        f"| wall time (sum of generations) | {total_s:.0f} s ({total_s / 60:.1f} min) |",
        f"| genomes evaluated (cache misses) | {evals} |",
        f"| of which learning runs (gene 3 = 1) | {runs} |",
        f"| integration steps simulated | {steps / 1e9:.1f} × 10⁹ |",
        f"| steps per learning run (mean) | {steps / max(runs, 1) / 1e6:.1f} × 10⁶ |",
        f"| wall time per learning run, 2 threads | {total_s / max(runs, 1):.2f} s |",
        f"| projected wall time of these steps with this build, 2 threads, one run at a time "
        f"(steps × {step_ns:.1f} ns ÷ 2) | {steps * step_ns * 1e-9 / 2 / 60:.1f} min |",
        f"| … four runs at a time in lockstep, as the GA learns them (÷ {lock_gain:.2f}) | "
        f"{steps * step_ns * 1e-9 / 2 / 60 / lock_gain:.1f} min |",
        f"| best individual of the last generation done | `{rows[-1]['best_genome']}`, "
        f"F = {rows[-1]['best_fitness']} |",
        f"| run finished (best.json written) | {'yes' if best else 'no'} |",
        "",
        "Learning runs per generation: " + ", ".join(r["learning_runs"] for r in rows) + ".",
    ]
    sample = sampled_step_cost(run, 8, 1) if (run / "checkpoint.json").is_file() else []
    if sample:
        mean_ns = statistics.mean(ns for _, _, ns in sample)
        lines += [
            "",
            "What a step of the run's learners costs with this build: eight of its learning "
            "genomes drawn in proportion to their steps, each learned in full on one thread "
            "(`evolve eval --genome G --seed 0`):",
            "",
            *machine.table_head("genome", "steps", "ns per step"),
            *[f"| `{g}` | {st / 1e6:.0f} × 10⁶ | {ns:.1f} |" for g, st, ns in sample],
            "",
            f"Mean: {mean_ns:.1f} ns per step, so the run's steps on two threads project to "
            f"{steps * mean_ns * 1e-9 / 2 / 60:.1f} min with this build one run at a time, "
            f"{steps * mean_ns * 1e-9 / 2 / 60 / lock_gain:.1f} min in lockstep. Replaying the "
            "run's generations with their recorded step counts, one run per thread at a time "
            "(`cargo run --release -p twolink-ve-app --example schedule -- DIR`): "
            f"{schedule_bound(run)}",
        ]
    budget_ns = 600 * 2 / steps * 1e9
    floor_what, floor_ns = min(floors.items(), key=lambda kv: kv[1])
    if floor_ns >= budget_ns:
        verdict = (
            "The step count is fixed by the model (docs/MODEL.md) and the seed (the learning "
            "runs and their trials are the experiment), so the exact method cannot finish this "
            "run in 10 minutes on this machine."
        )
    else:
        verdict = f"That leaves {budget_ns - floor_ns:.1f} ns per step for the learning."
    lines += [
        "",
        f"**What a 10-minute run needs.** These {steps / 1e9:.1f} × 10⁹ steps in 600 s on "
        f"two threads leave {budget_ns:.1f} ns per step per thread. What every learner "
        "does every step before it learns anything costs, per arm (the throughput rows "
        "above): "
        + "; ".join(f"{what}, {ns:.1f} ns" for what, ns in floors.items())
        + f". The cheaper, {floor_what}, is {floor_ns / budget_ns:.0%} of that budget before "
        f"any ε draw, greedy choice or update. {verdict}",
    ]
    return lines


AB_TITLE = "## Baseline build against x86-64-v3"
SAME_TITLE = "## This tree against an earlier commit, the same build"
V3_FLAGS = "-C target-cpu=x86-64-v3"
LOCKSTEP_ID = "learning_step/lockstep/" + N8
BATCH_IDS = ["batch_step/threads_1/4096", "batch_step/threads_2/4096"]
#: The rows of the build comparison by their name in the list of every round's values: what
#: each measures (`{}`: its steps). Wall times are given to 2 decimals, the rest to 1.
AB_ROWS = {
    "eval": "`evolve eval --genome 1,1,1,7,8,4,5` (20 000 trials, {:,} steps), wall s",
    "compare": "`evolve compare` (20 000 trials, {:,} steps), wall s",
    "lockstep": "GA's lockstep learning step, eight runs of 1117845 (600 trials), ns per step",
    "batch, 1 thread": "batch step, 4 096 envs, 1 thread, ns per env",
    "batch, 2 threads": "batch step, 4 096 envs, 2 threads, ns per env",
}


def ab_build(src: Path, target: Path, rustflags: str) -> dict[str, Path]:
    """Builds `evolve` and the learning and batch benches of the tree `src` into `target`
    with exactly `rustflags`; returns the executables by name."""
    env = {**os.environ, "CARGO_TARGET_DIR": str(target), "RUSTFLAGS": rustflags}
    exes = {"evolve": target / "release" / "evolve"}
    # The binary by its name, wherever in the workspace it lives; then the benches, with the
    # release profile (the bench profile is the same).
    machine.output("cargo", "build", "-q", "--release", "--bin", "evolve", cwd=src, env=env)
    for package, bench in [("twolink-trainers", "learning"), ("twolink-env-core", "batch")]:
        out = machine.output("cargo", "build", "-q", "--release", "-p", package, "--bench", bench,
                 "--message-format=json", cwd=src, env=env)  # fmt: skip
        for line in out.splitlines():
            msg = json.loads(line)
            art = msg.get("reason") == "compiler-artifact" and msg.get("executable")
            if art and msg["target"]["name"] == bench:
                exes[bench] = Path(msg["executable"])
    return exes


def ab_criterion(exe: Path, ids: list[str], seconds: float, env: dict) -> dict[str, float]:
    """ns per element of the criterion benchmarks `ids` of the bench binary `exe`."""
    with tempfile.TemporaryDirectory() as home:
        env = {**env, "CRITERION_HOME": home}
        for bid in ids:
            machine.output(str(exe), "--bench", "--warm-up-time", "1", "--measurement-time",
                           str(seconds), f"^{bid}$", env=env)  # fmt: skip
        return criterion_means(Path(home), lambda meta: meta["full_id"] in ids)


def ab_results(evolve: Path, env: dict, tmp: Path) -> str:
    """What a variant computes (listed in the section's "Results:"), run in the new folder
    `tmp`; wall times taken out."""
    tmp.mkdir()
    parts = []
    for name, args in [
        ("eval", [*EVAL, "--trials", "2000"]),
        ("compare", [*COMPARE, "--trials", "2000"]),
        ("evolve", ["--generations", "3", "--population", "20", "--trials", "500",
                    "--seed", "2", "-q"]),
    ]:  # fmt: skip
        out = tmp / name
        stdout = machine.output(str(evolve), *args, "--out", str(out), env=env)
        if stdout.strip():
            j = json.loads(stdout)
            j.pop("seconds", None)
            parts.append(json.dumps(j, sort_keys=True))
        for f in sorted(out.glob("*.csv")):
            gens = f.name == "generations.csv"
            rows = machine.without_seconds(out) if gens else f.read_text().splitlines()
            parts.append(f.name + "\n" + "\n".join(rows))
        if (out / "best.json").exists():
            parts.append((out / "best.json").read_text())
    return "\n".join(parts)


def ab(rev: str, rounds: int, seconds: float, out_file: Path, same_build: bool = False) -> int:
    """The build comparison of --ab (and --same-build); writes its section of `out_file`."""
    load_start = os.getloadavg()
    short = machine.output("git", "rev-parse", "--short", rev).strip()
    ab_dir = machine.ROOT / "target" / "ab"
    src = ab_dir / f"src-{short}"
    if not src.is_dir():
        src.parent.mkdir(parents=True, exist_ok=True)
        archive = machine.output("git", "archive", "--prefix", f"src-{short}/", rev, text=False)
        subprocess.run(["tar", "-x", "-C", str(src.parent)], input=archive, check=True)
    print("building both variants (fat LTO; slow)", file=sys.stderr)
    flags = "" if same_build else V3_FLAGS
    v3 = ab_build(src, ab_dir / ("rev-baseline" if same_build else "v3"), flags)
    base = ab_build(machine.ROOT, ab_dir / "baseline", "")
    plain = {k: v for k, v in os.environ.items() if k != "TWOLINK_SIMD"}
    # A: commit REV; B: this tree, dispatched; C: this tree, the portable path forced.
    variants = [(v3, plain), (base, plain), (base, {**plain, "TWOLINK_SIMD": "portable"})]
    times: list[defaultdict[str, list[float]]] = [defaultdict(list) for _ in variants]
    steps = {}
    for k in range(rounds):
        for i in machine.in_turns(range(len(variants)), k):
            exes, env = variants[i]
            for name, args in [("eval", EVAL), ("compare", COMPARE)]:
                wall, j = timed_run(args, out=True, exe=exes["evolve"], env=env)
                steps[name] = j["steps"]
                times[i][name].append(wall)
            crit = ab_criterion(exes["learning"], [LOCKSTEP_ID], seconds, env)
            crit |= ab_criterion(exes["batch"], BATCH_IDS, seconds, env)
            for r, bid in zip(list(AB_ROWS)[2:], [LOCKSTEP_ID, *BATCH_IDS], strict=True):
                times[i][r].append(crit[bid])
    with tempfile.TemporaryDirectory() as tmp:
        results = {
            ab_results(ex["evolve"], env, Path(tmp, str(i)))
            for i, (ex, env) in enumerate(variants)
        }
    same = len(results) == 1
    load_end = os.getloadavg()
    title = SAME_TITLE if same_build else AB_TITLE
    a_is = (
        f"A is commit {short} built for the baseline x86-64 target, as B is (the A/B of a "
        "change of the code: both find AVX2 + FMA at run time). "
        if same_build
        else f"A is commit {short} built for x86-64-v3 (`RUSTFLAGS={V3_FLAGS}`; "
        "a CPU without AVX2 cannot run it). "
    )
    a_col = "A: baseline" if same_build else "A: x86-64-v3"
    lines = [
        title,
        "",
        f"Made by `python3 benchmarks/rust_speed.py --ab {rev} --rounds {rounds}"
        f"{' --same-build' if same_build else ''}` on {machine.utc_now()}. Machine: "
        f"{machine.cpu_model()}, {machine.cores()} cores shared with other work, "
        f"{machine.load_span(load_start, load_end)}. "
        f"Toolchain: {machine.version('rustc', '--version')}; release profile (fat LTO).",
        "",
        a_is + "B is this tree built for the baseline x86-64 target (the wheel's build: the "
        "run-time choice of docs/PERFORMANCE.md); C is B with the portable path forced "
        "(`TWOLINK_SIMD=portable`). Each in its own CARGO_TARGET_DIR; the three measured in "
        f"turns, {rounds} rounds, each round in another order; the median of the rounds, and "
        "the ratio of the fastest rounds too (on a shared machine, the least disturbed).",
        "",
        f"| what | {a_col} | B: baseline | B ÷ A | B ÷ A, fastest rounds | C: portable | C ÷ A |",
        "|---|---|---|---|---|---|---|",
    ]
    every = []  # every round's values of each row
    for r, what in AB_ROWS.items():
        d = 2 if what.endswith("wall s") else 1
        (a, fa), (b, fb), (c, _) = ((statistics.median(t[r]), min(t[r])) for t in times)
        lines.append(f"| {what.format(steps.get(r))} | {a:.{d}f} | {b:.{d}f} | {b / a:.3f} | "
                     f"{fb / fa:.3f} | {c:.{d}f} | {c / a:.2f} |")  # fmt: skip
        every.append(f"- {r}: " + "; ".join(", ".join(f"{v:.{d}f}" for v in t[r]) for t in times))
    lines += [
        "",
        "Results: "
        + (
            "identical on A, B and C (the eval and compare reports, their last trials step by "
            "step, success_rate.csv, and a small evolution's generations.csv without its "
            "`seconds` column and best.json)."
            if same
            else "**DIFFERENT between the variants.**"
        ),
        "",
        "Every round's values (A, B, C):",
        "",
        *every,
    ]
    text = out_file.read_text() if out_file.exists() else "# Native speed\n"
    section = "\n".join(lines) + "\n"
    if title in text:
        head, rest = text.split(title, 1)
        tail = rest[rest.find("\n## ") + 1 :] if "\n## " in rest else ""
        text = head + section + ("\n" + tail if tail else "")
    elif "\n## " in text:
        i = text.index("\n## ") + 1
        text = text[:i] + section + "\n" + text[i:]
    else:
        text = text.rstrip("\n") + "\n\n" + section
    machine.write_whole(out_file, text)
    print(f"wrote {out_file}")
    if not same:
        print("error: the variants gave different results", file=sys.stderr)
        return 1
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="shorter measurements (noisier)")
    ap.add_argument("--paper-run", type=Path, help="a paper-scale evolve run folder to report")
    ap.add_argument("--out", type=Path, default=machine.RESULTS / "rust_speed.md")
    ap.add_argument("--ab", metavar="REV", help="only the build comparison against REV")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of the build comparison")
    ap.add_argument(
        "--same-build",
        action="store_true",
        help="with --ab: build REV for the baseline target too (the A/B of a code change)",
    )
    a = ap.parse_args()
    if a.same_build and not a.ab:
        ap.error("--same-build goes with --ab REV")
    if a.ab:
        if a.rounds < 1:
            ap.error(f"--rounds {a.rounds}: expected a whole number of at least 1")
        return ab(a.ab, a.rounds, 2 if a.quick else 4, a.out, a.same_build)
    if a.paper_run and not (a.paper_run / "generations.csv").is_file():
        ap.error(f"--paper-run {a.paper_run}: no generations.csv there")

    load_start = os.getloadavg()
    machine.output("cargo", "build", "-q", "--release", "--bin", "evolve")
    secs, rep = (2, 1) if a.quick else (5, 3)
    phys = criterion("twolink-env-core", "physics", secs)
    learn = criterion("twolink-trainers", "learning", secs)
    eval_s, eval_j = timed_run(EVAL, rep)
    cmp_s, cmp_j = timed_run(COMPARE, rep, out=True)
    # The speed-up on a generation of the paper's shape, its learners as many as in the
    # paper's first generation; each pair back to back, as the machine's speed drifts.
    gen1 = ["--generations", "1", "--population", "100", "--seed", "0", "--trials", "2000"]
    pairs, gen1_results = [], set()
    for _ in range(rep):
        w1, gen1_runs, r1 = evolve_wall([*gen1, "--threads", "1"])
        w2, _, r2 = evolve_wall([*gen1, "--threads", "2"])
        pairs.append((w1, w2))
        gen1_results |= {r1, r2}
    speedup = statistics.median(w1 / w2 for w1, w2 in pairs)
    small = ["--generations", "3", "--population", "30", "--seed", "1"]
    t2, runs2, _ = evolve_wall([*small, "--trials", "2000", "--threads", "2"])
    t4k, _, _ = evolve_wall([*small, "--trials", "4000", "--threads", "2"])
    p60, runs60, _ = evolve_wall(["--generations", "3", "--population", "60", "--seed", "1",
                                  "--trials", "2000", "--threads", "2"])  # fmt: skip
    same = len(gen1_results) == 1

    def p(key: str) -> float:
        return phys.get(f"physics_step/{key}", float("nan"))

    def lstep(kind: str, name: str) -> float:
        return learn.get(f"learning_step/{kind}/{name}", float("nan"))

    load_end = os.getloadavg()
    eval_ns = eval_s / eval_j["steps"] * 1e9
    cmp_ns = cmp_s / cmp_j["steps"] * 1e9
    n9, n100 = "9_actions_bare_arm_table8", "100_actions_1117845_table5"
    lock_gain = lstep("one_at_a_time", N8) / lstep("lockstep", N8)
    classify8 = p("throughput_8_arms_classify/semi-implicit-euler")

    def vs(ours: float, anchor: float) -> str:
        """Three cells: our ns per step, the anchor's and how many times faster ours is."""
        return f"{ours:.1f} | {anchor:.1f} | {anchor / ours:.2f}"

    lines = [
        "# Native speed",
        "",
        f"Made by `python3 benchmarks/rust_speed.py{' --quick' if a.quick else ''}"
        f"{f' --paper-run {a.paper_run}' if a.paper_run else ''}` on {machine.utc_now()}, "
        f"commit {machine.commit()}.",
        f"Machine: {machine.cpu_model()}, {machine.cores()} cores, "
        f"{machine.load_span(load_start, load_end)}; "
        "ratios to the anchor come from the same run.",
        f"Toolchain: {machine.version('rustc', '--version')}; release profile (fat LTO, "
        "baseline target, run-time dispatch).",
        "",
        "## One step",
        "",
        *machine.table_head("what", "ns per step", "anchor ns", "anchor ÷ ours", "target"),
        f"| physics, one arm serially (latency) | "
        f"{vs(p('latency/semi-implicit-euler'), p('latency/anchor_textbook_euler'))} | ≤ 15 |",
        f"| physics, one arm serially, state kept in registers (1 000 steps per iteration) | "
        f"{p('latency_in_registers/semi-implicit-euler'):.1f} | | | ≤ 15 |",
        f"| physics, eight independent arms (throughput) | "
        f"{p('throughput_8_arms/semi-implicit-euler'):.1f} | | | ≤ 15 |",
        f"| physics RK4, one arm | {p('latency/rk4'):.1f} | | | |",
        f"| arm step + classification + state index | "
        f"{p('arm_step_classify_index/semi-implicit-euler'):.1f} | | | |",
        "| arm step + classification, eight independent arms (throughput) | "
        f"{classify8:.1f} | | | |",
        f"| learning step, 9 actions (Table 8) | "
        f"{vs(lstep('native', n9), lstep('anchor_plain', n9))} | |",
        f"| learning step, 100 actions (Table 5, 1117845) | "
        f"{vs(lstep('native', n100), lstep('anchor_plain', n100))} | ≤ 25 |",
        "",
        "Learning runs side by side, as the GA runs them (the anchor here is the same eight "
        "runs learned one after another by the native learner):",
        "",
        *machine.table_head("what", "ns per step", "anchor ns", "anchor ÷ ours"),
        f"| arms in lockstep: step + classification + state index, eight arms as two `Arms4` "
        f"(throughput) | {p(LOCK_FLOOR):.1f} | {classify8:.1f} (one by one, no index) | "
        f"{classify8 / p(LOCK_FLOOR):.2f} |",
        f"| learning step, eight runs of 1117845 (600 trials), four at a time in lockstep | "
        f"{vs(lstep('lockstep', N8), lstep('one_at_a_time', N8))} |",
        "",
        "The anchor is `plain_learn` (trainers/tests/support/plain.rs) with textbook physics: the "
        "Q-row scanned at every step, M(q) and h as matrices with an LU solve and libm trig. "
        "The first physics row passes the state through `black_box` after every step, so each "
        "step also waits for a store and a load; the in-register row steps 1 000 times per "
        "iteration from a local copy, as a learner's loop can.",
        "",
        "## Whole learning runs (20 000 trials)",
        "",
        *machine.table_head("command", "steps", "wall s", "ns per step", "target"),
        f"| `evolve eval --genome 1,1,1,7,8,4,5` | {eval_j['steps']:,} | {eval_s:.2f} | "
        f"{eval_ns:.1f} | ≤ 1 s |",
        f"| `evolve compare` | {cmp_j['steps']:,} | {cmp_s:.2f} | {cmp_ns:.1f} | ≤ 1 s |",
        "",
        "## Evolution",
        "",
        "**Threads.** The paper's first generation (`--generations 1 --population 100 "
        f"--seed 0`) at 2 000 trials: {gen1_runs} learning runs. Timed on 1 and on 2 threads, "
        f"{len(pairs)} pair(s) back to back:",
        "",
        *machine.table_head("pair", "1 thread, wall s", "2 threads, wall s", "speed-up"),
        *(
            f"| {i + 1} | {w1:.1f} | {w2:.1f} | {w1 / w2:.2f}× |"
            for i, (w1, w2) in enumerate(pairs)
        ),
        "",
        f"Speed-up from 1 to 2 threads: {speedup:.2f}× (median of the pairs; results "
        f"{'identical' if same else 'DIFFERENT: a determinism bug'} on every run). A "
        "generation's last learning run cannot be split, so a generation of few learners "
        "scales less.",
        "",
        "**Trials and population.** `evolve --generations 3 --population 30 --seed 1` on 2 "
        "threads (and variations):",
        "",
        *machine.table_head("run", "learning runs", "wall s"),
        f"| 2 000 trials | {runs2} | {t2:.1f} |",
        f"| 4 000 trials | {runs2} | {t4k:.1f} |",
        f"| 2 000 trials, population 60 | {runs60} | {p60:.1f} |",
        "",
        f"Cost grows with the trials as {t4k / t2:.2f}× for twice the trials (later trials of "
        "a learner are shorter or longer as it learns) and with the population through the "
        f"learning runs it brings ({runs60} against {runs2}: {p60 / t2:.2f}× the time).",
        "",
    ]
    if a.paper_run:
        floors = {
            "stepping the arm and classifying the state, eight arms one by one": classify8,
            "the same and the state index, eight arms in lockstep": p(LOCK_FLOOR),
        }
        lines += ["## The paper-scale run", "",
                  *paper_run_summary(a.paper_run, eval_ns, lock_gain, floors), ""]  # fmt: skip
    a.out.parent.mkdir(parents=True, exist_ok=True)
    machine.write_whole(a.out, "\n".join(lines))
    print(f"wrote {a.out}")
    if not same:
        print("error: 1 and 2 threads gave different results", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
