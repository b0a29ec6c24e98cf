"""The native vector env: the same as N single envs, autoreset included."""

from __future__ import annotations

import copy
import pickle

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, VectorEnv

import twolink_ve


def make_vec(n: int, **kw) -> VectorEnv:
    return gym.make_vec("TwoLinkVE-v0", num_envs=n, vectorization_mode="vector_entry_point", **kw)


def test_make_vec_returns_a_native_vector_env() -> None:
    envs = make_vec(8)
    assert isinstance(envs, VectorEnv)
    assert isinstance(envs.unwrapped, twolink_ve.TwoLinkVEVectorEnv)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert envs.single_observation_space == gym.spaces.MultiDiscrete([10] * 4)
    assert envs.single_action_space == gym.spaces.Discrete(9)
    obs, infos = envs.reset(seed=0)
    assert infos["_state"].all() and infos["state"].shape == (8, 4)
    assert obs.shape == (8, 4) and obs.dtype == np.int64
    assert obs in envs.observation_space
    obs, rew, term, trunc, _infos = envs.step(envs.action_space.sample())
    assert rew.dtype == np.float64 and term.dtype == np.bool_ and trunc.dtype == np.bool_


@pytest.mark.parametrize(
    ("kw", "actions"),
    [
        ({"obs_mode": "discrete"}, "discrete"),
        ({"obs_mode": "index", "actions": "table5"}, "discrete"),
        ({"obs_mode": "continuous", "actions": "continuous"}, "continuous"),
        ({"obs_mode": "index", "actions": "none", "frame_skip": 13}, "discrete"),
    ],
)
def test_matches_single_envs_step_by_step(kw: dict, actions: str) -> None:
    n, seed = 5, 123
    rng = np.random.default_rng(0)
    k = rng.uniform(0, 0.9, size=(n, 2))
    c = rng.uniform(0, 0.9, size=(n, 2))
    common = {"start_noise": 0.05, "max_time": 1.5, **kw}
    envs = make_vec(n, stiffness=k, damping=c, **common)
    singles = [
        gym.make(
            "TwoLinkVE-v0",
            stiffness=tuple(k[i]),
            damping=tuple(c[i]),
            max_episode_steps=None,
            **common,
        )
        for i in range(n)
    ]
    vobs, _ = envs.reset(seed=seed)
    sobs = [e.reset(seed=seed + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(vobs, np.array(sobs))
    np.testing.assert_array_equal(envs.unwrapped.bodies()[:, :2], k)
    autoreset = [False] * n
    ends = 0
    envs.action_space.seed(1)
    for _ in range(3000):
        act = envs.action_space.sample()
        vobs, vrew, vterm, vtrunc, _ = envs.step(act)
        states = envs.unwrapped.states()
        for i, e in enumerate(singles):
            if autoreset[i]:
                o, info = e.reset()
                r, te, tr = 0.0, False, False
                autoreset[i] = False
            else:
                o, r, te, tr, info = e.step(act[i])
                autoreset[i] = te or tr
                ends += te or tr
            np.testing.assert_array_equal(vobs[i], o)
            assert (vrew[i], vterm[i], vtrunc[i]) == (r, te, tr)
            np.testing.assert_array_equal(states[i], info["state"])
    assert ends >= n  # every sub-env ended at least once, so autoreset was exercised


def test_same_result_on_any_thread_count() -> None:
    n = twolink_ve._core.PARALLEL_MIN + 101
    results = []
    for threads in (1, 2, 3):
        envs = make_vec(
            n, threads=threads, start_noise=0.04, stiffness=(0.3, 0.2), damping=(0.5, 0.6)
        )
        envs.reset(seed=5)
        rng = np.random.default_rng(9)
        total = np.zeros(n)
        for _ in range(400):
            obs, rew, _term, _trunc, _ = envs.step(rng.integers(0, 9, size=n))
            total += rew
        results.append((obs.copy(), total, envs.unwrapped.states()))
    for r in results[1:]:
        for a, b in zip(results[0], r, strict=True):
            np.testing.assert_array_equal(a, b)


def test_copy_false_reuses_buffers_and_copy_true_does_not() -> None:
    fast = make_vec(4, copy=False)
    o1, _ = fast.reset(seed=0)
    o2, *_ = fast.step(np.zeros(4, dtype=np.int64))
    assert o1 is o2
    safe = make_vec(4)
    o1, _ = safe.reset(seed=0)
    o2, *_ = safe.step(np.zeros(4, dtype=np.int64))
    assert o1 is not o2


def test_accepts_lists_and_other_int_dtypes() -> None:
    envs = make_vec(3)
    envs.reset(seed=0)
    envs.step([0, 1, 2])
    envs.step(np.array([3, 4, 5], dtype=np.int32))
    cont = make_vec(2, actions="continuous", obs_mode="continuous")
    cont.reset(seed=0)
    cont.step(np.zeros((2, 2), dtype=np.float32))
    cont.step([[0.1, 0.2], [0.3, 0.4]])


def test_set_body_and_init_state() -> None:
    envs = make_vec(2, obs_mode="index")
    envs.reset(seed=0, options={"init_state": [[0.0, 0.0, 0.0, 0.0], [0.2, 0.2, 0.0, 0.0]]})
    np.testing.assert_array_equal(envs.unwrapped.states()[1], [0.2, 0.2, 0.0, 0.0])
    envs.unwrapped.set_body(1, (0.4, 0.5), (0.7, 0.8))
    assert envs.unwrapped.bodies()[1].tolist() == pytest.approx([0.4, 0.5, 0.7, 0.8])


@pytest.mark.parametrize("init", [np.zeros((2, 4)), [[0.0] * 4] * 5, "up", [0.0, 0.0, 0.0]])
def test_start_rows_of_a_wrong_shape_are_refused_by_either_reset(init) -> None:
    envs = twolink_ve.TwoLinkVEVectorEnv(num_envs=3, autoreset_mode="Disabled")
    envs.reset(seed=1)
    before = envs.states()
    mask = np.array([True, False, True])
    for options in ({"init_state": init}, {"init_state": init, "reset_mask": mask}):
        with pytest.raises(twolink_ve.InvalidStateError, match="init_state"):
            envs.reset(options=options)
        np.testing.assert_array_equal(envs.states(), before)
    # One row for all, or a row each: the masked sub-envs start there, the others stay.
    envs.reset(options={"init_state": [[0.1, 0.0, 0.0, 0.0]] * 3, "reset_mask": mask})
    envs.reset(options={"init_state": [0.2, 0.0, 0.0, 0.0], "reset_mask": ~mask})
    assert envs.states()[:, 0].tolist() == pytest.approx([0.1, 0.2, 0.1])


def test_a_masked_reset_checks_and_names_only_the_masked_start_rows() -> None:
    envs = twolink_ve.TwoLinkVEVectorEnv(num_envs=3, autoreset_mode="Disabled")
    envs.reset(seed=1)
    before = envs.states()
    rows = np.array([[9.0, 0, 0, 0], [0.1, 0, 0, 0], [5.0, 0, 0, 0]])
    with pytest.raises(twolink_ve.InvalidStateError, match="sub-env 2"):
        envs.reset(options={"init_state": rows, "reset_mask": np.array([False, True, True])})
    np.testing.assert_array_equal(envs.states(), before)
    envs.reset(options={"init_state": rows, "reset_mask": np.array([False, True, False])})
    assert envs.states()[:, 0].tolist() == pytest.approx([before[0, 0], 0.1, before[2, 0]])


def test_render_rgb_array() -> None:
    envs = make_vec(2, render_mode="rgb_array", render_size=(64, 48))
    envs.reset(seed=0)
    frames = envs.render()
    assert len(frames) == 2 and frames[0].shape == (48, 64, 3) and frames[0].dtype == np.uint8


def test_reset_to_starts_one_sub_env_at_once() -> None:
    envs = twolink_ve.TwoLinkVEVectorEnv(num_envs=3)
    envs.reset(seed=1)
    envs.step(np.zeros(3, dtype=np.int64))
    state = [0.05, -0.02, 0.0, 0.0]
    envs.reset_to(1, state)
    np.testing.assert_array_equal(envs.states()[1], state)
    assert envs.times()[1] == 0.0
    assert envs.times()[0] > 0.0
    # Step 0 of the new trial: the target box holds it, so the next step succeeds there.
    _, reward, terminated, _, _ = envs.step(np.zeros(3, dtype=np.int64))
    assert terminated[1] and reward[1] == 100.0
    assert not terminated[0]
    with pytest.raises(ValueError, match="index"):
        envs.reset_to(3, state)
    with pytest.raises(ValueError):
        envs.reset_to(0, [0.0, float("nan"), 0.0, 0.0])


# -- autoreset modes: each equal to Gymnasium's own SyncVectorEnv of single envs --------


def assert_same_infos(a: dict, b: dict, where: str = "infos") -> None:
    """The same keys, and values equal in dtype and content (recursively)."""
    assert sorted(a) == sorted(b), where
    for key, y in b.items():
        x = a[key]
        if isinstance(y, dict):
            assert isinstance(x, dict), f"{where}[{key!r}]"
            assert_same_infos(x, y, f"{where}[{key!r}]")
        elif y.dtype == object:
            assert x.dtype == object and x.shape == y.shape, f"{where}[{key!r}]"
            for xi, yi in zip(x, y, strict=True):
                assert (xi is None) == (yi is None), f"{where}[{key!r}]"
                if yi is not None:
                    np.testing.assert_array_equal(xi, yi)
        else:
            assert x.dtype == y.dtype and x.shape == y.shape, f"{where}[{key!r}]"
            np.testing.assert_array_equal(x, y, err_msg=f"{where}[{key!r}]")


MODES = [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED]


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
@pytest.mark.parametrize(
    "kw",
    [
        {"obs_mode": "discrete", "start_noise": 0.05, "max_time": 0.3},
        {"obs_mode": "continuous", "actions": "continuous", "max_time": 0.25, "frame_skip": 3},
        {"obs_mode": "index", "actions": "table5", "start_noise": 0.02, "max_time": 0.2},
    ],
)
def test_autoreset_mode_equals_sync_vector_env(mode: AutoresetMode, kw: dict) -> None:
    n, seed = 4, 31
    native = make_vec(n, autoreset_mode=mode, **kw)
    sync = gym.make_vec(
        "TwoLinkVE-v0",
        num_envs=n,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode},
        **kw,
    )
    assert native.metadata["autoreset_mode"] == mode == native.unwrapped.autoreset_mode
    a, b = native.reset(seed=seed), sync.reset(seed=seed)
    np.testing.assert_array_equal(a[0], b[0])
    assert_same_infos(a[1], b[1], "reset infos")
    native.action_space.seed(3)
    ends = 0
    for step in range(1200):
        act = native.action_space.sample()
        a, b = native.step(act), sync.step(act)
        for x, y in zip(a[:4], b[:4], strict=True):
            assert x.dtype == y.dtype, step
            np.testing.assert_array_equal(x, y, err_msg=f"step {step}")
        assert_same_infos(a[4], b[4], f"step {step} infos")
        done = a[2] | a[3]
        ends += int(done.sum())
        if mode is AutoresetMode.DISABLED and done.any():
            opts = {"reset_mask": done}
            a, b = native.reset(options=dict(opts)), sync.reset(options=dict(opts))
            np.testing.assert_array_equal(a[0], b[0])
            assert_same_infos(a[1], b[1], f"step {step} masked reset infos")
    assert ends >= 2 * n  # autoreset (or the masked reset) was exercised


def test_autoreset_mode_is_declared_and_checked() -> None:
    envs = twolink_ve.TwoLinkVEVectorEnv(2, autoreset_mode="SameStep")
    assert envs.autoreset_mode is AutoresetMode.SAME_STEP
    assert envs.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    # Per instance: the class's default stays next-step.
    assert twolink_ve.TwoLinkVEVectorEnv.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert twolink_ve.TwoLinkVEVectorEnv(2).autoreset_mode is AutoresetMode.NEXT_STEP
    with pytest.raises(ValueError, match=r"autoreset_mode.*'NextStep'"):
        twolink_ve.TwoLinkVEVectorEnv(2, autoreset_mode="sometimes")


def test_disabled_autoreset_refuses_an_ended_sub_env_until_reset() -> None:
    envs = make_vec(2, autoreset_mode=AutoresetMode.DISABLED, max_time=0.005)
    envs.reset(seed=0)
    for _ in range(5):
        _, _, _, trunc, _ = envs.step(np.zeros(2, dtype=np.int64))
    assert trunc.all()
    with pytest.raises(gym.error.ResetNeeded, match="reset_mask"):
        envs.step(np.zeros(2, dtype=np.int64))
    with pytest.raises(ValueError, match="reset_mask"):
        envs.reset(options={"reset_mask": [True, False]})
    _, infos = envs.reset(options={"reset_mask": np.array([True, True])})
    assert infos["_state"].all() and (infos["time"] == 0).all()
    envs.step(np.zeros(2, dtype=np.int64))


def test_torchrl_wraps_the_native_vector_env() -> None:
    torchrl_envs = pytest.importorskip("torchrl.envs")
    for mode in ("SameStep", "Disabled"):
        envs = make_vec(4, autoreset_mode=mode, obs_mode="continuous", max_time=0.02)
        env = torchrl_envs.GymWrapper(envs)
        if mode == "Disabled":  # (same-step: TorchRL registers its own reader)
            env.auto_register_info_dict()
        env.set_seed(0)
        rollout = env.rollout(60, break_when_any_done=False)
        assert rollout.batch_size == (4, 60)
        assert rollout["next", "done"].sum() >= 8  # every trial ended and was reset inside
        outcome = rollout["next", "outcome"]  # the integer codes batch as a tensor
        assert outcome.shape == (4, 60) and set(outcome.unique().tolist()) <= {0, 1, 2}
        assert rollout["next", "state"].shape == (4, 60, 4)


# -- infos: the same keys as the single env, as Gymnasium vector arrays --------------------


def test_infos_hold_state_time_and_outcome_codes() -> None:
    envs = make_vec(3, max_time=0.01)
    _, infos = envs.reset(seed=0)
    assert set(infos) == {"state", "_state", "time", "_time", "outcome", "_outcome"}
    assert infos["outcome"].dtype == np.int64 and (infos["outcome"] == 0).all()
    np.testing.assert_array_equal(infos["state"], envs.unwrapped.states())
    # Sub-env 0 starts in the target box: its next step succeeds.
    envs.unwrapped.reset_to(0, [0.0, 0.0, 0.0, 0.0])
    envs.unwrapped.reset_to(1, [0.6999, 0.0, 0.69, 0.0])
    _, _, term, _, infos = envs.step(np.array([0, 4, 0]))
    assert term[:2].all() and not term[2]
    assert infos["outcome"].tolist() == [
        twolink_ve.Outcome.SUCCESS,
        twolink_ve.Outcome.FAILURE,
        twolink_ve.Outcome.RUNNING,
    ]
    np.testing.assert_array_equal(infos["time"], envs.unwrapped.times())
    quiet = make_vec(3, infos=False)
    assert quiet.reset(seed=0)[1] == {} and quiet.step(np.zeros(3, dtype=np.int64))[4] == {}


# -- pickling and copies -----------------------------------------------------------------

COPIES = {
    "pickle": lambda e: pickle.loads(pickle.dumps(e)),
    "deepcopy": copy.deepcopy,
    "copy": copy.copy,
    "cloudpickle": lambda e: cloudpickle.loads(cloudpickle.dumps(e)),
}


@pytest.mark.parametrize("how", sorted(COPIES))
@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
def test_a_copy_continues_exactly_and_alone(how: str, mode: AutoresetMode) -> None:
    n = 5
    kw = {"start_noise": 0.05, "max_time": 0.2, "autoreset_mode": mode, "copy": False}
    envs = make_vec(n, stiffness=(0.3, 0.1), damping=(0.2, 0.4), **kw)
    envs.reset(seed=4)
    envs.unwrapped.set_body(2, (0.5, 0.6), (0.7, 0.8))
    rng = np.random.default_rng(1)
    for _ in range(150):  # into the middle of trials, some ended and pending
        _, _, term, trunc, _ = envs.step(rng.integers(0, 9, n))
        if mode is AutoresetMode.DISABLED and (term | trunc).any():
            envs.reset(options={"reset_mask": term | trunc})
    twin = COPIES[how](envs)
    assert twin.unwrapped._core is not envs.unwrapped._core
    np.testing.assert_array_equal(twin.unwrapped.bodies(), envs.unwrapped.bodies())
    for step in range(600):
        act = rng.integers(0, 9, n)
        a = twin.step(act)
        b = envs.step(act)
        assert a[0] is not b[0]  # no buffer is shared either
        for x, y in zip(a[:4], b[:4], strict=True):
            np.testing.assert_array_equal(x, y, err_msg=f"step {step}")
        assert_same_infos(a[4], b[4], f"step {step}")
        done = a[2] | a[3]
        if mode is AutoresetMode.DISABLED and done.any():
            for e in (twin, envs):
                e.reset(options={"reset_mask": done.copy()})
    # Fresh seeds after the copy: the same starts (the noise generators were copied).
    np.testing.assert_array_equal(twin.reset()[0], envs.reset()[0])


def test_copy_copy_does_not_move_the_original() -> None:
    envs = twolink_ve.TwoLinkVEVectorEnv(3)
    envs.reset(seed=0)
    before = envs.states()
    twin = copy.copy(envs)
    for _ in range(50):
        twin.step(np.full(3, 4))
    np.testing.assert_array_equal(envs.states(), before)
    assert not np.array_equal(twin.states(), before)


@pytest.mark.parametrize(
    ("row", "change"),
    [
        ("states", lambda a: a.__setitem__((1, 0), 5.0)),  # outside the allowed box
        ("states", lambda a: a.__setitem__((2, 3), np.nan)),
        ("steps", lambda a: a.__setitem__(0, 2**32 - 1)),  # beyond the trial's last step
    ],
)
def test_a_tampered_vector_pickle_is_refused(row: str, change) -> None:
    from twolink_ve.vector import TwoLinkVEVectorEnv

    envs = TwoLinkVEVectorEnv(num_envs=3)
    envs.reset(seed=0)
    envs.step(np.zeros(3, dtype=np.int64))
    d = envs.__getstate__()
    bodies, snapshot = d["_core"]
    states, steps, rngs, pending = (np.array(x) for x in snapshot)
    change({"states": states, "steps": steps}[row])
    d["_core"] = (bodies, (states, steps, rngs, pending))
    fresh = TwoLinkVEVectorEnv.__new__(TwoLinkVEVectorEnv)
    with pytest.raises(twolink_ve.TwoLinkError):
        fresh.__setstate__(d)


@pytest.mark.parametrize(
    "change",
    [
        lambda b, s: (b, (s[0], s[1].astype(np.int64), *s[2:])),
        lambda b, s: (b, (s[0].tolist(), *s[1:])),
        lambda b, s: (b.tolist(), s),
        lambda b, s: (b, s[:3]),
        lambda b, s: (b, None),
    ],
)
def test_a_vector_pickle_of_other_types_is_an_invalid_state(change) -> None:
    from twolink_ve.vector import TwoLinkVEVectorEnv

    envs = TwoLinkVEVectorEnv(num_envs=2)
    envs.reset(seed=0)
    d = envs.__getstate__()
    d["_core"] = change(*d["_core"])
    fresh = TwoLinkVEVectorEnv.__new__(TwoLinkVEVectorEnv)
    with pytest.raises(twolink_ve.InvalidStateError, match=r"steps \(uint32\)"):
        fresh.__setstate__(d)


def test_a_machine_with_more_cpus_than_the_thread_cap_still_makes_the_env() -> None:
    # The default was one thread per CPU this process may use, which the native batch
    # refused above 256: on a 512-CPU machine TwoLinkVEVectorEnv(8) raised.
    code = (
        "import os\n"
        "os.sched_getaffinity = lambda pid: set(range(512))\n"
        "os.cpu_count = lambda: 512\n"
        "import gymnasium as gym, twolink_ve\n"
        "from twolink_ve.vector import TwoLinkVEVectorEnv\n"
        "v = TwoLinkVEVectorEnv(num_envs=8)\n"
        "w = gym.make_vec('TwoLinkVE-v0', num_envs=4, vectorization_mode='vector_entry_point')\n"
        "print(1 <= v.unwrapped._core.threads <= 256, 1 <= w.unwrapped._core.threads <= 256)\n"
    )
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["True", "True"]


def _sync(n: int, autoreset_mode: AutoresetMode = AutoresetMode.NEXT_STEP, **kw) -> VectorEnv:
    fns = [lambda: gym.make("TwoLinkVE-v0", **kw) for _ in range(n)]
    return gym.vector.SyncVectorEnv(fns, autoreset_mode=autoreset_mode)


def test_a_seed_list_entry_of_none_continues_that_sub_envs_generator() -> None:
    """`reset(seed=[1, None])` after a seeded reset: the second sub-env goes on with its own
    generator, as a single env reset with seed=None does, the same on every run."""

    def second_start(envs: VectorEnv) -> np.ndarray:
        envs.reset(seed=5)
        return envs.reset(seed=[1, None])[1]["state"][1]

    native = [second_start(make_vec(2, start_noise=0.1)) for _ in range(2)]
    np.testing.assert_array_equal(native[0], native[1])
    np.testing.assert_array_equal(native[0], second_start(_sync(2, start_noise=0.1)))


@pytest.mark.parametrize("masked", [False, True])
def test_a_reset_to_a_given_state_draws_no_start_noise(masked: bool) -> None:
    """After `init_state` the next noisy starts are those of single envs: the given start
    used no draw of the sub-env's generator."""
    kw = {"start_noise": 0.1}
    native = gym.make_vec(
        "TwoLinkVE-v0", num_envs=2, vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.DISABLED, **kw,
    )  # fmt: skip
    oracle = _sync(2, autoreset_mode=AutoresetMode.DISABLED, **kw)
    init = {"init_state": [0.1, 0.2, 0.0, 0.0]}
    mask = {"reset_mask": np.array([True, False])} if masked else {}
    for envs in (native, oracle):
        envs.reset(seed=0)
        envs.reset(options={**init, **mask})
    np.testing.assert_array_equal(native.reset(options=mask or None)[1]["state"],
                                  oracle.reset(options=mask or None)[1]["state"])  # fmt: skip


def test_a_new_body_that_would_leave_the_observation_space_is_refused() -> None:
    most = {"stiffness": (0.9, 0.9), "damping": (0.9, 0.9)}  # the largest genes' body
    envs = twolink_ve.TwoLinkVEVectorEnv(2, obs_mode="continuous", **most)
    envs.reset(seed=0)
    before = envs.bodies()
    with pytest.raises(twolink_ve.InvalidParameterError, match="observation space"):
        envs.set_body(0, (100.0, 100.0), (0.0, 0.0))
    np.testing.assert_array_equal(envs.bodies(), before)
    envs.set_body(1, (0.0, 0.7), (0.5, 0.0))  # a body of the genome grid is taken
    assert envs.bodies()[1].tolist() == [0.0, 0.7, 0.5, 0.0]


@pytest.mark.parametrize("frame_skip", [1, 3])
def test_a_trial_that_terminates_on_its_last_step_is_truncated_too_as_time_limit_says(
    frame_skip: int,
) -> None:
    """Gymnasium's TimeLimit flags truncated on the step the limit is reached even when the
    env terminated on it; the vector env with max_episode_steps does the same."""
    kw = {"genome": "0000008", "frame_skip": frame_skip}
    single = gym.make("TwoLinkVE-v0", **kw)
    single.reset(seed=0)
    length = 0
    while True:
        length += 1
        _, _, term, trunc, _ = single.step(0)
        if term or trunc:
            break
    assert term  # this body reaches the target by itself
    for limit in (length, length + 1):
        single = gym.make("TwoLinkVE-v0", max_episode_steps=limit, **kw)
        native = make_vec(1, max_episode_steps=limit, **kw)
        single.reset(seed=0)
        native.reset(seed=0)
        for _ in range(length):
            one = single.step(0)
            many = native.step(np.zeros(1, dtype=np.int64))
        assert (one[2], one[3]) == (bool(many[2][0]), bool(many[3][0])) == (True, limit == length)
