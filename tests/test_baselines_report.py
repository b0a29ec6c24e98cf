"""The report's headline at equal arm time against a direct reading of synthetic cells: the
IQM over seeds of the rolling success rate, point by point, at the arm time the evolved
bodies were given, and the first arm time it reaches 90 %."""

from __future__ import annotations

import numpy as np
import pytest

from twolink_ve.baselines import report

SETTINGS = {
    "learners": ["qlearning", "ppo", "passive"],
    "rows": ["qlearning", "ppo-fs10", "passive"],
    "bodies": [{"name": "bare"}, {"name": "evolved"}],
    "evolved_arm_time": 400.0,
}


def _cell(body: str, learner: str, seed: int, curve: list[float], dt: float, budget: int):
    steps = [budget * (i + 1) // len(curve) for i in range(len(curve))]
    return {
        "body": body,
        "learner": learner,
        "seed": seed,
        "curve": curve,
        "curve_steps": steps,
        "control_dt": dt,
        "success_rate": curve[-1],
        "eval_success_rate": curve[-1],
        "steps_to_first_success": None,
        "steps_to_90": None,
        "episodes": 10,
        "env_steps": budget,
        "wall_seconds": 1.0,
        "env_steps_per_s": float(budget),
    }


def _iqm(values: list[float]) -> float:
    x = sorted(values)
    k = len(x) // 4
    return float(np.mean(x[k : len(x) - k]))


def _cells() -> tuple[list[dict], dict[str, list[list[float]]]]:
    rng = np.random.default_rng(7)
    curves = {
        # Ten points over 2 000 s at 1 ms: one every 200 s.
        "qlearning": [sorted(rng.random(10)) for _ in range(5)],
        # Ten points over 1 000 s at 10 ms (100 000 env steps): one every 100 s.
        "ppo-fs10": [list(rng.random(10) * 0.5) for _ in range(5)],
    }
    cells = [
        _cell("bare", "qlearning", s, c, 0.001, 2_000_000)
        for s, c in enumerate(curves["qlearning"])
    ]
    cells += [
        _cell("bare", "ppo-fs10", s, c, 0.01, 100_000) for s, c in enumerate(curves["ppo-fs10"])
    ]
    cells.append(_cell("evolved", "passive", 0, [1.0] * 10, 0.001, 400_000))
    return cells, curves


def test_success_at_equal_arm_time_is_the_iqm_of_the_seeds_at_that_point() -> None:
    cells, curves = _cells()
    agg = report.aggregate(cells)
    # 400 s is point 2 (index 1) at 200 s a point, point 4 (index 3) at 100 s a point.
    assert report.success_at(agg["bare", "qlearning"], 400.0) == pytest.approx(
        _iqm([c[1] for c in curves["qlearning"]])
    )
    assert report.success_at(agg["bare", "ppo-fs10"], 400.0) == pytest.approx(
        _iqm([c[3] for c in curves["ppo-fs10"]])
    )
    # Between points, the last point within the time; before the first, nothing.
    assert report.success_at(agg["bare", "qlearning"], 599.0) == report.success_at(
        agg["bare", "qlearning"], 400.0
    )
    assert np.isnan(report.success_at(agg["bare", "qlearning"], 199.0))


def test_arm_time_to_ninety_percent_is_the_first_point_of_the_iqm_curve_there() -> None:
    cells, curves = _cells()
    agg = report.aggregate(cells)
    iqm = [_iqm([c[i] for c in curves["qlearning"]]) for i in range(10)]
    first = next((i for i, v in enumerate(iqm) if v >= 0.9), None)
    expected = None if first is None else 200.0 * (first + 1)
    assert report.arm_time_to(agg["bare", "qlearning"], 0.9) == expected
    # The PPO curves never pass 0.5.
    assert report.arm_time_to(agg["bare", "ppo-fs10"], 0.9) is None
    assert report.arm_time_to(agg["bare", "ppo-fs10"], 0.0) == 100.0


def test_the_headline_states_both_at_equal_arm_time() -> None:
    cells, curves = _cells()
    agg = report.aggregate(cells)
    text = "\n".join(report.headline(agg, SETTINGS))
    at = {
        "qlearning": _iqm([c[1] for c in curves["qlearning"]]),
        "ppo-fs10": _iqm([c[3] for c in curves["ppo-fs10"]]),
    }
    best = max(at, key=lambda x: (at[x], x))
    assert f"the best learner on the bare arm, {report.label(best)}" in text
    assert f"IQM success rate of {at[best]:.2f}: no learner on the bare arm matches them" in text
    assert "PPO, 10 ms control step not within its 1,000 s" in text
    assert "The `evolved` body alone, with no torque and no learning, succeeds in 1.00" in text


def _duel_cells(q: list[float], ppo: list[float]) -> list[dict]:
    cells = [_cell("bare", "qlearning", s, [v] * 10, 0.001, 2_000_000) for s, v in enumerate(q)]
    cells += [_cell("bare", "ppo-fs10", s, [v] * 10, 0.01, 100_000) for s, v in enumerate(ppo)]
    return cells


def test_the_headline_pair_is_decided_by_its_interval_of_improvement() -> None:
    # Every tabular run above every deep run: P = 1, the interval above 0.5.
    agg = report.aggregate(_duel_cells([0.9, 0.8, 1.0, 0.95, 0.85], [0.1, 0.0, 0.2, 0.05, 0.3]))
    deep, q, d, poi = report.tabular_against_deep(agg, SETTINGS)
    assert deep == "ppo-fs10" and (q["n"], d["n"]) == (5, 5)
    assert poi == (1.0, 1.0, 1.0)
    assert "the tabular learner is ahead" in "\n".join(report.headline(agg, SETTINGS))
    assert report._duel_seeds(agg, SETTINGS)[1].endswith("(the interval lies above 0.5).")

    # Overlapping runs: P is the share of pairs won (ties count half), and undecided.
    qs, ps = [0.2, 0.9, 0.5, 0.7, 0.1, 0.6], [0.3, 0.8, 0.4, 0.6, 0.0]
    agg = report.aggregate(_duel_cells(qs, ps))
    _, _, _, poi = report.tabular_against_deep(agg, SETTINGS)
    direct = np.mean([(x > y) + 0.5 * (x == y) for x in qs for y in ps])
    assert poi[0] == pytest.approx(direct) and poi[1] < 0.5 < poi[2]
    text = report._duel_seeds(agg, SETTINGS)[1]
    assert "over 6 and 5 seeds" in text and "not decided (the interval holds 0.5)" in text
    need = report.seeds_to_decide(poi, 5)
    assert f"at about {need:,.0f} seeds per learner" in text
    # The 1/√n extrapolation: at `need` seeds the half-width equals the gap to 0.5.
    half = poi[0] - poi[1] if poi[0] > 0.5 else poi[2] - poi[0]
    assert half * (5 / need) ** 0.5 == pytest.approx(abs(poi[0] - 0.5))
    assert report.seeds_to_decide((0.5, 0.2, 0.8), 5) == float("inf")
