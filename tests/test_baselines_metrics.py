"""The success measures (defined once for every learner) and the native learner on an
env-step budget, against runs of whole trials."""

from __future__ import annotations

import numpy as np
import pytest

import twolink_ve
from twolink_ve.baselines import metrics, native


def _episodes(ends: list[int], success: list[bool]) -> metrics.Episodes:
    return metrics.Episodes.listed(np.array(ends), np.array(success))


def test_success_rate_is_over_the_last_window_of_ended_episodes() -> None:
    ep = _episodes([10, 20, 30, 40], [False, True, True, False])
    assert metrics.success_rate(ep, 5) is None  # nothing has ended yet
    assert metrics.success_rate(ep, 20) == 0.5
    assert metrics.success_rate(ep, 39, window=2) == 1.0
    assert metrics.success_rate(ep, 40, window=2) == 0.5
    assert metrics.curve(ep, np.array([10, 40]), window=3) == [0.0, 2 / 3]


def test_first_success_and_steps_to_90_percent() -> None:
    success = [False] * 3 + [True] * 12
    ep = _episodes(list(range(100, 1600, 100)), success)
    assert metrics.first_success(ep, budget=1500) == 400
    assert metrics.first_success(ep, budget=399) is None
    # Window 10: episodes 3..12 (the 12th ends at 1 200) are the first 10 with 9 successes.
    assert metrics.steps_to_rate(ep, budget=1500, rate=0.9, window=10) == 1200
    assert metrics.steps_to_rate(ep, budget=1199, rate=0.9, window=10) is None
    # Fewer than a window of episodes never counts as 90 %.
    assert metrics.steps_to_rate(_episodes([5], [True]), budget=10, window=10) is None
    s = metrics.summary(ep, budget=1500, window=10)
    assert s["episodes"] == 15 and s["successes"] == 12 and s["success_rate"] == 1.0


def test_native_runs_are_prefixes_of_longer_runs() -> None:
    long = twolink_ve.learn(trials=40, seed=5)
    for n in (1, 7, 20):
        short = twolink_ve.learn(trials=n, seed=5)
        np.testing.assert_array_equal(short["outcomes"], long["outcomes"][:n])


def test_native_step_counts_match_trial_by_trial_runs() -> None:
    learner = {"observe": "all", "actions": "table8"}
    budget = 6000
    ep, info = native.run(learner, seed=2, budget=budget)
    steps = [twolink_ve.learn(**learner, trials=n, seed=2)["steps"] for n in range(1, 60)]
    n = sum(s <= budget for s in steps)
    assert info["trials"] == n and info["env_steps"] == budget
    assert [ep.end_of(j) for j in range(n)] == steps[:n]
    for t in (0, 34, 35, 1000, 4321, budget):
        assert ep.count_by(t) == sum(s <= t for s in steps[:n])


@pytest.mark.parametrize("budget", [1, 2_799, 2_800, 28_000])
def test_passive_evolved_body_on_a_budget(budget: int) -> None:
    ep, info = native.run(
        {"stiffness": (0.4, 0.5), "damping": (0.7, 0.8), "observe": "none", "actions": "none"},
        seed=0,
        budget=budget,
    )
    assert info["trials"] == budget // 2_800 and info["env_steps"] == budget
    assert metrics.steps_to_rate(ep, budget) == (28_000 if budget >= 28_000 else None)


def test_a_run_reports_the_length_of_every_trial() -> None:
    r = twolink_ve.learn(trials=60, seed=4)
    assert r["lengths"].dtype == np.uint32 and r["lengths"].shape == (60,)
    assert int(r["lengths"].sum()) == r["steps"]
    passive = twolink_ve.learn(genome="0007845", trials=5)
    np.testing.assert_array_equal(passive["lengths"], [2_800] * 5)


def test_greedy_evaluations_sit_where_sb3_puts_its_own() -> None:
    learner = {"observe": "all", "actions": "table8"}
    _, info = native.run(learner, seed=1, budget=50_000, greedy_every=20_000)
    assert [e["env_steps"] for e in info["evaluations"]] == [20_000, 40_000, 50_000]
    assert all(e["success_rate"] in (0.0, 1.0) for e in info["evaluations"])
    # The passive evolved body reaches the target alone: so does its greedy trial.
    body = {"stiffness": (0.4, 0.5), "damping": (0.7, 0.8), "observe": "none", "actions": "none"}
    _, info = native.run(body, seed=0, budget=5_000, greedy_every=5_000)
    assert info["evaluations"] == [{"env_steps": 5_000, "success_rate": 1.0}]


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"budget": 0}, "`budget` = 0: expected an integer from 1 to 18446744073709551615"),
        ({"budget": -5}, "`budget` = -5"),
        ({"budget": 2.5}, "`budget` = 2.5"),
        ({"budget": 10, "greedy_every": 0}, "`greedy_every` = 0"),
        ({"greedy_every": 10}, "greedy_every needs a budget"),
        ({"budget": 10, "record": True}, "record=True needs a trial count"),
    ],
)
def test_bad_budgets_are_refused_in_words(kwargs: dict, words: str) -> None:
    with pytest.raises(twolink_ve.TwoLinkError, match=words.replace("(", r"\(")):
        twolink_ve.learn(trials=10, **kwargs)
