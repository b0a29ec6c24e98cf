"""The paper's tabular Q-learner (native, Rust) on an env-step budget.

The learner runs whole trials; a budget of B env steps gives it as many trials as fit
(the trials run while their steps add up to at most B). ``twolink_ve.learn`` reports the
outcome of every trial and the total steps of the run, not the steps of each trial, so the
env-step count at the end of trial n is read as the total steps of a learning run of n
trials with the same seed: a run of n trials is exactly the first n trials of a longer run
(one seeded generator, consumed trial by trial; checked at run time against the full run).
Counts are found by bisection on n, each probe a native run, so every number is exact.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

import twolink_ve
from twolink_ve.baselines.metrics import Episodes

__all__ = ["NativeRun", "run"]


class NativeRun:
    """Learning runs of one learner and seed, with the total steps of n trials cached."""

    def __init__(self, learner: dict[str, Any], seed: int) -> None:
        self.learner = dict(learner)
        self.seed = int(seed)
        self._steps: dict[int, int] = {0: 0}
        self.probes = 0

    def learn(self, trials: int) -> dict[str, Any]:
        r = twolink_ve.learn(**self.learner, trials=trials, seed=self.seed)
        self._steps[trials] = int(r["steps"])
        self.probes += 1
        return r

    def steps(self, trials: int) -> int:
        if trials not in self._steps:
            self.learn(trials)
        return self._steps[trials]

    def count_by(self, t: int) -> int:
        """The number of trials whose steps add up to at most ``t``."""
        below = [n for n, s in self._steps.items() if s <= t]
        above = [n for n, s in self._steps.items() if s > t]
        lo = max(below)
        if above:
            hi = min(above)
        else:
            hi = max(lo, 1) * 2
            while self.steps(hi) <= t:
                lo, hi = hi, hi * 2
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if self.steps(mid) <= t:
                lo = mid
            else:
                hi = mid
        return lo


def run(learner: dict[str, Any], seed: int, budget: int) -> tuple[Episodes, dict[str, Any]]:
    """The learner's episodes within ``budget`` env steps and the run's facts: trials,
    env steps used, wall time of the learning run itself (seconds) and env steps/s."""
    nr = NativeRun(learner, seed)
    # A trial lasts at most max_time / dt steps, so this many always fit.
    longest = round(learner.get("max_time", 10.0) / learner.get("dt", 0.001))
    start = max(1, budget // max(1, longest))
    nr.steps(start)
    n = nr.count_by(budget)
    t0 = time.perf_counter()
    full = nr.learn(max(n, 1))
    wall = time.perf_counter() - t0
    outcomes = np.asarray(full["outcomes"])[:n]
    success = outcomes == 1

    def end_of(j: int) -> int:
        return nr.steps(j + 1)

    def count_by(t: int) -> int:
        return min(nr.count_by(t), n)

    ep = Episodes(success, end_of, count_by)
    # The prefix property the step counts rest on, checked on one shorter run.
    if n >= 2:
        half = twolink_ve.learn(**learner, trials=n // 2, seed=seed)
        if not np.array_equal(np.asarray(half["outcomes"]), outcomes[: n // 2]):
            raise twolink_ve.InternalError(
                "native learning runs are not prefixes of longer runs with the same seed; "
                "env-step counts per trial cannot be derived"
            )
    used = nr.steps(n)
    info = {
        "trials": n,
        "env_steps": used,
        "wall_seconds": wall,
        "env_steps_per_s": used / wall if wall > 0 else None,
        "successes": int(success.sum()),
        "failures": int((outcomes == 2).sum()),
        "timeouts": int((outcomes == 0).sum()),
    }
    return ep, info
