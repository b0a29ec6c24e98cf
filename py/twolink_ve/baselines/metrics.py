"""The success measures every learner of the study is scored by, defined once.

An *episode* is a trial of the paper: it ends in success (+100), failure (−100) or a
time-out (10 s). Episodes are counted in the order they end, on the axis of **env steps**
(simulation steps of 1 ms, summed over all sub-envs), whatever the learner.

* **success rate at env step t**: the fraction of the last ``WINDOW`` episodes that ended
  at or before t and ended in success (fewer if fewer have ended; undefined, ``None``, if
  none has);
* **env steps to first success**: the env-step count at which the first successful episode
  ended;
* **env steps to 90 % success**: the first env-step count at which at least ``WINDOW``
  episodes have ended and the success rate (as above) is ≥ 0.9.

These are *training* episodes: the learner's own behaviour while it learns (ε-greedy for
the tabular learner, the stochastic or noisy policy for SB3). SB3 runs additionally report
a greedy evaluation on a separate env (see ``train.py``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["WINDOW", "Episodes", "curve", "first_success", "steps_to_rate", "success_rate"]

WINDOW = 10
"""Episodes in the success-rate window."""


@dataclass
class Episodes:
    """Outcomes of episodes in the order they ended, with the env-step count at the end of
    each (``end_of(j)``) and the number ended by a given env-step count (``count_by(t)``)."""

    success: np.ndarray
    end_of: Callable[[int], int]
    count_by: Callable[[int], int]

    @classmethod
    def listed(cls, ends: np.ndarray, success: np.ndarray) -> Episodes:
        """Episodes whose end steps are all known (SB3 runs: from the Monitor)."""
        ends = np.asarray(ends, dtype=np.int64)
        return cls(
            np.asarray(success, dtype=bool),
            lambda j: int(ends[j]),
            lambda t: int(np.searchsorted(ends, t, side="right")),
        )


def success_rate(ep: Episodes, t: int, window: int = WINDOW) -> float | None:
    n = ep.count_by(t)
    return None if n == 0 else float(ep.success[max(0, n - window) : n].mean())


def curve(ep: Episodes, grid: np.ndarray, window: int = WINDOW) -> list[float | None]:
    return [success_rate(ep, int(t), window) for t in grid]


def first_success(ep: Episodes, budget: int) -> int | None:
    n = ep.count_by(budget)
    hits = np.flatnonzero(ep.success[:n])
    return ep.end_of(int(hits[0])) if len(hits) else None


def steps_to_rate(
    ep: Episodes, budget: int, rate: float = 0.9, window: int = WINDOW
) -> int | None:
    n = ep.count_by(budget)
    if n < window:
        return None
    s = np.concatenate([[0], np.cumsum(ep.success[:n], dtype=np.int64)])
    means = (s[window:] - s[:-window]) / window  # means[j] over episodes j .. j+window-1
    hits = np.flatnonzero(means >= rate - 1e-12)
    return ep.end_of(int(hits[0]) + window - 1) if len(hits) else None


def summary(ep: Episodes, budget: int, window: int = WINDOW) -> dict:
    n = ep.count_by(budget)
    return {
        "episodes": n,
        "successes": int(ep.success[:n].sum()),
        "success_rate": success_rate(ep, budget, window),
        "steps_to_first_success": first_success(ep, budget),
        "steps_to_90": steps_to_rate(ep, budget, 0.9, window),
    }
