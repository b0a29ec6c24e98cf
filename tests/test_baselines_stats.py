"""The report's statistics against direct computations: loops over runs and replicates
written the plain way, on small synthetic sets of scores."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twolink_ve.baselines import stats


def _iqm_direct(values: list[float]) -> float:
    x = sorted(values)
    k = len(x) // 4
    middle = x[k : len(x) - k]
    return sum(middle) / len(middle)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 7, 8, 10, 13])
def test_iqm_is_the_mean_of_the_middle_half(n: int) -> None:
    values = list(np.random.default_rng(n).random(n))
    assert stats.iqm(np.array(values)) == pytest.approx(_iqm_direct(values), abs=1e-15)
    # Outliers at both ends do not move it once four or more runs are there.
    if n >= 4:
        k = n // 4
        wild = sorted(values)
        wild[:k] = [-1e9] * k
        wild[n - k :] = [1e9] * k
        assert stats.iqm(np.array(wild)) == pytest.approx(_iqm_direct(values), abs=1e-12)


def test_nan_iqm_leaves_out_missing_runs() -> None:
    rows = np.array([[0.1, np.nan, 0.5, 0.3, 0.9], [np.nan] * 5, [1.0, 0.0, 0.5, 0.5, 0.2]])
    got = stats.nan_iqm(rows)
    assert got[0] == pytest.approx(_iqm_direct([0.1, 0.5, 0.3, 0.9]))
    assert math.isnan(got[1])
    assert got[2] == pytest.approx(_iqm_direct([1.0, 0.0, 0.5, 0.5, 0.2]))


SCORES = {
    "bare": [0.0, 0.1, 0.0, 0.3, 0.9],
    "evolved": [1.0, 1.0, 0.9, 1.0, 0.7, 0.8],
}


def _bootstrap_direct(scores: dict, statistic, seed: int, reps: int) -> tuple:
    """One replicate at a time, stratum by stratum in sorted order, as the doc says."""
    rng = np.random.default_rng(seed)
    strata = [np.array(scores[k]) for k in sorted(scores)]
    draws = [rng.integers(0, len(s), size=(reps, len(s))) for s in strata]
    values = []
    for r in range(reps):
        sample = [float(s[i]) for s, d in zip(strata, draws, strict=True) for i in d[r]]
        values.append(statistic(sample))
    pooled = [float(v) for s in strata for v in s]
    return statistic(pooled), np.percentile(values, 2.5), np.percentile(values, 97.5)


@pytest.mark.parametrize(
    ("statistic", "direct"),
    [(stats.iqm, _iqm_direct), (lambda a: np.mean(a, axis=-1), lambda v: sum(v) / len(v))],
)
def test_stratified_bootstrap_equals_a_direct_loop(statistic, direct) -> None:
    got = stats.bootstrap(SCORES, statistic, rng=np.random.default_rng(7), reps=300)
    want = _bootstrap_direct(SCORES, direct, seed=7, reps=300)
    assert got == pytest.approx(want, abs=1e-12)
    assert got[1] <= got[0] <= got[2]


def test_a_stratum_is_never_mixed_with_another() -> None:
    # Every replicate keeps five runs of the first body and one of the second: with one body
    # all zeros and the other all ones, the pooled mean is fixed at 1/6.
    point, lo, hi = stats.bootstrap(
        {"a": [0.0] * 5, "b": [1.0]},
        lambda a: np.mean(a, axis=-1),
        rng=np.random.default_rng(0),
        reps=200,
    )
    assert point == lo == hi == pytest.approx(1 / 6)


def test_bootstrap_is_seeded() -> None:
    a = stats.bootstrap(SCORES, rng=np.random.default_rng(3))
    b = stats.bootstrap(SCORES, rng=np.random.default_rng(3))
    c = stats.bootstrap(SCORES, rng=np.random.default_rng(4))
    assert a == b
    assert a != c


def _poi_direct(x: list[float], y: list[float]) -> float:
    wins = sum(1.0 if a > b else 0.5 if a == b else 0.0 for a in x for b in y)
    return wins / (len(x) * len(y))


def test_probability_of_improvement_counts_pairs_and_halves_ties() -> None:
    x = {"bare": [0.2, 0.5, 0.5], "evolved": [1.0, 1.0]}
    y = {"bare": [0.5, 0.1], "evolved": [1.0, 0.0, 1.0], "other": [0.3]}
    point, lo, hi = stats.probability_of_improvement(x, y, rng=np.random.default_rng(1))
    want = (_poi_direct(x["bare"], y["bare"]) + _poi_direct(x["evolved"], y["evolved"])) / 2
    assert point == pytest.approx(want)
    assert 0.0 <= lo <= point <= hi <= 1.0
    # Against itself: one half exactly, whatever the resampling.
    same = stats.probability_of_improvement(x, x, rng=np.random.default_rng(1))
    assert same[0] == 0.5


def test_probability_of_improvement_bootstrap_equals_a_direct_loop() -> None:
    x = {"bare": [0.2, 0.5, 0.9]}
    y = {"bare": [0.5, 0.1, 0.3, 0.3]}
    reps = 250
    got = stats.probability_of_improvement(x, y, rng=np.random.default_rng(9), reps=reps)
    rng = np.random.default_rng(9)
    xi = rng.integers(0, 3, size=(reps, 3))
    yi = rng.integers(0, 4, size=(reps, 4))
    values = [
        _poi_direct([x["bare"][i] for i in xi[r]], [y["bare"][j] for j in yi[r]])
        for r in range(reps)
    ]
    want = _poi_direct(x["bare"], y["bare"])
    assert got == pytest.approx((want, np.percentile(values, 2.5), np.percentile(values, 97.5)))


def test_profile_is_the_fraction_above_each_threshold() -> None:
    taus = np.array([0.0, 0.5, 0.95, 1.0])
    frac, lo, hi = stats.profile(SCORES, taus, rng=np.random.default_rng(2), reps=400)
    pooled = [v for k in sorted(SCORES) for v in SCORES[k]]
    want = [sum(v > t for v in pooled) / len(pooled) for t in taus]
    assert frac == pytest.approx(want)
    assert np.all(lo <= frac) and np.all(frac <= hi)
    assert frac[-1] == 0.0  # nothing is above a perfect score


def test_curve_iqm_resamples_whole_curves() -> None:
    curves = np.array(
        [
            [np.nan, 0.0, 0.2, 1.0],
            [np.nan, 0.5, 0.5, 0.5],
            [np.nan, np.nan, 0.9, 0.9],
            [np.nan, 0.1, 0.1, 0.8],
        ]
    )
    reps = 120
    mid, lo, hi = stats.curve_iqm(curves, rng=np.random.default_rng(5), reps=reps)
    assert math.isnan(mid[0]) and math.isnan(lo[0]) and math.isnan(hi[0])
    for j in range(1, 4):
        col = [v for v in curves[:, j] if not math.isnan(v)]
        assert mid[j] == pytest.approx(_iqm_direct(col))
    rng = np.random.default_rng(5)
    draws = rng.integers(0, 4, size=(reps, 4))
    for j in range(1, 4):
        values = []
        for r in range(reps):
            col = [curves[i, j] for i in draws[r] if not math.isnan(curves[i, j])]
            if col:
                values.append(_iqm_direct(col))
        assert (lo[j], hi[j]) == pytest.approx(
            (np.percentile(values, 2.5), np.percentile(values, 97.5))
        )


def test_empty_cells_give_nans_not_errors() -> None:
    rng = np.random.default_rng(0)
    assert all(math.isnan(v) for v in stats.bootstrap({}, rng=rng))
    assert all(math.isnan(v) for v in stats.probability_of_improvement({"a": [1.0]}, {}, rng=rng))
    frac, _, _ = stats.profile({}, np.array([0.5]), rng=rng)
    assert math.isnan(frac[0])


def test_seeds_suffice_reads_the_width() -> None:
    assert stats.seeds_suffice((0.5, 0.45, 0.6))
    assert not stats.seeds_suffice((0.5, 0.1, 0.9))
    assert not stats.seeds_suffice((math.nan, math.nan, math.nan))


def test_mean_t_interval_is_the_student_t_half_width() -> None:
    # 1, 2, 3: mean 2, sd 1, t(2 df) = 4.303.
    assert stats.mean_t_interval([1.0, 2.0, 3.0]) == pytest.approx((2.0, 4.303 / math.sqrt(3)))
    assert stats.mean_t_interval([5.0, None, math.nan]) == (5.0, 0.0)
    m, h = stats.mean_t_interval([])
    assert math.isnan(m) and math.isnan(h)
    x = np.arange(40, dtype=float)
    assert stats.mean_t_interval(x)[1] == pytest.approx(1.96 * x.std(ddof=1) / math.sqrt(40))
