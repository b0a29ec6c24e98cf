"""The Python env runs the trainers' physics: their recorded trajectories are reproduced
exactly, bit for bit."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import twolink_ve


def replay(env: gym.Env, taus: np.ndarray) -> np.ndarray:
    table = env.unwrapped.torque_table
    env.reset(seed=0)
    states = []
    for tau in taus:
        (a,) = np.flatnonzero((table == tau).all(axis=1))
        _, _, term, trunc, info = env.step(int(a))
        states.append(info["state"])
    assert term or trunc
    return np.array(states)


def test_evolved_body_matches_the_trainers_and_the_spec() -> None:
    report = twolink_ve.learn("0007845", trials=3, record=True)
    # Reference numbers (docs/MODEL.md): success at step 2 800 in every trial.
    assert report["successes"] == 3 and report["fitness"] == 300
    trial = report["last_trial"]
    assert trial["state"].shape == (2800, 4)
    env = gym.make("TwoLinkVE-v0", genome="0007845", obs_mode="index")
    states = replay(env, trial["tau"])
    np.testing.assert_array_equal(states, trial["state"])


@pytest.mark.parametrize("seed", [1, 2])
def test_learning_trajectory_is_reproduced(seed: int) -> None:
    report = twolink_ve.learn(trials=30, seed=seed, record=True)
    trial = report["last_trial"]
    assert report["successes"] + report["failures"] + report["timeouts"] == 30
    env = gym.make("TwoLinkVE-v0")
    np.testing.assert_array_equal(replay(env, trial["tau"]), trial["state"])


def test_learn_is_seeded_and_returns_plain_data() -> None:
    a = twolink_ve.learn(trials=20, seed=3)
    b = twolink_ve.learn(trials=20, seed=3)
    assert a["fitness"] == b["fitness"]
    np.testing.assert_array_equal(a["outcomes"], b["outcomes"])
    assert a["outcomes"].dtype == np.uint8 and a["last_trial"] is None
    assert a["fitness"] == 100 * (a["successes"] - a["failures"])


def test_evaluate_genome() -> None:
    r = twolink_ve.evaluate_genome("0000000", trials=2)
    # Reference numbers: the bare arm without torque never moves; every trial times out.
    assert r["fitness"] == 0 and r["timeouts"] == 2


def test_evaluate_genome_paper_best() -> None:
    r = twolink_ve.evaluate_genome("0007845", trials=20_000, record=True)
    # Reference numbers: F = 2 000 000, the maximum; one trial simulated (the exact short-cut).
    assert r["fitness"] == 2_000_000 and r["steps"] == 2800 and r["genome"] == "0007845"


def test_a_run_is_deterministic_on_any_threads_and_its_fitness_is_evaluate_genome() -> None:
    settings = {"seed": 4, "population": 6, "generations": 3, "trials": 15}
    seen: list[dict] = []
    a = twolink_ve.Evolution(**settings, threads=1)
    a.run(on_generation=seen.append)
    b = twolink_ve.Evolution(**settings, threads=2)
    b.run()
    assert [r["generation"] for r in seen] == [1, 2, 3]
    strip = [{k: v for k, v in r.items() if k != "seconds"} for r in a.history()]
    assert strip == [{k: v for k, v in r.items() if k != "seconds"} for r in b.history()]
    assert a.best() == b.best()
    # The GA's fitness of a genome is evaluate_genome's, the same code path.
    best = a.best()
    assert best is not None
    again = twolink_ve.evaluate_genome(best["genome"], run_seed=4, trials=15)
    assert again["fitness"] == best["fitness"]


def test_a_trial_count_too_large_to_keep_is_refused_not_an_abort() -> None:
    """Without a budget a run keeps every trial's outcome: more than 10⁷ trials would ask for
    gigabytes at once and abort the process. With a budget the count is only a ceiling."""
    with pytest.raises(twolink_ve.InvalidParameterError, match="from 1 to 10000000"):
        twolink_ve.learn(trials=2**32 - 1)
    r = twolink_ve.learn(trials=2**32 - 1, budget=50)
    assert r["steps"] == 50
