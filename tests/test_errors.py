"""Bad input raises one documented family of exceptions, never a crash."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import twolink_ve
from twolink_ve import (
    InvalidActionError,
    InvalidGenomeError,
    InvalidParameterError,
    InvalidStateError,
    TwoLinkError,
)


def test_hierarchy() -> None:
    for cls in (InvalidParameterError, InvalidActionError, InvalidStateError, InvalidGenomeError):
        assert issubclass(cls, TwoLinkError) and issubclass(cls, ValueError)
    assert issubclass(InvalidGenomeError, InvalidParameterError)
    assert issubclass(twolink_ve.InternalError, RuntimeError)
    assert TwoLinkError.__module__ == "twolink_ve"


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"stiffness": (-1.0, 0.0)}, r"k1.*-1.*>= 0"),
        ({"damping": (0.0, float("nan"))}, r"c2.*NaN.*>= 0"),
        ({"stiffness": 3.0}, r"stiffness.*two numbers"),
        ({"stiffness": ("a", 1)}, r"stiffness\[0\]"),
        ({"obs_mode": "pixels"}, r"obs_mode 'pixels'.*'discrete'"),
        ({"actions": "table9"}, r"actions 'table9'.*'table8'"),
        ({"observe": "q"}, r"observe 'q'.*'angles'"),
        ({"integrator": "leapfrog"}, r"integrator 'leapfrog'.*'rk4'"),
        ({"dt": 0.0}, r"dt.*> 0"),
        ({"dt": "fast"}, r"dt.*number"),
        ({"frame_skip": 0}, r"frame_skip.*1\.\."),
        ({"frame_skip": 2.5}, r"frame_skip"),
        ({"start_noise": -0.1}, r"start_noise.*>= 0"),
        ({"max_time": 0.0}, r"max_time"),
        ({"render_mode": "ascii"}, r"render_mode 'ascii'"),
        ({"render_size": (8, 8)}, r"render_size\[0\].*16"),
        ({"genome": "000784"}, r"6 genes.*expected 7"),
        ({"genome": "0007845", "stiffness": (0.1, 0.1)}, r"genome.*stiffness"),
    ],
)
def test_bad_arguments(kwargs: dict, match: str) -> None:
    with pytest.raises(InvalidParameterError, match=match):
        gym.make("TwoLinkVE-v0", **kwargs)


@pytest.mark.parametrize(
    ("genome", "match"),
    [
        ("0007a45", r"gene 5.*not an integer"),
        ("2007845", r"gene 1 = 2.*0..=1"),
        ([0, 0, 0, 7, 8, 4, 10], r"gene 7 = 10"),
        (3.5, r"invalid genome"),
    ],
)
def test_bad_genomes(genome: object, match: str) -> None:
    with pytest.raises(InvalidGenomeError, match=match):
        gym.make("TwoLinkVE-v0", genome=genome)


@pytest.mark.parametrize(
    ("actions", "bad"),
    [
        ("table8", 9),
        ("table8", -1),
        ("table8", 2.0),
        ("table8", "1"),
        ("table8", None),
        ("table8", np.array([1, 2])),
        ("table5", 100),
        ("none", 1),
        ("continuous", [0.1]),
        ("continuous", [0.1, float("nan")]),
        ("continuous", np.array([np.inf, 0.0], dtype=np.float32)),
        ("continuous", "ab"),
        ("continuous", np.zeros(3)),
    ],
)
def test_bad_actions(actions: str, bad: object) -> None:
    env = twolink_ve.TwoLinkVEEnv(actions=actions)
    env.reset(seed=0)
    with pytest.raises(InvalidActionError):
        env.step(bad)


def test_out_of_range_torques_are_clipped() -> None:
    a = twolink_ve.TwoLinkVEEnv(actions="continuous")
    b = twolink_ve.TwoLinkVEEnv(actions="continuous")
    a.reset(seed=0)
    b.reset(seed=0)
    assert np.array_equal(a.step([3.0, -7.0])[4]["state"], b.step([0.5, -0.5])[4]["state"])


@pytest.mark.parametrize(
    "state", [[0.0, 0.0, 0.0], [0.0, np.nan, 0.0, 0.0], [0.0, 0.8, 0.0, 0.0], "abcd"]
)
def test_bad_init_state(state: object) -> None:
    env = gym.make("TwoLinkVE-v0")
    with pytest.raises((InvalidStateError, InvalidParameterError)):
        env.reset(seed=0, options={"init_state": state})


def test_unknown_reset_option() -> None:
    with pytest.raises(InvalidParameterError, match="init_state"):
        gym.make("TwoLinkVE-v0").reset(options={"start": 1})


def test_step_before_reset_follows_gymnasium() -> None:
    with pytest.raises(gym.error.ResetNeeded):
        gym.make("TwoLinkVE-v0").step(0)
    with pytest.raises(gym.error.ResetNeeded):
        twolink_ve.TwoLinkVEEnv().step(0)
    envs = gym.make_vec("TwoLinkVE-v0", 2, vectorization_mode="vector_entry_point")
    with pytest.raises(gym.error.ResetNeeded):
        envs.step([0, 0])


def test_vector_bad_input() -> None:
    def make(n: int = 3, **kw: object) -> gym.vector.VectorEnv:
        return gym.make_vec("TwoLinkVE-v0", n, vectorization_mode="vector_entry_point", **kw)

    with pytest.raises(InvalidParameterError, match="num_envs"):
        make(0)
    with pytest.raises(InvalidParameterError, match=r"stiffness.*\(3, 2\)"):
        make(stiffness=np.zeros((2, 2)))
    with pytest.raises(InvalidParameterError, match="k2"):
        make(stiffness=[[0, 0], [0, -1], [0, 0]])
    envs = make()
    envs.reset(seed=0)
    with pytest.raises(InvalidActionError, match="sub-env 1"):
        envs.step([0, 9, 0])
    with pytest.raises(InvalidActionError):
        envs.step([0, 1])
    with pytest.raises(InvalidActionError):
        envs.step(np.array([0.5, 1.0, 2.0]))
    cont = make(actions="continuous")
    cont.reset(seed=0)
    with pytest.raises(InvalidActionError, match="sub-env 2"):
        cont.step(np.array([[0, 0], [0, 0], [np.nan, 0]]))
    with pytest.raises(InvalidActionError):
        cont.step(np.zeros((3, 3)))
    with pytest.raises(InvalidParameterError):
        envs.reset(seed=[1, 2])
    with pytest.raises(InvalidStateError):
        envs.reset(options={"init_state": [[0, 0, 0, np.nan]] * 3})


def test_trainer_bad_input() -> None:
    with pytest.raises(InvalidParameterError, match="alpha"):
        twolink_ve.learn(trials=1, alpha=2.0)
    with pytest.raises(InvalidParameterError, match="trials"):
        twolink_ve.learn(trials=0)
    with pytest.raises(InvalidGenomeError):
        twolink_ve.learn("12")


def test_a_rust_panic_becomes_an_internal_error() -> None:
    with pytest.raises(twolink_ve.InternalError, match="deliberate panic"):
        twolink_ve._core._panic_for_tests()
    # The interpreter and the module still work afterwards.
    assert gym.make("TwoLinkVE-v0").reset(seed=0)[0].shape == (4,)
