"""Registration, spaces, the manual and the stub."""

from __future__ import annotations

import ast
import inspect
import pathlib
import subprocess
import sys
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import twolink_ve
from twolink_ve import _core


def test_make_registers_the_env_and_its_vector_env() -> None:
    env = gym.make("TwoLinkVE-v0")
    assert env.spec is not None
    # The episode's length is the env's own `max_time`: no TimeLimit of a fixed step count.
    assert env.spec.max_episode_steps is None
    assert env.spec.vector_entry_point == "twolink_ve.vector:TwoLinkVEVectorEnv"
    assert isinstance(env.unwrapped, twolink_ve.TwoLinkVEEnv)


def test_make_with_module_prefix_needs_no_import() -> None:
    code = (
        "import gymnasium as gym; e = gym.make('twolink_ve:TwoLinkVE-v0');"
        "print(type(e.unwrapped).__name__)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "TwoLinkVEEnv"


def test_default_is_the_paper_comparison_task() -> None:
    env = gym.make("TwoLinkVE-v0")
    assert env.observation_space == gym.spaces.MultiDiscrete([10, 10, 10, 10])
    assert env.action_space == gym.spaces.Discrete(9)
    assert env.unwrapped.body == {"k1": 0.0, "k2": 0.0, "c1": 0.0, "c2": 0.0}
    obs, info = env.reset(seed=0)
    # q1 = q2 = π/6 ≈ 0.524 rad: bin 8 ([0.5, 0.7)); rates 0: bin 5.
    assert obs.tolist() == [8, 8, 5, 5]
    np.testing.assert_allclose(info["state"], [np.pi / 6, np.pi / 6, 0.0, 0.0], rtol=1e-15)
    assert info["time"] == 0.0 and info["outcome"] == twolink_ve.Outcome.RUNNING
    assert type(info["outcome"]) is int  # batches as int64 on Gymnasium's vector paths
    table = env.unwrapped.torque_table
    assert table.shape == (9, 2) and table[5].tolist() == [0.3, -0.3]


@pytest.mark.parametrize(
    ("kwargs", "obs_space", "act_space"),
    [
        ({"obs_mode": "index"}, gym.spaces.Discrete(10_000), gym.spaces.Discrete(9)),
        (
            {"obs_mode": "index", "observe": "angles", "actions": "table5"},
            gym.spaces.Discrete(100),
            gym.spaces.Discrete(100),
        ),
        (
            {"genome": "0007845", "obs_mode": "index"},
            gym.spaces.Discrete(1),
            gym.spaces.Discrete(1),
        ),
        (
            {"genome": "1,1,1,0,0,0,0", "obs_mode": "discrete"},
            gym.spaces.MultiDiscrete([10] * 4),
            gym.spaces.Discrete(100),
        ),
        (
            {"obs_mode": "continuous", "observe": "rates", "actions": "continuous"},
            gym.spaces.Box(-1.5437402, 1.3437401, (2,), np.float32),
            gym.spaces.Box(-0.5, 0.5, (2,), np.float32),
        ),
    ],
)
def test_spaces(kwargs: dict, obs_space: gym.Space, act_space: gym.Space) -> None:
    env = gym.make("TwoLinkVE-v0", **kwargs)
    if isinstance(obs_space, gym.spaces.Box):
        assert env.observation_space.shape == obs_space.shape
        np.testing.assert_allclose(env.observation_space.low, obs_space.low, rtol=1e-6)
        np.testing.assert_allclose(env.observation_space.high, obs_space.high, rtol=1e-6)
    else:
        assert env.observation_space == obs_space
    assert env.action_space == act_space


def test_genome_sets_body_observation_and_actions() -> None:
    env = gym.make("TwoLinkVE-v0", genome="0007845").unwrapped
    assert env.body == pytest.approx({"k1": 0.4, "k2": 0.5, "c1": 0.7, "c2": 0.8})
    assert env.genome == (0, 0, 0, 7, 8, 4, 5)
    same = gym.make("TwoLinkVE-v0", genome=[0, 0, 0, 7, 8, 4, 5]).unwrapped
    assert same.body == env.body
    g = twolink_ve.Genome.parse("0,0,0,7,8,4,5")
    assert (g.observe, g.actions, g.stiffness, g.damping) == (
        "none",
        "none",
        (0.4, 0.5),
        (0.7, 0.8),
    )
    assert str(g) == "0007845"


def test_manual_has_gymnasium_sections() -> None:
    doc = inspect.getdoc(twolink_ve.TwoLinkVEEnv) or ""
    for section in (
        "## Description",
        "## Action Space",
        "## Observation Space",
        "## Rewards",
        "## Starting State",
        "## Episode End",
        "## Arguments",
        "## Version History",
        "## References",
    ):
        assert section in doc, section
    for assumption in (
        "the spring acts on the angle",
        "the inertia matrix is symmetric",
        "uniform links",
        "thin rods",
        "semi-implicit Euler",
        "a trial ends after 10 s",
        "the state index",
    ):
        assert f"**{assumption}**" in doc


def test_metadata() -> None:
    md = twolink_ve.TwoLinkVEEnv.metadata
    assert set(md["render_modes"]) == {"human", "rgb_array"}
    assert md["render_fps"] > 0


def test_stub_is_honest() -> None:
    """Every public name of the native module is in _core.pyi and vice versa, and the
    classes' methods match (the stub's TypedDicts of records exist only for type checkers)."""
    stub = pathlib.Path(twolink_ve.__file__).with_name("_core.pyi").read_text()
    tree = ast.parse(stub)
    names: dict[str, set[str] | None] = {}
    typed = {"TypedDict"}  # and the stub's TypedDicts, which others extend
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and any(
            isinstance(b, ast.Name) and b.id in typed for b in node.bases
        ):
            typed.add(node.name)
            continue
        if isinstance(node, ast.ClassDef):
            names[node.name] = {
                n.name for n in node.body if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)
            }
        elif isinstance(node, ast.FunctionDef):
            names[node.name] = None
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names[node.target.id] = None
    public = {n for n in dir(_core) if not n.startswith("_")} | {"__version__"}
    assert {n for n in names if not n.startswith("_") or n == "__version__"} == public
    for cls, methods in names.items():
        obj = getattr(_core, cls)
        if methods is not None and not issubclass(obj, BaseException):
            actual = {m for m in vars(obj) if not m.startswith("__") or m in methods}
            assert methods - {"__init__"} <= actual | {"__new__"}, cls
            assert {m for m in actual if not m.startswith("_")} <= methods, cls
    assert (pathlib.Path(twolink_ve.__file__).parent / "py.typed").exists()


def test_top_level_exports() -> None:
    """The ask/tell drivers' classes come from the top-level package too (the same objects
    as in twolink_ve.trainers), and every name in __all__ exists."""
    from twolink_ve import Evolution, RunDir, trainers

    assert (Evolution, RunDir) == (trainers.Evolution, trainers.RunDir)
    assert {"Evolution", "RunDir"} <= set(twolink_ve.__all__)
    assert all(hasattr(twolink_ve, name) for name in twolink_ve.__all__)
    assert len(set(twolink_ve.__all__)) == len(twolink_ve.__all__)
    assert Evolution(population=4, seed=0).ask().shape == (4, 7)


def test_outcome_codes_are_exported_ints() -> None:
    assert [int(o) for o in twolink_ve.Outcome] == [0, 1, 2]
    assert [o.name for o in twolink_ve.Outcome] == ["RUNNING", "SUCCESS", "FAILURE"]
    env = gym.make("TwoLinkVE-v0")
    env.reset(seed=0, options={"init_state": [0.0, 0.0, 0.0, 0.0]})
    *_, info = env.step(0)
    assert info["outcome"] == twolink_ve.Outcome.SUCCESS and type(info["outcome"]) is int
    env.reset(seed=0, options={"init_state": [0.6999, 0.0, 0.69, 0.0]})
    *_, info = env.step(4)
    assert info["outcome"] == twolink_ve.Outcome.FAILURE


def test_every_module_imports_without_starting_work(tmp_path: pathlib.Path) -> None:
    # Documentation tools and `pytest --doctest-modules` import every module, `__main__` ones
    # included; an import must define things, never start a run or write a folder.
    import pkgutil

    names = [m.name for m in pkgutil.walk_packages(twolink_ve.__path__, "twolink_ve.")]
    assert "twolink_ve.evolve.__main__" in names
    code = "import importlib, sys\nfor n in sys.argv[1:]:\n    importlib.import_module(n)\n"
    out = subprocess.run(
        [sys.executable, "-c", code, *names],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout == ""
    assert list(tmp_path.iterdir()) == []


def _steps_to_truncation(step: Any, n: int = 20_000) -> int:
    for i in range(1, n + 1):
        if step():
            return i
    raise AssertionError(f"no truncation in {n} steps")


@pytest.mark.parametrize("frame_skip", [1, 3])
def test_an_episode_lasts_max_time_on_every_path(frame_skip: int) -> None:
    """Longer than the default 10 s (10 000 steps of 1 ms): gym.make, make_vec and the SB3
    vector envs all end the episode where the env's own `max_time` ends it."""
    from twolink_ve.baselines.vec_env import NativeVecEnv, make_dummy_vec_env

    kw = {"actions": "none", "max_time": 12.0 * frame_skip, "frame_skip": frame_skip}
    want = 12_000
    env = gym.make("TwoLinkVE-v0", **kw)
    env.reset(seed=0)
    assert _steps_to_truncation(lambda: env.step(0)[3]) == want
    vec = gym.make_vec("TwoLinkVE-v0", 2, vectorization_mode="vector_entry_point", **kw)
    vec.reset(seed=0)
    zeros = np.zeros(2, np.int64)
    assert _steps_to_truncation(lambda: vec.step(zeros)[3][0]) == want
    for sb3 in (NativeVecEnv(2, kw), make_dummy_vec_env(2, kw)):
        sb3.reset()
        assert _steps_to_truncation(lambda v=sb3: v.step(zeros)[2][0]) == want  # done
    # A limit asked for is still a TimeLimit's.
    short = gym.make("TwoLinkVE-v0", max_episode_steps=50, **kw)
    short.reset(seed=0)
    assert _steps_to_truncation(lambda: short.step(0)[3]) == 50
