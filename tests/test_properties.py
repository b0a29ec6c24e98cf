"""Generated inputs against the contract and against the single env as the oracle.

Every constructor argument and every action either works or raises a ``TwoLinkError``; the
vector env equals N single envs step for step for every layout of its action array; a
pickle taken mid-episode continues exactly as the original. Example counts are bounded by a
profile (``TWOLINK_HYPOTHESIS=long`` runs more) so that the file stays short in CI.
"""

from __future__ import annotations

import os
import pickle
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import twolink_ve
from twolink_ve import InvalidActionError, TwoLinkError

settings.register_profile(
    "ci",
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "long", max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("TWOLINK_HYPOTHESIS", "ci"))

# -- Hostile values -------------------------------------------------------------------------

ODD_FLOATS = st.sampled_from(
    [0.0, -0.0, -1.0, 1e-308, 5e-324, 1e300, 1.7e308, float("nan"), float("inf"), -float("inf")]
)
ODD_THINGS = st.sampled_from(
    [None, "", "abc", True, [], (), {}, b"1", object(), 10**400, -(2**70)]
)
NUMBER = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(0.0, 2.0),
    ODD_FLOATS,
    st.integers(-3, 3),
    st.builds(np.float32, st.floats(-2, 2, width=32)),
    st.builds(np.int64, st.integers(-5, 5)),
)
PAIR = st.one_of(
    st.tuples(NUMBER, NUMBER),
    st.tuples(st.floats(0.0, 1.0), st.floats(0.0, 1.0)),
    st.lists(NUMBER, max_size=3),
    NUMBER,
    ODD_THINGS,
)


def choice_of(*valid: str) -> st.SearchStrategy[Any]:
    return st.one_of(st.sampled_from(valid), st.sampled_from(["", "RK4", "pixels", 3]), ODD_THINGS)


# Valid values keep every example short: at most 10 s of simulated time at dt >= 1e-4 s and
# a frame skip of at most 7.
VALID = {
    "stiffness": st.tuples(st.floats(0.0, 1.0), st.floats(0.0, 1.0)),
    "damping": st.tuples(st.floats(0.0, 1.0), st.floats(0.0, 1.0)),
    "observe": st.sampled_from(["all", "angles", "rates", "none"]),
    "obs_mode": st.sampled_from(["discrete", "index", "continuous"]),
    "actions": st.sampled_from(["table8", "table5", "none", "continuous"]),
    "integrator": st.sampled_from(["semi-implicit-euler", "euler", "rk4"]),
    "dt": st.floats(1e-4, 0.3),
    "max_time": st.floats(0.3, 10.0),
    "frame_skip": st.integers(1, 7),
    "start_noise": st.floats(0.0, 0.17),
    "render_size": st.tuples(st.integers(16, 64), st.integers(16, 64)),
    "render_mode": st.sampled_from([None, "rgb_array"]),
}
HOSTILE = {
    "stiffness": PAIR,
    "damping": PAIR,
    "genome": st.one_of(
        st.sampled_from(["0007845", "1111111", "0000000", "1,0,1,9,9,9,9", "0007a45"]),
        st.lists(st.integers(-1, 10), max_size=8),
        ODD_THINGS,
    ),
    "observe": choice_of("all", "angles", "rates", "none"),
    "obs_mode": choice_of("discrete", "index", "continuous"),
    "actions": choice_of("table8", "table5", "none", "continuous"),
    "integrator": choice_of("semi-implicit-euler", "euler", "rk4"),
    "dt": st.one_of(st.floats(1e-4, 0.3), st.floats(0.3, 1e6), ODD_FLOATS, ODD_THINGS),
    "max_time": st.one_of(st.floats(0.0, 10.0), ODD_FLOATS, ODD_THINGS),
    "frame_skip": st.one_of(st.integers(-1, 7), st.sampled_from([2**32, 2**64, 1.5, "2"])),
    "start_noise": st.one_of(st.floats(0.0, 0.3), ODD_FLOATS, ODD_THINGS),
    "render_size": st.one_of(
        st.tuples(st.integers(0, 5000), st.integers(0, 5000)), PAIR, ODD_THINGS
    ),
    "render_mode": st.sampled_from([None, "rgb_array", "ascii", 1]),
}
VALID_KWARGS = st.fixed_dictionaries({}, optional=VALID)


@st.composite
def kwargs_with_hostile_values(draw: st.DrawFn) -> dict[str, Any]:
    """Valid arguments with one to three of them replaced by hostile values."""
    kw = draw(VALID_KWARGS)
    for key in draw(st.lists(st.sampled_from(sorted(HOSTILE)), min_size=1, max_size=3)):
        kw[key] = draw(HOSTILE[key])
    return kw


KWARGS = kwargs_with_hostile_values()

ACTION = st.one_of(
    st.integers(-(2**65), 2**65),
    st.integers(-1, 101),
    NUMBER,
    ODD_THINGS,
    st.lists(NUMBER, max_size=3),
    st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
    st.builds(
        lambda shape, dtype, fill: np.full(shape, fill).astype(dtype),
        st.sampled_from([(), (1,), (2,), (3,), (2, 1), (1, 2), (2, 2)]),
        st.sampled_from([np.float64, np.float32, np.float16, np.int64, np.uint8, np.bool_]),
        st.sampled_from([0.0, 0.3, -2.0, 7.0, float("nan")]),
    ),
)


def exercise(env: Any, actions: list[Any]) -> None:
    """Reset, then step with each action; every observation lies in the declared space."""
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs), obs
    for a in actions:
        try:
            obs, _, term, trunc, _ = env.step(a)
        except InvalidActionError:
            continue
        assert env.observation_space.contains(obs), (obs, env.observation_space)
        if term or trunc:
            obs, _ = env.reset()


@given(KWARGS)
def test_every_single_env_argument_works_or_raises_a_two_link_error(
    kwargs: dict[str, Any],
) -> None:
    try:
        env = twolink_ve.TwoLinkVEEnv(**kwargs)
    except TwoLinkError:
        return
    exercise(env, [env.action_space.sample() for _ in range(3)])


@pytest.mark.filterwarnings("ignore:invalid value encountered in cast:RuntimeWarning")
@given(VALID_KWARGS, st.lists(ACTION, min_size=1, max_size=8))
def test_every_single_env_action_works_or_raises_a_two_link_error(
    kwargs: dict[str, Any], actions: list[Any]
) -> None:
    exercise(twolink_ve.TwoLinkVEEnv(**kwargs), actions)


VEC_ACTIONS = st.one_of(
    ACTION,
    st.builds(
        lambda n, w, dtype, fill, order: np.full((n, w), fill, dtype=dtype, order=order),
        st.integers(0, 4),
        st.integers(1, 3),
        st.sampled_from([np.float64, np.float32, np.int64, np.int8, np.bool_, np.complex64]),
        st.sampled_from([0, 1, 0.25, -3, float("nan")]),
        st.sampled_from(["C", "F"]),
    ),
    st.lists(st.lists(NUMBER, max_size=3), max_size=4),
    st.lists(st.integers(-2, 10), min_size=0, max_size=5),
)


def exercise_vec(envs: Any, actions: list[Any]) -> None:
    obs, _ = envs.reset(seed=0)
    assert envs.observation_space.contains(obs), obs
    for a in actions:
        try:
            obs, *_ = envs.step(a)
        except InvalidActionError:
            continue
        assert envs.observation_space.contains(obs), obs


@given(
    st.one_of(st.integers(1, 4), st.sampled_from([0, -1, 2**70, 1 << 25, 2.0, "3", None])),
    st.sampled_from([None, 1, 2, 0, -1, 257, 2**64, 1.5, "2"]),
    st.one_of(KWARGS, VALID_KWARGS),
)
def test_every_vector_env_argument_works_or_raises_a_two_link_error(
    num_envs: Any, threads: Any, kwargs: dict[str, Any]
) -> None:
    kwargs.pop("render_mode", None)
    try:
        envs = twolink_ve.TwoLinkVEVectorEnv(num_envs, threads=threads, **kwargs)
    except TwoLinkError:
        return
    exercise_vec(envs, [envs.action_space.sample() for _ in range(3)])


@pytest.mark.filterwarnings("ignore:invalid value encountered in cast:RuntimeWarning")
@given(st.integers(1, 4), VALID_KWARGS, st.lists(VEC_ACTIONS, min_size=1, max_size=8))
def test_every_vector_env_action_works_or_raises_a_two_link_error(
    num_envs: int, kwargs: dict[str, Any], actions: list[Any]
) -> None:
    kwargs.pop("render_mode", None)
    exercise_vec(twolink_ve.TwoLinkVEVectorEnv(num_envs, threads=1, **kwargs), actions)


# -- The vector env against N single envs ----------------------------------------------------


def layout(a: np.ndarray, how: str) -> np.ndarray:
    """The same values in another memory layout."""
    if how == "fortran":
        return np.asfortranarray(a)
    if how == "strided":
        return np.repeat(a, 2, axis=0)[::2]
    if how == "transposed":
        return np.ascontiguousarray(a.T).T
    return np.ascontiguousarray(a)


@given(
    n=st.integers(1, 5),
    continuous=st.booleans(),
    obs_mode=st.sampled_from(["discrete", "index", "continuous"]),
    integrator=st.sampled_from(["semi-implicit-euler", "rk4"]),
    frame_skip=st.integers(1, 3),
    how=st.sampled_from(["c", "fortran", "strided", "transposed"]),
    dtype=st.sampled_from([np.float64, np.float32]),
    seed=st.integers(0, 2**32),
    data=st.data(),
)
def test_the_vector_env_equals_single_envs_for_every_action_layout(
    n: int,
    continuous: bool,
    obs_mode: str,
    integrator: str,
    frame_skip: int,
    how: str,
    dtype: type,
    seed: int,
    data: st.DataObject,
) -> None:
    rng = np.random.default_rng(seed)
    k = rng.uniform(0, 0.9, size=(n, 2))
    c = rng.uniform(0, 0.9, size=(n, 2))
    common = {
        "obs_mode": obs_mode,
        "actions": "continuous" if continuous else "table8",
        "integrator": integrator,
        "frame_skip": frame_skip,
        "start_noise": 0.1,
        "max_time": 0.08,
    }
    envs = twolink_ve.TwoLinkVEVectorEnv(n, stiffness=k, damping=c, **common)
    singles = [
        twolink_ve.TwoLinkVEEnv(stiffness=tuple(k[i]), damping=tuple(c[i]), **common)
        for i in range(n)
    ]
    vobs, _ = envs.reset(seed=seed)
    np.testing.assert_array_equal(vobs, [e.reset(seed=seed + i)[0] for i, e in enumerate(singles)])
    autoreset = [False] * n
    for _ in range(data.draw(st.integers(1, 60), label="steps")):
        if continuous:
            act = rng.uniform(-0.7, 0.7, size=(n, 2)).astype(dtype)
        else:
            act = rng.integers(0, 9, size=n)
        vobs, vrew, vterm, vtrunc, _ = envs.step(layout(act, how))
        states = envs.states()
        for i, e in enumerate(singles):
            if autoreset[i]:
                o, info = e.reset()
                r, te, tr = 0.0, False, False
                autoreset[i] = False
            else:
                o, r, te, tr, info = e.step(act[i])
                autoreset[i] = te or tr
            np.testing.assert_array_equal(vobs[i], o)
            assert (vrew[i], vterm[i], vtrunc[i]) == (r, te, tr)
            np.testing.assert_array_equal(states[i], info["state"])


# -- Pickling --------------------------------------------------------------------------------


@given(
    kwargs=st.fixed_dictionaries(
        {
            "obs_mode": st.sampled_from(["discrete", "index", "continuous"]),
            "actions": st.sampled_from(["table8", "table5", "none", "continuous"]),
            "integrator": st.sampled_from(["semi-implicit-euler", "rk4"]),
            "start_noise": st.floats(0.0, 0.15),
            "max_time": st.floats(0.01, 0.2),
            "frame_skip": st.integers(1, 4),
            "stiffness": st.tuples(st.floats(0, 0.9), st.floats(0, 0.9)),
            "damping": st.tuples(st.floats(0, 0.9), st.floats(0, 0.9)),
        }
    ),
    seed=st.integers(0, 2**63),
    before=st.integers(0, 80),
    after=st.integers(1, 80),
    how=st.sampled_from(["pickle", "deepcopy"]),
)
def test_a_pickle_mid_episode_continues_identically(
    kwargs: dict[str, Any], seed: int, before: int, after: int, how: str
) -> None:
    import copy

    env = gym.make("TwoLinkVE-v0", max_episode_steps=None, **kwargs).unwrapped
    env.reset(seed=seed)
    env.action_space.seed(seed)
    plan = [env.action_space.sample() for _ in range(before + after)]

    def run(e: Any, actions: list[Any]) -> list[Any]:
        out = []
        for a in actions:
            try:
                obs, r, te, tr, info = e.step(a)
            except gym.error.ResetNeeded:
                out.append("reset needed")
                obs, info = e.reset()
                out.append((np.asarray(obs).tolist(), info["state"].tolist()))
                continue
            out.append((np.asarray(obs).tolist(), r, te, tr, info["state"].tolist()))
        return out

    run(env, plan[:before])
    twin = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    assert run(twin, plan[before:]) == run(env, plan[before:])


def test_the_profile_bounds_the_example_count() -> None:
    if os.environ.get("TWOLINK_HYPOTHESIS", "ci") == "ci":
        assert settings().max_examples <= 40
    else:
        pytest.skip("a longer profile was asked for")
