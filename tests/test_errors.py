"""Bad input raises one documented family of exceptions, never a crash."""

from __future__ import annotations

import itertools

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
        ({"stiffness": itertools.count()}, r"stiffness.*two numbers"),
        ({"obs_mode": "pixels"}, r"`obs_mode` = 'pixels'.*\"discrete\""),
        ({"obs_mode": 3}, r"`obs_mode` = 3.*\"discrete\""),
        ({"actions": "table9"}, r"`actions` = 'table9'.*\"table8\""),
        ({"observe": "q"}, r"observe 'q'.*'angles'"),
        ({"integrator": "leapfrog"}, r"`integrator` = 'leapfrog'.*\"rk4\""),
        ({"dt": 0.0}, r"dt.*> 0"),
        ({"dt": "fast"}, r"dt.*number"),
        ({"frame_skip": 0}, r"frame_skip.*from 1 to"),
        ({"frame_skip": 2.5}, r"frame_skip"),
        ({"start_noise": -0.1}, r"start_noise.*>= 0"),
        ({"max_time": 0.0}, r"max_time"),
        ({"render_mode": "ascii"}, r"render_mode 'ascii'"),
        ({"render_size": (8, 8)}, r"`width` = 8: expected an image size from 16 to 4096"),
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
        ("2007845", r"gene 1 = 2.*from 0 to 1"),
        ([0, 0, 0, 7, 8, 4, 10], r"gene 7 = 10"),
        (3.5, r"invalid genome"),
        (b"0007845", r"invalid genome b'0007845': expected a string"),
        (bytearray(b"0007845"), r"invalid genome bytearray.*expected a string"),
        ("0,0,0,7,8,4,5,", r"8 genes"),
        ("0,0,0,+7,8,4,5", r"gene 4.*not an integer"),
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
        ("continuous", [10**400, 0.0]),
        ("continuous", 10**400),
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
    with pytest.raises(InvalidParameterError, match=r"\['start'\]: expected only 'init_state'$"):
        gym.make("TwoLinkVE-v0").reset(options={"start": 1})
    envs = twolink_ve.TwoLinkVEVectorEnv(2)
    envs.reset(seed=0)
    mask = np.array([True, False])
    for options in ({"start": 1}, {"start": 1, "reset_mask": mask}):
        # The vector env takes both options, whichever kind of reset it is.
        with pytest.raises(
            InvalidParameterError,
            match=r"\['start'\]: expected only 'init_state' and 'reset_mask'",
        ):
            envs.reset(options=options)
    for env in (twolink_ve.TwoLinkVEEnv(), envs):
        for options in ([1], "init_state", 3):
            with pytest.raises(InvalidParameterError, match="expected a dict or None"):
                env.reset(options=options)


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


# -- Issue 17 and 18: what adversarial use found ------------------------------------------


def vec(n: int = 3, **kw: object) -> gym.vector.VectorEnv:
    return twolink_ve.TwoLinkVEVectorEnv(n, **kw)


def test_fortran_ordered_and_strided_actions_reach_their_own_sub_envs() -> None:
    n = 4
    tau1 = np.array([0.5, -0.5, 0.2, 0.0])
    tau2 = np.array([-0.3, 0.4, 0.0, 0.5])
    c_order = np.ascontiguousarray(np.array([tau1, tau2]).T)
    layouts = {
        "fortran": np.array([tau1, tau2]).T,
        "fortran32": np.asfortranarray(c_order.astype(np.float32)),
        "strided rows": np.repeat(c_order, 2, axis=0)[::2],
        "strided columns": np.stack([tau1, tau1, tau2, tau2], axis=1)[:, ::2],
    }
    assert not layouts["fortran"].flags.c_contiguous
    for name, a in layouts.items():
        np.testing.assert_array_equal(a, c_order.astype(a.dtype))
        ref = vec(n, actions="continuous", obs_mode="continuous")
        ref.reset(seed=0)
        envs = vec(n, actions="continuous", obs_mode="continuous")
        envs.reset(seed=0)
        for _ in range(2):
            want = ref.step(np.ascontiguousarray(a))[0]
            np.testing.assert_array_equal(envs.step(a)[0], want, err_msg=name)


def test_strided_discrete_actions_are_read_element_by_element() -> None:
    envs = vec(3)
    envs.reset(seed=0)
    ref = vec(3)
    ref.reset(seed=0)
    a = np.array([1, 9, 4, 9, 8, 9], dtype=np.int64)[::2]
    np.testing.assert_array_equal(envs.step(a)[0], ref.step(np.array([1, 4, 8]))[0])


def test_a_strided_single_action_is_accepted() -> None:
    pairs = np.array([[0.3, 9.0], [-0.2, 9.0]])
    a, b = (twolink_ve.TwoLinkVEEnv(actions="continuous") for _ in range(2))
    a.reset(seed=0)
    b.reset(seed=0)
    assert not pairs[:, 0].flags.c_contiguous
    np.testing.assert_array_equal(a.step(pairs[:, 0])[0], b.step([0.3, -0.2])[0])


def test_continuous_actions_accept_what_asarray_makes_two_floats_of() -> None:
    torch = pytest.importorskip("torch")
    ref = twolink_ve.TwoLinkVEEnv(actions="continuous", obs_mode="continuous")
    ref.reset(seed=0)
    want = ref.step(np.array([0.25, -0.125]))[0]
    for action in (
        torch.tensor([0.25, -0.125]),
        torch.tensor([0.25, -0.125], dtype=torch.float64),
        np.array([0.25, -0.125], dtype=np.float16),
        (np.float32(0.25), np.float64(-0.125)),
        [0.25, -0.125],
    ):
        env = twolink_ve.TwoLinkVEEnv(actions="continuous", obs_mode="continuous")
        env.reset(seed=0)
        np.testing.assert_array_equal(env.step(action)[0], want, err_msg=repr(action))
    env = twolink_ve.TwoLinkVEEnv(actions="continuous")
    env.reset(seed=0)
    for bad in (torch.tensor([0.1, float("nan")]), torch.zeros(3), torch.zeros((1, 2)), "ab"):
        with pytest.raises(InvalidActionError):
            env.step(bad)


#: Values NumPy converts to floats that are no torques: the imaginary part would be dropped,
#: text parsed, a date counted in its unit.
NOT_REAL_TORQUES = (
    np.array([0.25 + 1j, 0.0]),
    np.array(["0.25", "0"]),
    np.array([b"1", b"0"]),
    np.array(["2026-01-01", "2026-01-02"], dtype="datetime64[D]"),
    np.array([1, 2], dtype="timedelta64[s]"),
    np.array(["0.25", 0.0], dtype=object),
    [0.25 + 0j, 0.0],
)


@pytest.mark.parametrize("bad", NOT_REAL_TORQUES, ids=lambda a: str(np.asarray(a).dtype))
def test_torques_that_are_not_real_numbers_are_refused(bad: object) -> None:
    env = twolink_ve.TwoLinkVEEnv(actions="continuous")
    env.reset(seed=0)
    with pytest.raises(InvalidActionError, match="real"):
        env.step(bad)
    envs = twolink_ve.TwoLinkVEVectorEnv(2, actions="continuous")
    envs.reset(seed=0)
    with pytest.raises(InvalidActionError, match="real"):
        envs.step(np.stack([np.asarray(bad)] * 2))


def test_torques_of_any_real_kind_are_read_as_their_values() -> None:
    from fractions import Fraction

    want = twolink_ve.TwoLinkVEEnv(actions="continuous", obs_mode="continuous")
    want.reset(seed=0)
    obs = want.step([1.0, 0.0])[0]
    for action in (
        np.array([True, False]),
        np.array([1, 0], dtype=np.uint8),
        np.array([1, 0], dtype=object),
        [Fraction(1), 0],
    ):
        env = twolink_ve.TwoLinkVEEnv(actions="continuous", obs_mode="continuous")
        env.reset(seed=0)
        np.testing.assert_array_equal(env.step(action)[0], obs, err_msg=repr(action))
        envs = twolink_ve.TwoLinkVEVectorEnv(2, actions="continuous", obs_mode="continuous")
        envs.reset(seed=0)
        got = envs.step(np.stack([np.asarray(action)] * 2))[0]
        np.testing.assert_array_equal(got, np.stack([obs] * 2), err_msg=repr(action))


def test_a_failed_vector_reset_changes_nothing() -> None:
    envs = vec(3)
    envs.reset(seed=0)
    for _ in range(5):
        envs.step(np.array([3, 4, 5]))
    before = envs.states()
    good = [0.1, 0.1, 0.0, 0.0]
    for bad in ([0.0, 0.0, 0.0, np.nan], [0.0, 0.8, 0.0, 0.0]):
        with pytest.raises(InvalidStateError, match="sub-env 2"):
            envs.reset(seed=1, options={"init_state": [good, good, bad]})
        np.testing.assert_array_equal(envs.states(), before)


@pytest.mark.parametrize("state", [[0.0, 0.8, 0.0, 0.0], [-0.95, 0.0, 0.0, 0.0]])
def test_a_start_outside_the_box_is_an_invalid_state(state: list[float]) -> None:
    env = twolink_ve.TwoLinkVEEnv()
    with pytest.raises(InvalidStateError, match="allowed box"):
        env.reset(seed=0, options={"init_state": state})
    with pytest.raises(InvalidStateError, match="allowed box"):
        vec(2).reset(seed=0, options={"init_state": state})


def test_many_threads_step_a_large_batch() -> None:
    envs = vec(2048, threads=100)
    envs.reset(seed=0)
    one = vec(2048, threads=1)
    one.reset(seed=0)
    for t in range(3):
        a = np.full(2048, t % 9)
        np.testing.assert_array_equal(envs.step(a)[0], one.step(a)[0])


HUGE_OR_TINY = [
    {"dt": 1e-308},
    {"max_time": 1.7e308},
    {"max_time": float("nan")},
    {"dt": 0.0},
    {"dt": float("inf")},
    {"dt": 10**400},
]


@pytest.mark.parametrize("kw", HUGE_OR_TINY)
def test_huge_tiny_and_nan_times_are_two_link_errors(kw: dict) -> None:
    calls = {
        "env": lambda: twolink_ve.TwoLinkVEEnv(**kw),
        "vector env": lambda: vec(2, **kw),
        "learn": lambda: twolink_ve.learn(trials=1, **kw),
        "evaluate_genome": lambda: twolink_ve.evaluate_genome("0007845", trials=1, **kw),
    }
    for name, call in calls.items():
        with pytest.raises(InvalidParameterError, match=r"dt|max_time") as e:
            call()
        assert type(e.value).__module__ == "twolink_ve", name


def test_numpy_integer_seeds_are_seeds() -> None:
    a, b = vec(2, start_noise=0.1), vec(2, start_noise=0.1)
    np.testing.assert_array_equal(a.reset(seed=np.int64(3))[0], b.reset(seed=3)[0])
    np.testing.assert_array_equal(a.states(), b.states())
    a.reset(seed=[np.uint32(4), np.int8(5)])
    b.reset(seed=[4, 5])
    np.testing.assert_array_equal(a.states(), b.states())
    e, f = (twolink_ve.TwoLinkVEEnv(start_noise=0.1) for _ in range(2))
    e.reset(seed=np.int64(7))
    f.reset(seed=7)
    np.testing.assert_array_equal(e.state, f.state)


@pytest.mark.parametrize(
    "seed", [-1, np.int64(-3), 1.5, "3", b"3", True, np.float64(2.0), object(), [1, -1], [1, "a"]]
)
def test_a_seed_that_is_not_a_natural_number_is_refused_in_words(seed: object) -> None:
    envs: list[object] = [vec(2)]
    if not isinstance(seed, list):
        envs.append(twolink_ve.TwoLinkVEEnv())
    for env in envs:
        with pytest.raises(InvalidParameterError, match="invalid seed") as e:
            env.reset(seed=seed)  # type: ignore[attr-defined]
        assert "expected" in str(e.value) and "integer >= 0" in str(e.value), e.value


def _race(*jobs: object, rounds: int = 20) -> list[BaseException]:
    """Runs the jobs on threads of their own at once; returns every exception raised. A
    round in which the threads happened not to overlap (a loaded machine may run one to its
    end first) is run again, up to ``rounds`` times."""
    import threading

    errors: list[BaseException] = []

    def run(job: object, times: int) -> None:
        for _ in range(times):
            try:
                job()  # type: ignore[operator]
            except Exception as e:  # every kind is recorded and checked by the caller
                errors.append(e)

    for _ in range(rounds):
        threads = [threading.Thread(target=run, args=job) for job in jobs]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        if errors:
            break
    return errors


def _assert_all_shared_errors(errors: list[BaseException]) -> None:
    assert errors, "the race never happened: make the jobs longer"
    for e in errors:
        assert isinstance(e, TwoLinkError), repr(e)
        assert "not shared between threads" in str(e)


def test_an_env_used_from_two_threads_raises_a_two_link_error() -> None:
    envs = vec(4096, threads=1)
    envs.reset(seed=0)
    actions = np.zeros(4096, dtype=np.int64)
    errors = _race(
        (lambda: envs.step(actions), 200),
        (lambda: (envs.states(), envs.reset_to(0, [0.1, 0.1, 0.0, 0.0])), 2000),
    )
    _assert_all_shared_errors(errors)
    env = twolink_ve.TwoLinkVEEnv(render_mode="rgb_array", render_size=(4096, 4096))
    env.reset(seed=0)

    def step() -> None:
        if any(env.step(0)[2:4]):
            env.reset()

    _assert_all_shared_errors(_race((env.render, 4), (step, 20_000)))


def test_reading_an_env_while_its_action_converts_is_no_crash() -> None:
    # An action NumPy converts by calling back into Python (a torch tensor, an object with
    # __array__) may let another thread run, here the env's own reads, while the step waits.
    env = twolink_ve.TwoLinkVEEnv(actions="continuous")
    env.reset(seed=0)
    seen = []

    class Torques:
        def __array__(self, dtype=None, copy=None):
            seen.append(env.state)
            return np.array([0.5, -0.5], dtype=dtype)

    for _ in range(3):
        env.step(Torques())
    assert len(seen) == 3 and not np.array_equal(seen[0], seen[2])
    envs = twolink_ve.TwoLinkVEVectorEnv(2, actions="continuous")
    envs.reset(seed=0)

    class Rows:
        def __array__(self, dtype=None, copy=None):
            seen.append(envs.states())
            return np.zeros((2, 2), dtype=dtype)

    envs.step(Rows())
    assert len(seen) == 4


def _ended_env(**kw: object) -> twolink_ve.TwoLinkVEEnv:
    env = twolink_ve.TwoLinkVEEnv(**kw)
    env.reset(seed=0)
    while True:
        _, _, term, trunc, _ = env.step(0)
        if term or trunc:
            return env


@pytest.mark.parametrize(
    "kw",
    [
        {"genome": "0007845"},  # success at step 2800
        {"genome": "0000000", "max_time": 0.05},  # truncated
        {"actions": "table8", "stiffness": (0.0, 0.0), "max_time": 100.0, "dt": 0.01},
    ],
)
def test_a_step_after_the_end_asks_for_a_reset(kw: dict) -> None:
    env = _ended_env(**kw)
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        env.step(0)
    env.reset()
    env.step(0)


def test_rk4_observations_stay_inside_the_box() -> None:
    for integrator in ("semi-implicit-euler", "rk4"):
        for dt in (0.001, 0.01, 0.05, 0.1):
            for damping in ((0.0, 0.0), (0.7, 0.8), (0.9, 0.9)):
                env = twolink_ve.TwoLinkVEEnv(
                    integrator=integrator,
                    dt=dt,
                    damping=damping,
                    obs_mode="continuous",
                    actions="continuous",
                    start_noise=0.1,
                )
                env.reset(seed=0)
                for trial in range(20):
                    tau = [(0.5, 0.5), (-0.5, 0.5), (0.5, -0.5), (-0.5, -0.5)][trial % 4]
                    while True:
                        obs, _, term, trunc, _ = env.step(tau)
                        where = (integrator, dt, damping, obs, env.observation_space)
                        assert env.observation_space.contains(obs), where
                        if term or trunc:
                            env.reset()
                            break


@pytest.mark.parametrize(
    "kw",
    [
        {"damping": (1e300, 0.0)},
        {"stiffness": (1e306, 1e306)},
        {"dt": 1e30, "max_time": 1e31},
        {"dt": 1e200, "max_time": 1e201},
    ],
)
def test_a_body_and_time_step_that_could_reach_nan_are_refused(kw: dict) -> None:
    # One step of these would overflow (and soon be NaN, which has no bin): refused at once,
    # naming the body as well as the time step (either may be the one set).
    body = r"stiffness \(k1, k2\) = \(.+\) N·m/rad, damping \(c1, c2\) = \(.+\) N·m·s/rad"
    for integrator in ("semi-implicit-euler", "rk4"):
        match = rf"`dt` = .* s is too long for the body \({body}\) with {integrator}.*float32"
        with pytest.raises(InvalidParameterError, match=match):
            twolink_ve.TwoLinkVEEnv(integrator=integrator, **kw)
        with pytest.raises(InvalidParameterError, match=match):
            vec(2, integrator=integrator, **kw)
    with pytest.raises(InvalidParameterError, match=r"= \(1e306, 1e306\) N·m/rad"):
        twolink_ve.TwoLinkVEEnv(stiffness=(1e306, 1e306))


def test_a_time_limit_of_a_wrong_step_count_names_both_values() -> None:
    # Either may be the one set: dt alone (max_time is the default), or max_time alone.
    for kw, shown in (
        ({"dt": 1e-300}, r"10 s at `dt` = 1e-300 s: about 1\.00e301 steps"),
        ({"max_time": 1e7}, "10000000 s at `dt` = 0.001 s: 10000000000 steps"),
        ({"dt": 20.0}, "10 s at `dt` = 20 s: 0.5 steps"),
    ):
        with pytest.raises(InvalidParameterError, match=rf"`max_time` = {shown}") as e:
            twolink_ve.TwoLinkVEEnv(**kw)
        assert "of dt, expected from 1 to 4294967295" in str(e.value)
        with pytest.raises(InvalidParameterError, match="expected from 1 to 4294967295"):
            twolink_ve.learn(trials=1, **kw)


def test_a_tampered_pickle_is_refused() -> None:
    import pickle

    env = twolink_ve.TwoLinkVEEnv()
    env.reset(seed=0)
    env.step(3)
    good = env.__getstate__()
    state, steps, rng, has_reset, last = good["_core"]
    for snapshot in (
        ([0.0, 5.0, 0.0, 0.0], steps, rng, has_reset, last),  # outside the box, running
        ([0.0, float("nan"), 0.0, 0.0], steps, rng, has_reset, last),
        (state, 20_000, rng, has_reset, last),  # past the time limit
        (state, steps, rng, has_reset, "exploded"),
        ("abcd", steps, rng, has_reset, last),
        (state, "3", rng, has_reset, last),
        (state, steps, -1, has_reset, last),
        (state, steps, rng, has_reset),
        None,
    ):
        d = dict(good, _core=snapshot)
        blob = pickle.dumps(env)
        restored = pickle.loads(blob)
        with pytest.raises(TwoLinkError):
            restored.__setstate__(dict(d))
    bad = dict(good, _core_kwargs={"dt": "fast"})
    with pytest.raises(TwoLinkError):
        pickle.loads(pickle.dumps(env)).__setstate__(bad)
    # The untampered state restores and continues as the original does.
    copy = pickle.loads(pickle.dumps(env))
    np.testing.assert_array_equal(copy.step(4)[0], env.step(4)[0])


def _messages() -> list[str]:
    env = twolink_ve.TwoLinkVEEnv()
    env.reset(seed=0)
    v = vec(2)
    v.reset(seed=0)
    tries = [
        lambda: env.step(9),
        lambda: v.step([0, 9]),
        lambda: twolink_ve.TwoLinkVEEnv(frame_skip=0),
        lambda: twolink_ve.TwoLinkVEEnv(render_size=(8, 8)),
        lambda: vec(0),
        lambda: vec(2, threads=1000),
        lambda: twolink_ve.TwoLinkVEEnv(genome="2007845"),
        lambda: twolink_ve.learn(trials=0),
        lambda: twolink_ve.trainers.evaluate_genomes(np.zeros((1, 7)) + 0.5, ""),
    ]
    out = []
    for t in tries:
        try:
            t()
        except TwoLinkError as e:
            out.append(str(e))
    return out


def test_ranges_are_said_in_words() -> None:
    import re

    msgs = _messages()
    assert len(msgs) == 9, msgs
    for m in msgs:
        assert not re.search(r"\d\s*\.\.=?\s*\d", m), m
    joined = "\n".join(msgs)
    assert "an integer from 0 to 8" in joined
    assert "an integer from 1 to 4294967295" in joined
    assert "from 0 to 1" in joined


def _learn(**kw: object) -> object:
    return twolink_ve.learn(trials=kw.pop("trials", 3), **kw)


def _genome(**kw: object) -> object:
    return twolink_ve.evaluate_genome("0007845", **kw)


def _render_width(width: object) -> object:
    return twolink_ve.TwoLinkVEEnv(render_mode="rgb_array", render_size=(width, 64))


@pytest.mark.parametrize(
    ("call", "name", "values"),
    [
        (_learn, "trials", [-1, 0, 2**32, 2**70]),
        (lambda **kw: _learn(budget=kw["budget"]), "budget", [-1, 0, 2**70]),
        (lambda **kw: _learn(budget=10, **kw), "greedy_every", [-1, 0, 2**70]),
        (twolink_ve.Evolution, "population", [-1, 0, 2**20 + 1, 2**70]),
        (twolink_ve.Evolution, "generations", [-1, 0, 2**70]),
        (twolink_ve.Evolution, "trials", [-1, 0, 10**7 + 1, 2**32, 2**70]),
        (twolink_ve.Evolution, "threads", [-1, 1025, 2**70]),
        (_genome, "trials", [-1, 0, 10**7 + 1, 2**70]),
        (_render_width, "width", [-1, 0, 15, 4097, 2**70, 64.5]),
    ],
)
def test_one_argument_states_one_range_whatever_the_bad_value(
    call: object, name: str, values: list[int]
) -> None:
    # A negative or huge integer does not fit the core's type and is refused by the binding;
    # a value that fits but is out of range is refused later. Both must say the same range,
    # or the user is told one range and then refused inside it.
    expected = set()
    for v in values:
        with pytest.raises(InvalidParameterError) as e:
            call(**{name: v})  # type: ignore[operator]
        msg = str(e.value)
        assert f"`{name}` = {v}" in msg, msg
        expected.add(msg.split("expected", 1)[1])
    assert len(expected) == 1, expected


@pytest.mark.parametrize(
    "state",
    [
        [10**400, 0, 0, 0],
        ["0.1", "0", "0", "0"],
        np.array(["0.1", "0", "0", "0"]),
        np.array([0.1 + 5j, 0, 0, 0]),
        np.array(["0.1", 0, 0, 0], dtype=object),
    ],
    ids=["beyond-float", "text", "text-array", "complex", "object-text"],
)
def test_a_start_that_is_no_four_real_numbers_is_refused_by_both_envs(state: object) -> None:
    """The vector env reads a start as the single env does: text is no number, an imaginary
    part is not dropped, an integer beyond the float range is named."""
    env = twolink_ve.TwoLinkVEEnv()
    env.reset(seed=0)
    with pytest.raises(InvalidStateError, match="invalid state"):
        env.reset(options={"init_state": state})
    envs = vec(2)
    envs.reset(seed=0)
    with pytest.raises(InvalidStateError, match="init_state"):
        envs.reset(options={"init_state": state})
    with pytest.raises(InvalidStateError, match="init_state"):
        envs.reset(options={"init_state": state, "reset_mask": np.array([True, False])})


@pytest.mark.parametrize("body", [["0.5", "0"], np.array(["0.5", "0"]), [0.5 + 1j, 0]])
def test_a_body_that_is_no_real_numbers_is_refused_by_both_envs(body: object) -> None:
    with pytest.raises(InvalidParameterError, match="stiffness"):
        twolink_ve.TwoLinkVEEnv(stiffness=body)
    with pytest.raises(InvalidParameterError, match="stiffness"):
        vec(2, stiffness=body)


@pytest.mark.parametrize("name", ["copy", "infos"])
@pytest.mark.parametrize("value", ["no", "False", 1, np.zeros((3, 2)), None])
def test_the_vector_env_switches_take_a_bool(name: str, value: object) -> None:
    with pytest.raises(InvalidParameterError, match=f"(?s)`{name}`.*expected True or False"):
        vec(2, **{name: value})
    assert getattr(vec(2, **{name: np.bool_(False)}), name) is False


def test_a_render_mode_that_is_no_string_is_refused_in_words() -> None:
    for env in (twolink_ve.TwoLinkVEEnv, vec):
        with pytest.raises(InvalidParameterError, match="render_mode"):
            env(render_mode=np.array(["a", "b"]))


def test_a_refused_reset_changes_nothing_on_the_single_env() -> None:
    """As on the vector env: a refused reset with a seed leaves the generator as it was, so
    that the next reset is the one it would have been."""
    a, b = twolink_ve.TwoLinkVEEnv(start_noise=0.1), twolink_ve.TwoLinkVEEnv(start_noise=0.1)
    a.reset(seed=0)
    b.reset(seed=0)
    with pytest.raises(InvalidStateError):
        a.reset(seed=5, options={"init_state": [0.9, 0, 0, 0]})
    with pytest.raises(InvalidParameterError):
        a.reset(seed=5, options={"start": 1})
    assert a.np_random_seed == 0
    np.testing.assert_array_equal(a.reset()[0], b.reset()[0])
    np.testing.assert_array_equal(a.state, b.state)


def test_a_malformed_vector_env_pickle_is_an_invalid_state() -> None:
    envs = vec(3)
    envs.reset(seed=0)
    good = envs.__getstate__()
    bad = [
        {k: v for k, v in good.items() if k != "_core"},
        {k: v for k, v in good.items() if k != "_core_kwargs"},
        dict(good, _core=None),
        dict(good, _core_kwargs={**good["_core_kwargs"], "speed": 3}),
        dict(good, _core_kwargs=None),
        None,
    ]
    for d in bad:
        blank = object.__new__(twolink_ve.TwoLinkVEVectorEnv)
        with pytest.raises(InvalidStateError, match="vector env"):
            blank.__setstate__(d)  # type: ignore[arg-type]


def test_a_vector_call_between_the_native_calls_of_another_is_refused() -> None:
    """A step is several native calls (the step, its infos, a same-step reset): another
    thread's call must not land between them, where each native call alone would let it."""
    import threading

    envs = vec(2, autoreset_mode="Disabled", max_time=0.002)
    envs.reset(seed=0)
    core, inside, go_on = envs._core, threading.Event(), threading.Event()

    class Paused:
        def __getattr__(self, name: str) -> object:
            return getattr(core, name)

        def fill_info(self, *args: object) -> object:
            inside.set()
            go_on.wait(10)
            return core.fill_info(*args)

    envs._core = Paused()
    actions = np.zeros(2, dtype=np.int64)
    first = threading.Thread(target=lambda: envs.step(actions))
    first.start()
    try:
        assert inside.wait(10)
        for call in (
            lambda: envs.step(actions),
            lambda: envs.reset(seed=1),
            lambda: envs.reset_to(0, [0.1, 0.1, 0.0, 0.0]),
            lambda: envs.set_body(0, (0.1, 0.1), (0.1, 0.1)),
            envs.render,
            envs.__getstate__,
        ):
            with pytest.raises(TwoLinkError, match="not shared between threads"):
                call()
    finally:
        go_on.set()
        first.join()
    envs._core = core
    assert envs.times().tolist() == [0.001, 0.001]
    envs.step(actions)


def test_the_envs_own_buffer_given_back_as_actions_is_refused_in_words() -> None:
    """With ``copy=False`` the returned arrays are the env's own: given back as the actions
    they would be written while read."""
    envs = vec(2, obs_mode="index", observe="none", copy=False)
    obs, _ = envs.reset(seed=0)
    with pytest.raises(InvalidActionError, match=r"copy=False.*obs\.copy\(\)"):
        envs.step(obs)
    envs.step(obs.copy())


def test_an_unsigned_action_beyond_int64_is_named_as_given() -> None:
    envs = vec(2)
    envs.reset(seed=0)
    for big in (2**63, 2**64 - 1):
        with pytest.raises(InvalidActionError, match=str(big)):
            envs.step(np.array([big, 0], dtype=np.uint64))
    envs.step(np.array([8, 0], dtype=np.uint64))


@pytest.mark.parametrize(
    ("call", "func", "name"),
    [
        (lambda v: twolink_ve._core.learn(trials=1, foo=v), "learn", "foo"),
        (lambda v: twolink_ve._core.evaluate_genome("0007845", bar=v), "evaluate_genome", "bar"),
        (lambda v: twolink_ve._core.CoreEnv(speed=v), "CoreEnv.__new__", "speed"),
        (lambda v: twolink_ve._core.CoreBatch(2, speed=v), "CoreBatch.__new__", "speed"),
    ],
)
@pytest.mark.parametrize("value", [1, None])
def test_the_native_option_readers_refuse_an_unknown_option_as_python_does(
    call, func, name, value
) -> None:
    # Even as None, which every known option takes for its default.
    with pytest.raises(
        TypeError, match=rf"^{func}\(\) got an unexpected keyword argument '{name}'$"
    ):
        call(value)
