"""The SB3 VecEnv over the native vector env: step for step equal to SB3's DummyVecEnv, and
accepted by SB3's own wrappers, checks and algorithms."""

from __future__ import annotations

import copy
import pickle

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO
from stable_baselines3.common.env_checker import check_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import DummyVecEnv, VecCheckNan, VecMonitor

import twolink_ve
from twolink_ve import ENV_ID
from twolink_ve.baselines.vec_env import NativeVecEnv, make_dummy_vec_env

CASES = [
    # Short trials so that many end (successes, failures and time-outs) in a few steps.
    ({"obs_mode": "continuous", "max_time": 0.2}, 1000),
    ({"obs_mode": "discrete", "start_noise": 0.05, "max_time": 0.15}, 1000),
    ({"obs_mode": "index", "actions": "table5", "max_time": 0.1}, 1000),
    # The evolved body: damped, trials end after about 2 800 steps.
    (
        {
            "obs_mode": "continuous",
            "actions": "continuous",
            "stiffness": (0.4, 0.5),
            "damping": (0.7, 0.8),
            "start_noise": 0.02,
        },
        3000,
    ),
    ({"genome": "0007845"}, 3000),
]


@pytest.mark.parametrize(("kwargs", "steps"), CASES)
def test_matches_dummy_vec_env_step_for_step(kwargs: dict, steps: int) -> None:
    n = 3
    native, dummy = NativeVecEnv(n, kwargs), make_dummy_vec_env(n, kwargs)
    native.seed(7)
    dummy.seed(7)
    np.testing.assert_array_equal(native.reset(), dummy.reset())
    native.action_space.seed(0)
    ends = 0
    for _ in range(steps):
        actions = np.array([native.action_space.sample() for _ in range(n)])
        a, b = native.step(actions), dummy.step(actions)
        for x, y in zip(a[:3], b[:3], strict=True):
            assert x.dtype == y.dtype
            np.testing.assert_array_equal(x, y)
        for ia, ib in zip(a[3], b[3], strict=True):
            assert_same_info(ia, ib)
            ends += "terminal_observation" in ib
        for ia, ib in zip(native.reset_infos, dummy.reset_infos, strict=True):
            assert_same_info(ia, ib)
    assert ends > 0


def assert_same_info(a: dict, b: dict) -> None:
    """The same keys in the same order, equal values of the same types (the terminal
    observation of the index mode may be an int or a NumPy integer)."""
    assert list(a) == list(b)
    for key, y in b.items():
        x = a[key]
        if key == "terminal_observation":
            np.testing.assert_array_equal(x, y)
            continue
        assert type(x) is type(y), key
        if isinstance(y, np.ndarray):
            assert x.dtype == y.dtype
            np.testing.assert_array_equal(x, y)
        else:
            assert x == y, key


def test_truncation_is_flagged_like_dummy() -> None:
    kwargs = {"max_time": 0.01}  # action 0 of the bare arm: nothing moves, every trial times out
    native = NativeVecEnv(2, kwargs)
    native.reset()
    for _ in range(9):
        _, _, dones, _ = native.step(np.zeros(2, dtype=np.int64))
        assert not dones.any()
    _, rewards, dones, infos = native.step(np.zeros(2, dtype=np.int64))
    assert dones.all() and not rewards.any()
    assert all(i["TimeLimit.truncated"] for i in infos)


def test_sb3_checks_wrappers_and_algorithms_accept_it() -> None:
    kwargs = {"obs_mode": "continuous", "max_time": 0.05}
    check_env(twolink_ve.TwoLinkVEEnv(**kwargs))
    venv = VecMonitor(VecCheckNan(NativeVecEnv(4, kwargs), raise_exception=True))
    assert venv.observation_space == twolink_ve.TwoLinkVEEnv(**kwargs).observation_space
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(256)
    assert model.num_timesteps == 256
    returns, lengths = evaluate_policy(
        model, NativeVecEnv(2, kwargs), n_eval_episodes=2, return_episode_rewards=True, warn=False
    )
    assert len(returns) == 2 and all(1 <= x <= 50 for x in lengths)
    assert venv.get_attr("render_mode") == [None] * 4
    assert venv.env_is_wrapped(VecMonitor) == [False] * 4


def test_bad_arguments_raise_value_errors() -> None:
    with pytest.raises(ValueError, match="obs_mode"):
        NativeVecEnv(2, {"obs_mode": "pixels"})
    with pytest.raises(ValueError, match="render_mode"):
        NativeVecEnv(2, {"render_mode": "human"})


def test_metadata_lists_what_the_constructor_accepts() -> None:
    venv = NativeVecEnv(2, {"render_mode": "rgb_array", "dt": 0.002, "frame_skip": 5})
    assert venv.metadata["render_modes"] == ["rgb_array"]
    assert venv.metadata["render_fps"] == pytest.approx(100.0)
    assert venv.render().shape[2] == 3


def test_video_recorder_holds_one_image_per_drawn_frame() -> None:
    from stable_baselines3.common.vec_env import VecVideoRecorder

    pytest.importorskip("moviepy")
    import tempfile

    kwargs = {"render_mode": "rgb_array", "render_fps": 25, "render_size": (200, 200)}
    with tempfile.TemporaryDirectory() as d:
        venv = VecVideoRecorder(
            NativeVecEnv(2, kwargs), d, record_video_trigger=lambda s: s == 0, video_length=500
        )
        assert venv.frames_per_sec == pytest.approx(1000.0)
        venv.reset()
        for _ in range(400):
            venv.step(np.zeros(2, dtype=np.int64))
        frames = venv.recorded_frames
        assert len(frames) == 401
        assert len({id(f) for f in frames}) == 11  # every 40 ms, and at t = 0
        venv.close()


COPIES = {
    "pickle": lambda e: pickle.loads(pickle.dumps(e)),
    "deepcopy": copy.deepcopy,
    "copy": copy.copy,
    "cloudpickle": lambda e: cloudpickle.loads(cloudpickle.dumps(e)),
}


@pytest.mark.parametrize("how", sorted(COPIES))
def test_a_copy_continues_exactly_and_alone(how: str) -> None:
    kwargs = {"obs_mode": "continuous", "start_noise": 0.05, "max_time": 0.15}
    venv = NativeVecEnv(3, kwargs)
    venv.seed(2)
    venv.reset()
    rng = np.random.default_rng(0)
    for _ in range(230):  # some trials ended, others midway
        venv.step(rng.integers(0, 9, 3))
    twin = COPIES[how](venv)
    assert twin._vec._core is not venv._vec._core
    for _ in range(700):
        act = rng.integers(0, 9, 3)
        a = twin.step(act)
        b = venv.step(act)
        for x, y in zip(a[:3], b[:3], strict=True):
            np.testing.assert_array_equal(x, y)
        for ia, ib in zip(a[3], b[3], strict=True):
            assert_same_info(ia, ib)
    # The start-state generators were copied too: the same new starts.
    np.testing.assert_array_equal(twin.reset(), venv.reset())


def test_get_attr_gives_each_sub_envs_own_attributes_as_dummy_does() -> None:
    """The spaces and generators a Gymnasium vector env holds batched are each sub-env's
    own, one per index, as DummyVecEnv gives them."""
    kw = {"obs_mode": "continuous"}
    native, dummy = NativeVecEnv(2, kw), make_dummy_vec_env(2, kw)
    for name in ("observation_space", "action_space"):
        assert native.get_attr(name) == dummy.get_attr(name)
    a, b = native.get_attr("np_random")
    assert a is not b
    assert native.get_attr("obs_mode") == ["continuous", "continuous"]


def _same(a: object, b: object) -> bool:
    if isinstance(a, np.random.Generator) and isinstance(b, np.random.Generator):
        return a.bit_generator.state == b.bit_generator.state
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(a, b)
    return a == b


def test_get_attr_gives_what_dummy_gives_for_every_attribute_of_the_env() -> None:
    """Mid-episode, after some trials ended: the live state, not the start state drawn for
    a sub-env; the spec and time limit that gym.make gives each env."""
    kw = {"obs_mode": "continuous", "max_time": 0.05, "start_noise": 0.1}
    native, dummy = NativeVecEnv(2, kw), make_dummy_vec_env(2, kw)
    for v in (native, dummy):
        v.seed(4)
        v.reset()
        for a in np.random.default_rng(0).integers(0, 9, size=(80, 2)):
            v.step(a)
    env = dummy.envs[0].unwrapped
    names = [n for n in dir(env) if not n.startswith("_") and not callable(getattr(env, n))]
    names.remove("unwrapped")
    assert "state" in names
    for name in names:
        got, want = native.get_attr(name), dummy.get_attr(name)
        assert all(_same(a, b) for a, b in zip(got, want, strict=True)), (name, got, want)
    # A TimeLimit's attribute: none without a limit, the limit with one.
    for v in (native, dummy):
        with pytest.raises(AttributeError):
            v.get_attr("_max_episode_steps")
    limited = DummyVecEnv([lambda: gym.make(ENV_ID, max_episode_steps=50, **kw)])
    for v in (NativeVecEnv(1, kw, max_episode_steps=50), limited):
        assert v.get_attr("_max_episode_steps") == [50]
        assert v.get_attr("spec")[0].max_episode_steps == 50
    assert native.get_attr("state", [1])[0].tolist() == native.states()[1].tolist()


@pytest.mark.parametrize(
    ("env_kwargs", "match"),
    [
        ({"threads": 2}, r"unknown env kwargs \['threads'\]"),
        ({"copy": False, "num_envs": 3}, r"unknown env kwargs \['copy', 'num_envs'\]"),
        ({"max_episode_steps": 5}, r"\['max_episode_steps'\].*max_time"),
        ({"autoreset_mode": "SameStep"}, r"\['autoreset_mode'\]"),
        ([1, 2], r"invalid env_kwargs \[1, 2\]: expected a dict"),
    ],
)
def test_env_kwargs_that_are_no_arguments_of_the_env_are_refused_in_words(
    env_kwargs: object, match: str
) -> None:
    with pytest.raises(twolink_ve.InvalidParameterError, match=match):
        NativeVecEnv(2, env_kwargs)  # type: ignore[arg-type]


def test_without_the_extra_the_import_says_how_to_install_it() -> None:
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['stable_baselines3'] = None\n"  # as if SB3 were not installed
        "try:\n"
        "    import twolink_ve.baselines.vec_env\n"
        "except ModuleNotFoundError as e:\n"
        "    print(e.name, '|', e)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    name, _, message = p.stdout.partition(" | ")
    assert name == "stable_baselines3", p.stdout
    assert 'pip install "twolink-ve[baselines]"' in message
    # A module of no extra of ours is SB3's own business: its error goes on unchanged.
    other = code.replace("'stable_baselines3'] = None", "'cloudpickle'] = None")
    p = subprocess.run([sys.executable, "-c", other], capture_output=True, text=True, check=True)
    assert p.stdout.startswith("cloudpickle |") and "twolink-ve" not in p.stdout, p.stdout
