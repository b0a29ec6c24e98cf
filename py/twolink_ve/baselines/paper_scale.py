"""The paper's native Q-learner at the paper's scale (N = 20 000 trials), on the env-step
axis, for the bodies of the comparison: how many env steps the deep learners' budget is
short of.

``python -m twolink_ve.baselines.paper_scale --out FILE.md [--trials N] [--seeds K]``

Curve points are taken at whole trials (every ``N / points`` trials), each point's env-step
count the sum of the learner's own trial lengths up to it. The success measures are those
of ``metrics.py``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from twolink_ve._args import cli_positive
from twolink_ve.baselines import metrics, native
from twolink_ve.baselines.compare import QLEARNING, bodies
from twolink_ve.baselines.files import check_folder, write_file, write_json
from twolink_ve.baselines.provenance import command, provenance
from twolink_ve.baselines.report import censored_median
from twolink_ve.baselines.stats import mean_t_interval


def one(learner: dict, seed: int, trials: int, points: int) -> dict:
    ep, info = native.run(learner, seed, None, trials=trials)
    success, steps = ep.success, info["env_steps"]
    ninety_steps = metrics.steps_to_rate(ep, steps)
    checkpoints = sorted({max(1, round(trials * k / points)) for k in range(1, points + 1)})
    at = [ep.end_of(n - 1) for n in checkpoints]
    return {
        "seed": seed,
        "steps": steps,
        "wall_seconds": info["wall_seconds"],
        "success_first_1000": float(success[:1000].mean()),
        "success_1001_2000": float(success[1000:2000].mean()) if trials > 1000 else None,
        "success_last_1000": float(success[-1000:].mean()),
        "first_success_steps": metrics.first_success(ep, steps),
        "ninety_trial": None if ninety_steps is None else ep.count_by(ninety_steps),
        "ninety_steps": ninety_steps,
        "curve_trials": checkpoints,
        "curve_steps": at,
        "curve": [metrics.success_rate(ep, t) for t in at],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m twolink_ve.baselines.paper_scale")
    p.add_argument("--out", required=True, help="Markdown file; a .json beside it")
    p.add_argument("--trials", type=cli_positive, default=20_000)
    p.add_argument("--seeds", type=cli_positive, default=3)
    p.add_argument("--points", type=cli_positive, default=20)
    p.add_argument("--evolve-run", metavar="DIR")
    args = p.parse_args(argv)
    out = Path(args.out)
    try:
        check_folder(out.parent, "--out")
        runs = bodies(args.evolve_run)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out.parent.mkdir(parents=True, exist_ok=True)
    results = {}
    for b in runs:
        learner = b.native_learner("qlearning")
        results[b.name] = [one(learner, s, args.trials, args.points) for s in range(args.seeds)]
        print(f"{b.name}: done", file=sys.stderr)
    write_json(out.with_suffix(".json"), results)
    prov = provenance()
    v = prov["versions"]

    def ci(xs: list, digits: int = 2) -> str:
        m, h = mean_t_interval(xs)
        return "–" if np.isnan(m) else f"{m:.{digits}f} ± {h:.{digits}f}"

    def med(xs: list) -> str:
        m, k = censored_median(xs)
        return f"not reached ({k}/{len(xs)})" if m is None else f"{m:,.0f} ({k}/{len(xs)})"

    lines = [
        "# The paper's Q-learner at the paper's scale",
        "",
        f"Made by `{command()}` on {time.strftime('%Y-%m-%d')} (twolink-ve {v['twolink-ve']}, "
        f"git {prov['git_commit']}). Tabular Q-learning (native), α = {QLEARNING['alpha']}, "
        f"γ = {QLEARNING['gamma']}, ε = {QLEARNING['epsilon']}, all four variables in the "
        f"Table 4 bins, Table 8 actions, {args.trials:,} trials per run, seeds "
        f"0..{args.seeds - 1}; mean ± 95 % t interval over seeds; steps to first / 90 % "
        f"success: median over seeds (reached/seeds), success rate over the last "
        f"{metrics.WINDOW} trials as in the comparison.",
        "",
        "| body | env steps of the run (M) | success, trials 1–1 000 | trials 1 001–2 000 "
        "| last 1 000 trials | env steps to first success | env steps to 90 % success "
        "| trials to 90 % success |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, rs in results.items():
        lines.append(
            f"| {name} | {ci([r['steps'] / 1e6 for r in rs], 1)} | "
            f"{ci([r['success_first_1000'] for r in rs])} | "
            f"{ci([r['success_1001_2000'] for r in rs])} | "
            f"{ci([r['success_last_1000'] for r in rs])} | "
            f"{med([r['first_success_steps'] for r in rs])} | "
            f"{med([r['ninety_steps'] for r in rs])} | {med([r['ninety_trial'] for r in rs])} |"
        )
    lines += ["", f"Curves (success rate against env steps, per seed): `{out.stem}.json`.", ""]
    write_file(out, "\n".join(lines).encode())
    return 0


if __name__ == "__main__":
    sys.exit(main())
