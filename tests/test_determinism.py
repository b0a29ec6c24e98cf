"""Same seed, same rollout; pickling and deep copies continue exactly."""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from conftest import ACTION_MODES, OBS_MODES


def rollout(env: gym.Env, seed: int, steps: int) -> list:
    out = []
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    out.append((np.asarray(obs).tolist(), info["state"].tolist()))
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        out.append((np.asarray(obs).tolist(), r, term, trunc, info["state"].tolist()))
        if term or trunc:
            obs, info = env.reset()
            out.append((np.asarray(obs).tolist(), info["state"].tolist()))
    return out


@pytest.mark.parametrize("obs_mode", OBS_MODES)
@pytest.mark.parametrize("actions", ACTION_MODES)
def test_same_seed_same_rollout(obs_mode: str, actions: str) -> None:
    kw = {"obs_mode": obs_mode, "actions": actions, "start_noise": 0.05}
    a = rollout(gym.make("TwoLinkVE-v0", **kw), 3, 1500)
    b = rollout(gym.make("TwoLinkVE-v0", **kw), 3, 1500)
    assert a == b
    c = rollout(gym.make("TwoLinkVE-v0", **kw), 4, 1500)
    assert a != c


def test_noise_is_drawn_from_np_random_and_bounded() -> None:
    env = gym.make("TwoLinkVE-v0", start_noise=0.02)
    starts = {tuple(env.reset(seed=s)[1]["state"]) for s in range(20)}
    assert len(starts) == 20
    for s in starts:
        assert np.all(np.abs(np.array(s) - [np.pi / 6, np.pi / 6, 0, 0]) <= 0.02)
    # Without a new seed, the next reset continues the same sequence.
    env.reset(seed=7)
    first = env.reset()[1]["state"]
    env.reset(seed=7)
    assert np.array_equal(env.reset()[1]["state"], first)


def test_a_generator_given_to_np_random_draws_the_next_start() -> None:
    """As Gymnasium's own envs: after ``env.np_random = rng`` the starts come from ``rng``
    (a fresh env given the same generator starts the same), and a copy keeps its own."""
    from twolink_ve import TwoLinkVEEnv

    used, fresh = TwoLinkVEEnv(start_noise=0.1), TwoLinkVEEnv(start_noise=0.1)
    used.reset(seed=0)
    used.step(3)
    used.np_random = np.random.default_rng(123)
    fresh.np_random = np.random.default_rng(123)
    assert used.reset()[1]["state"].tolist() == fresh.reset()[1]["state"].tolist()
    assert used.reset()[1]["state"].tolist() == fresh.reset()[1]["state"].tolist()
    twin = pickle.loads(pickle.dumps(used))
    assert twin.reset()[1]["state"].tolist() == used.reset()[1]["state"].tolist()


def test_init_state_option() -> None:
    env = gym.make("TwoLinkVE-v0", obs_mode="index")
    obs, info = env.reset(seed=0, options={"init_state": [0.0, 0.0, 0.05, -0.05]})
    assert obs == 5555
    np.testing.assert_array_equal(info["state"], [0.0, 0.0, 0.05, -0.05])


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_copies_continue_exactly(how: str) -> None:
    env = gym.make("TwoLinkVE-v0", actions="table5", start_noise=0.03)
    env.reset(seed=11)
    for _ in range(250):
        if any(env.step(37)[2:4]):  # stepping past the end needs a reset
            env.reset()
    twin = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    for t in range(3000):
        a = (t * 7) % 100
        ra, rb = env.step(a), twin.step(a)
        assert np.array_equal(ra[0], rb[0]) and ra[1:4] == rb[1:4]
        assert np.array_equal(ra[4]["state"], rb[4]["state"]) and ra[4]["time"] == rb[4]["time"]
        if ra[2] or ra[3]:
            oa, ob = env.reset()[0], twin.reset()[0]
            assert np.array_equal(oa, ob)


def test_fast_step_binding_respects_subclasses_and_human_mode() -> None:
    from twolink_ve import TwoLinkVEEnv

    class Counting(TwoLinkVEEnv):
        calls = 0

        def step(self, action):
            Counting.calls += 1
            return super().step(action)

    env = Counting()
    env.reset(seed=0)
    env.step(0)
    assert Counting.calls == 1
    plain = TwoLinkVEEnv()
    twin = pickle.loads(pickle.dumps(plain))
    twin.reset(seed=0)
    assert twin.step(0)[1] == 0.0
