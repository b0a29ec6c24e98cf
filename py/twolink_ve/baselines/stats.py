"""Interval estimates for a handful of runs per cell, as Agarwal et al. (NeurIPS 2021)
recommend for deep RL.

A *cell* is one learner on one body over several seeds; a *score* is one number per run (a
final success rate, a greedy-evaluation success). With five or ten runs a Student-t interval
of the mean is too wide to read and assumes a shape the scores do not have (they pile up at 0
and 1), so the report gives the interquartile mean (robust to one lucky or unlucky seed, yet
using more runs than the median) with stratified percentile bootstrap intervals (a body is a
stratum), the probability of improvement, performance profiles and IQM learning curves, each
defined at its function. Every bootstrap draws from one ``numpy.random.Generator`` (PCG64)
seeded by the caller, in a fixed order, so a report re-rendered from the same cells is
byte-identical.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence

import numpy as np

__all__ = [
    "REPS",
    "Interval",
    "bootstrap",
    "curve_iqm",
    "iqm",
    "mean_t_interval",
    "nan_iqm",
    "probability_of_improvement",
    "profile",
    "seeds_suffice",
]

REPS = 2000
"""Bootstrap replicates per interval."""

Interval = tuple[float, float, float]
"""(point estimate, lower, upper) of a 95 % interval; NaNs where there is no run."""

_NAN: Interval = (math.nan, math.nan, math.nan)


def iqm(scores: np.ndarray, axis: int = -1) -> np.ndarray:
    """The interquartile mean along ``axis``: ⌊n/4⌋ runs dropped at each end of the sorted
    scores, the mean of the rest (for n < 4, the plain mean)."""
    x = np.sort(np.asarray(scores, dtype=np.float64), axis=axis)
    n = x.shape[axis]
    k = n // 4
    return np.take(x, np.arange(k, n - k), axis=axis).mean(axis=axis)


def _strata(scores: Mapping[str, Sequence[float]]) -> list[np.ndarray]:
    return [np.asarray(v, dtype=np.float64) for _, v in sorted(scores.items()) if len(v)]


def bootstrap(
    scores: Mapping[str, Sequence[float]],
    statistic: Callable[[np.ndarray], np.ndarray] = iqm,
    *,
    rng: np.random.Generator,
    reps: int = REPS,
) -> Interval:
    """``statistic`` of all runs pooled over the strata (bodies), with its stratified
    percentile bootstrap 95 % interval: each replicate resamples the runs of every stratum
    with replacement, apart, and the interval is the 2.5th and 97.5th percentiles.

    ``statistic`` maps an array of shape ``(..., n)`` to the statistic along the last axis
    (``iqm`` or ``np.mean`` with ``axis=-1``); strata are visited in sorted order."""
    strata = _strata(scores)
    if not strata:
        return _NAN
    point, lo, hi = _resampled(strata, statistic, rng, reps)
    return float(point), float(lo), float(hi)


def _resampled(
    strata: list[np.ndarray], statistic: Callable, rng: np.random.Generator, reps: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    draws = [s[rng.integers(0, len(s), size=(reps, len(s)))] for s in strata]
    lo, hi = np.percentile(statistic(np.concatenate(draws, axis=1)), [2.5, 97.5], axis=0)
    return statistic(np.concatenate(strata)), lo, hi


def _poi(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    gt = (x[..., :, None] > y[..., None, :]).mean(axis=(-2, -1))
    eq = (x[..., :, None] == y[..., None, :]).mean(axis=(-2, -1))
    return gt + 0.5 * eq


def probability_of_improvement(
    x: Mapping[str, Sequence[float]],
    y: Mapping[str, Sequence[float]],
    *,
    rng: np.random.Generator,
    reps: int = REPS,
) -> Interval:
    """P(X > Y), the chance that a random run of X scores higher than a random run of Y, ties
    counting half (the Mann–Whitney statistic over the number of pairs), averaged over the
    bodies both learners ran on, with a stratified bootstrap interval (the runs of X and of Y
    resampled apart, body by body)."""
    bodies = sorted(b for b in x.keys() & y.keys() if len(x[b]) and len(y[b]))
    if not bodies:
        return _NAN
    point, samples = [], []
    for b in bodies:
        xb = np.asarray(x[b], dtype=np.float64)
        yb = np.asarray(y[b], dtype=np.float64)
        point.append(float(_poi(xb, yb)))
        xs = xb[rng.integers(0, len(xb), size=(reps, len(xb)))]
        ys = yb[rng.integers(0, len(yb), size=(reps, len(yb)))]
        samples.append(_poi(xs, ys))
    reps_stat = np.mean(samples, axis=0)
    lo, hi = np.percentile(reps_stat, [2.5, 97.5])
    return float(np.mean(point)), float(lo), float(hi)


def profile(
    scores: Mapping[str, Sequence[float]],
    taus: np.ndarray,
    *,
    rng: np.random.Generator,
    reps: int = REPS,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The performance profile: for each τ of ``taus`` the fraction of runs (pooled over the
    bodies) with a score above τ; returns (fraction, lower, upper) arrays, the band a
    stratified bootstrap 95 % interval."""
    taus = np.asarray(taus, dtype=np.float64)
    strata = _strata(scores)
    if not strata:
        nan = np.full(len(taus), math.nan)
        return nan, nan, nan
    return _resampled(strata, lambda a: (a[..., :, None] > taus).mean(axis=-2), rng, reps)


def nan_iqm(scores: np.ndarray) -> np.ndarray:
    """``iqm`` along the last axis over the values that are not NaN (NaN where none is)."""
    x = np.sort(np.asarray(scores, dtype=np.float64), axis=-1)  # NaNs sort last
    n = (~np.isnan(x)).sum(axis=-1, keepdims=True)
    k = n // 4
    p = np.arange(x.shape[-1])
    keep = (p >= k) & (p < n - k)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(keep, x, 0.0).sum(axis=-1) / keep.sum(axis=-1)


def curve_iqm(
    curves: np.ndarray, *, rng: np.random.Generator, reps: int = REPS
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """IQM over runs at each point of learning curves of shape ``(runs, points)``, with a
    bootstrap 95 % band; each replicate resamples whole curves, the same runs at every
    point. A run with no value at a point (NaN: no episode had ended) is left out there; a
    point no run has a value at is NaN."""
    c = np.asarray(curves, dtype=np.float64)
    runs, points = c.shape
    if runs == 0:
        nan = np.full(points, math.nan)
        return nan, nan, nan
    mid = nan_iqm(c.T)
    draws = c[rng.integers(0, runs, size=(reps, runs))]  # (reps, runs, points)
    stat = nan_iqm(np.swapaxes(draws, 1, 2))  # (reps, points)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a point no run has a value at
        lo, hi = np.nanpercentile(stat, [2.5, 97.5], axis=0)
    return mid, lo, hi


_T975 = (
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
    2.201, 2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
    2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
)  # fmt: skip
"""The 97.5th percentile of Student's t with 1, 2, … 30 degrees of freedom."""


def mean_t_interval(values: Sequence[float | None]) -> tuple[float, float]:
    """The mean and the half-width of its 95 % Student-t interval, None and NaN left out
    (half-width 0 for one value, NaNs for none; 1.96 beyond 30 degrees of freedom): for a
    few long runs summarised by a count, such as the paper-scale table's env steps."""
    x = np.asarray([v for v in values if v is not None and not math.isnan(v)], np.float64)
    if len(x) == 0:
        return math.nan, math.nan
    if len(x) == 1:
        return float(x[0]), 0.0
    t = _T975[len(x) - 2] if len(x) - 1 <= len(_T975) else 1.96
    return float(x.mean()), float(t * x.std(ddof=1) / math.sqrt(len(x)))


def seeds_suffice(interval: Interval, width: float = 0.2) -> bool:
    """Whether an interval on a 0–1 scale is narrow enough to read (at most ``width``)."""
    _, lo, hi = interval
    return not (math.isnan(lo) or math.isnan(hi)) and hi - lo <= width
