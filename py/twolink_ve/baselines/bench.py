"""Env steps/s of SB3 through :class:`NativeVecEnv` against SB3's ``DummyVecEnv``, side by
side in one process (machines are noisy: read the ratios).

``python -m twolink_ve.baselines.bench [--out FILE.md]`` measures, for each number of
sub-envs, (a) stepping alone with random actions and (b) SB3 training (PPO, A2C, DQN with
the package's hyperparameter files, torch on 1 thread), alternating the two
VecEnvs and keeping the best of ``--repeats`` runs.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from twolink_ve import ENV_ID
from twolink_ve.baselines import hyperparams as hp
from twolink_ve.baselines.provenance import command, provenance
from twolink_ve.baselines.train import make_agent, make_vec

KWARGS = {"obs_mode": "continuous"}


def step_rate(kind: str, n: int, steps: int) -> float:
    venv = make_vec(kind, n, KWARGS)
    venv.seed(0)
    venv.reset()
    rng = np.random.default_rng(0)
    actions = rng.integers(0, 9, size=(max(1, steps // n), n))
    t0 = time.perf_counter()
    for a in actions:
        venv.step(a)
    return len(actions) * n / (time.perf_counter() - t0)


def train_rate(kind: str, algo: str, n: int, steps: int) -> float:
    import torch

    torch.set_num_threads(1)
    model = make_agent(algo, hp.load(algo, ENV_ID), make_vec(kind, n, KWARGS), seed=0)
    t0 = time.perf_counter()
    model.learn(steps)
    return model.num_timesteps / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m twolink_ve.baselines.bench")
    p.add_argument("--out", help="write a Markdown table here")
    p.add_argument("--steps", type=int, default=200_000, help="env steps of the stepping test")
    p.add_argument("--train-steps", type=int, default=40_000, help="env steps per SB3 run")
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--n-envs", type=int, nargs="+", default=[1, 16])
    args = p.parse_args(argv)
    rows = []
    for n in args.n_envs:
        tests = [("step (random actions)", lambda k, n=n: step_rate(k, n, args.steps))] + [
            (f"{a.upper()} training", lambda k, a=a, n=n: train_rate(k, a, n, args.train_steps))
            for a in ("ppo", "a2c", "dqn")
        ]
        for name, f in tests:
            best = {"native": 0.0, "dummy": 0.0}
            for _ in range(args.repeats):
                for kind in ("native", "dummy"):
                    best[kind] = max(best[kind], f(kind))
            rows.append((n, name, best["native"], best["dummy"]))
            print(
                f"{n:>3} envs  {name:<22} native {best['native']:>12,.0f}  "
                f"dummy {best['dummy']:>10,.0f}  x{best['native'] / best['dummy']:.2f}",
                file=sys.stderr,
            )
    if args.out:
        prov = provenance()
        v, m = prov["versions"], prov["machine"]
        lines = [
            "# SB3 env steps/s: NativeVecEnv against DummyVecEnv",
            "",
            f"Made by `{command()}` on {time.strftime('%Y-%m-%d')}: {m['cpu']}, "
            f"{m['cores']} cores (shared with other jobs), torch {v['torch']} on 1 thread, "
            f"stable-baselines3 {v['stable-baselines3']}, gymnasium {v['gymnasium']}, "
            f"twolink-ve {v['twolink-ve']} (git {prov['git_commit']}). "
            f'`{ENV_ID}` with obs_mode="continuous" and the Table 8 actions; best of '
            f"{args.repeats} alternating runs; stepping: {args.steps:,} env steps; training: "
            f"{args.train_steps:,} env steps with the package's `<algo>.yml` "
            "(n_envs overridden by the column).",
            "",
            "| sub-envs | what | NativeVecEnv (env steps/s) | DummyVecEnv (env steps/s) | ratio |",
            "|---|---|---|---|---|",
            *(f"| {n} | {name} | {a:,.0f} | {b:,.0f} | {a / b:.2f} |" for n, name, a, b in rows),
            "",
        ]
        Path(args.out).write_text("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
