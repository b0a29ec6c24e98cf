"""Every step's observation, info dict and info["state"] are new objects: what a caller
keeps never changes, and what it changed and let go of never comes back."""

from __future__ import annotations

import gc
import weakref

import numpy as np
import pytest

import twolink_ve

ARRAY_OBS = ("discrete", "continuous")


def make(obs_mode: str) -> twolink_ve.TwoLinkVEEnv:
    env = twolink_ve.TwoLinkVEEnv(obs_mode=obs_mode, actions="table8", start_noise=0.05)
    env.reset(seed=3)
    return env


def snapshot(result: tuple) -> tuple:
    obs, reward, terminated, truncated, info = result
    return (
        np.array(obs, copy=True),
        reward,
        terminated,
        truncated,
        {"state": info["state"].copy(), "time": info["time"], "outcome": info["outcome"]},
    )


def same(a: tuple, b: tuple) -> bool:
    return (
        np.array_equal(a[0], b[0])
        and a[0].dtype == b[0].dtype
        and a[1:4] == b[1:4]
        and np.array_equal(a[4]["state"], b[4]["state"])
        and a[4]["time"] == b[4]["time"]
        and a[4]["outcome"] == b[4]["outcome"]
    )


def actions(n: int) -> list[int]:
    return [int(a) for a in np.random.default_rng(1).integers(0, 9, n)]


@pytest.mark.parametrize("obs_mode", ARRAY_OBS)
def test_kept_results_never_change(obs_mode: str) -> None:
    env = make(obs_mode)
    kept, copies = [], []
    for a in actions(300):
        r = env.step(a)
        kept.append(r)
        copies.append(snapshot(r))
        if r[2] or r[3]:
            env.reset()
    assert all(same(snapshot(r), c) for r, c in zip(kept, copies, strict=True))
    objects = [id(x) for r in kept for x in (r[0], r[4], r[4]["state"])]
    assert len(set(objects)) == len(objects)


@pytest.mark.parametrize("obs_mode", ARRAY_OBS)
@pytest.mark.parametrize("hold", [0, 1, 2])
def test_results_let_go_of_are_right(obs_mode: str, hold: int) -> None:
    # The same trajectory, once keeping every result and once letting go of each after
    # `hold` further steps, as a caller that lets go of them does.
    keeping, dropping = make(obs_mode), make(obs_mode)
    recent: list[tuple] = []
    for a in actions(400):
        expected = snapshot(keeping.step(a))
        r = dropping.step(a)
        assert same(snapshot(r), expected)
        assert r[0].flags.writeable and r[0].flags.owndata and r[0].base is None
        assert r[4]["state"].dtype == np.float64 and r[4]["state"].shape == (4,)
        assert list(r[4]) == ["state", "time", "outcome"]
        recent.append(r)
        del r
        recent = recent[len(recent) - hold :] if hold else []
        if expected[2] or expected[3]:
            assert same_reset(keeping.reset(), dropping.reset())


def same_reset(a: tuple, b: tuple) -> bool:
    return np.array_equal(a[0], b[0]) and np.array_equal(a[1]["state"], b[1]["state"])


def _set_shape(a: np.ndarray, shape: tuple[int, ...]) -> None:
    """Reshapes `a` in place, as a user may (NumPy 2.5 deprecates it; a NumPy that no longer
    allows it leaves nothing to test)."""
    import contextlib
    import warnings

    with warnings.catch_warnings(), contextlib.suppress(AttributeError):
        warnings.simplefilter("ignore", DeprecationWarning)
        a.shape = shape


@pytest.mark.parametrize("obs_mode", ARRAY_OBS)
def test_changed_results_let_go_of_do_not_come_back(obs_mode: str) -> None:
    env = make(obs_mode)
    changes = [
        lambda r: _set_shape(r[0], (r[0].size, 1)),
        lambda r: r[0].setflags(write=False),
        lambda r: r[4].__setitem__("extra", 1),
        lambda r: r[4].__setitem__("state", [0.0]),
        lambda r: r[4].pop("time"),
        lambda r: (r[4].pop("state"), r[4].__setitem__("state", np.zeros(4))),
        lambda r: r[4]["state"].setflags(write=False),
        lambda r: _set_shape(r[4]["state"], (2, 2)),
        lambda r: r[4].__setitem__("time", "late"),
    ]
    for change in changes:
        for _ in range(3):
            r = env.step(0)
            change(r)
            del r
        for _ in range(4):
            obs, _, _, _, info = env.step(0)
            assert obs.shape == (4,) and obs.flags.writeable
            assert list(info) == ["state", "time", "outcome"]
            assert isinstance(info["time"], float)
            state = info["state"]
            assert isinstance(state, np.ndarray) and state.shape == (4,)
            assert state.flags.writeable and state.dtype == np.float64
            np.testing.assert_array_equal(state, env.state)
            del obs, info, state
        env.reset()


@pytest.mark.parametrize("obs_mode", ARRAY_OBS)
def test_views_keep_their_values(obs_mode: str) -> None:
    env = make(obs_mode)
    r = env.step(0)
    view, state_view = r[0][:2], r[4]["state"][1:]
    values, state_values = view.copy(), state_view.copy()
    del r
    for _ in range(5):
        env.step(4)
    np.testing.assert_array_equal(view, values)
    np.testing.assert_array_equal(state_view, state_values)


@pytest.mark.parametrize("obs_mode", ARRAY_OBS)
def test_weakly_referenced_obs_is_not_reused(obs_mode: str) -> None:
    env = make(obs_mode)
    obs_ref = weakref.ref(env.step(0)[0])
    for _ in range(5):
        r = env.step(4)
        assert r[0] is not obs_ref()
        del r
    gc.collect()
    assert obs_ref() is None
