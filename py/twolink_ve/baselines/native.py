"""The paper's tabular Q-learner (native, Rust) on an env-step budget.

One native run per cell: ``twolink_ve.learn(budget=B)`` stops after exactly B env steps, as
SB3's ``learn(total_timesteps=B)`` does, and reports the outcome and length of every trial
that finished; a trial cut by the budget has no outcome, as an SB3 episode cut by
``total_timesteps`` is not in the Monitor. With ``greedy_every``, the learned table is tried
greedily (ε = 0, no learning) at the same env-step counts at which SB3's evaluation
callback tries its deterministic policy.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

import twolink_ve
from twolink_ve.baselines.metrics import Episodes

__all__ = ["run"]

#: The cap on finished trials: far above what any budget here fits.
MAX_TRIALS = 2**32 - 1


def run(
    learner: dict[str, Any],
    seed: int,
    budget: int | None,
    greedy_every: int | None = None,
    trials: int = MAX_TRIALS,
) -> tuple[Episodes, dict[str, Any]]:
    """The learner's episodes within ``budget`` env steps (None: ``trials`` whole trials)
    and the run's facts: trials, env steps used, wall time of the learning run (seconds),
    env steps/s and, with ``greedy_every``, the greedy evaluations (``env_steps``,
    ``success_rate``)."""
    t0 = time.perf_counter()
    r = twolink_ve.learn(
        **learner, trials=trials, seed=seed, budget=budget, greedy_every=greedy_every
    )
    wall = time.perf_counter() - t0
    outcomes = np.asarray(r["outcomes"])
    ends = np.cumsum(np.asarray(r["lengths"], dtype=np.int64))
    ep = Episodes.listed(ends, outcomes == 1)
    used = int(r["steps"])
    info: dict[str, Any] = {
        "trials": int(outcomes.size),
        "env_steps": used,
        "wall_seconds": wall,
        "env_steps_per_s": used / wall if wall > 0 else None,
        **{k: int(r[k]) for k in ("successes", "failures", "timeouts")},
    }
    if "greedy" in r:
        g = r["greedy"]
        info["evaluations"] = [
            {"env_steps": int(t), "success_rate": float(o == 1)}
            for t, o in zip(g["env_steps"], g["outcomes"], strict=True)
        ]
    return ep, info
