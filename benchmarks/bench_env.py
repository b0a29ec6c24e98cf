"""Steps per second of TwoLinkVE's envs against Gymnasium's and EnvPool's, side by side.

Run from the repository root after ``pip install -e ".[test,bench]"``::

    .venv/bin/python benchmarks/bench_env.py            # writes benchmarks/results/env_speed.*

Everything is measured in one run on one machine, so the ratios are what to read. Each
figure is the best of ``--repeats`` timed windows of at least ``--seconds`` each, after a
warm-up; actions come from a fixed, pre-drawn sequence so that sampling is not timed.

Single env, through ``gym.make`` (OrderEnforcing, PassiveEnvChecker; Gymnasium's own envs
add a TimeLimit, which TwoLinkVE-v0 does not need): ``TwoLinkVE-v0`` against ``Acrobot-v1``
(also a two-link arm) and against a no-op env with the same spaces and wrappers (the floor
any Python env pays); with continuous torques and state (what SAC and TD3 use) against
``Pendulum-v1``. Vector envs, 1 … 65 536 sub-envs: the native one (``copy=False``,
``copy=True``, ``infos=False`` for the cost of the info arrays in the same run, continuous)
against ``SyncVectorEnv`` of ``Acrobot-v1``, CartPole-v1's own NumPy vector env and
EnvPool's ``Acrobot-v1`` (if installed).
"""

from __future__ import annotations

import argparse
import csv
import os
import pathlib
import platform
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from machine import RESULTS, cores, cpu_model, table_head, utc_now

import twolink_ve

try:
    import envpool
except ImportError:
    envpool = None
SIZES = [1, 4, 16, 64, 256, 1024, 4096, 16384, 65536]
CONTINUOUS = {"actions": "continuous", "obs_mode": "continuous"}
CONT = "TwoLinkVE-v0 (continuous torques and state)"


class NoOpEnv(gym.Env):
    """The cheapest possible env with TwoLinkVE's default spaces."""

    metadata = {"render_modes": []}

    def __init__(self) -> None:
        self.observation_space = gym.spaces.MultiDiscrete([10, 10, 10, 10])
        self.action_space = gym.spaces.Discrete(9)
        self._obs = np.array([8, 8, 5, 5], dtype=np.int64)
        self._info: dict[str, Any] = {}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return self._obs, self._info

    def step(self, action):
        return self._obs, 0.0, False, False, self._info


@dataclass
class Row:
    kind: str
    env: str
    num_envs: int
    steps_per_s: float

    @property
    def ns_per_step(self) -> float:
        return 1e9 / self.steps_per_s


def timed(step: Callable[[int], None], batch: int, seconds: float, repeats: int) -> float:
    """Best steps/s over ``repeats`` windows; ``step(i)`` advances every sub-env once."""
    i = 0
    end = time.perf_counter() + min(0.2, seconds)
    while time.perf_counter() < end:  # warm-up
        step(i)
        i += 1
    best = 0.0
    for _ in range(repeats):
        n = 0
        t0 = time.perf_counter()
        while True:
            for _ in range(16):
                step(i)
                i += 1
            n += 16
            el = time.perf_counter() - t0
            if el >= seconds:
                break
        best = max(best, n * batch / el)
    return best


def single(env_id: str, seconds: float, repeats: int, **kw: Any) -> float:
    env = gym.make(env_id, **kw)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    space = env.action_space
    if isinstance(space, gym.spaces.Box):  # torques as a policy gives them: float32 arrays
        actions = list(
            rng.uniform(space.low, space.high, (4096, *space.shape)).astype(space.dtype)
        )
    else:
        actions = [int(a) for a in rng.integers(0, int(space.n), 4096)]

    def step(i: int) -> None:
        _, _, term, trunc, _ = env.step(actions[i & 4095])
        if term or trunc:
            env.reset()

    return timed(step, 1, seconds, repeats)


def vector(
    make: Callable[[int], Any],
    n: int,
    n_actions: int,
    seconds: float,
    repeats: int,
    dtype=np.int64,
):
    envs = make(n)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    space = envs.action_space
    if isinstance(space, gym.spaces.Box):
        acts = [rng.uniform(space.low, space.high).astype(space.dtype) for _ in range(8)]
    else:
        acts = [rng.integers(0, n_actions, n).astype(dtype) for _ in range(8)]

    def step(i: int) -> None:
        envs.step(acts[i & 7])

    rate = timed(step, n, seconds, repeats)
    envs.close()
    return rate


def info_cost(n: int = 4096, repeats: int = 20, k: int = 100) -> tuple[float, float]:
    """Thread CPU time per step (s) of the native vector env at ``n`` sub-envs on one thread,
    with and without the info arrays, alternating the two: CPU time, unlike wall time, does
    not count the waits a machine shared with other work adds, so the ratio holds on it."""
    envs = {
        infos: twolink_ve.TwoLinkVEVectorEnv(n, copy=False, threads=1, infos=infos)
        for infos in (True, False)
    }
    acts = np.random.default_rng(0).integers(0, 9, n)
    best = {True: float("inf"), False: float("inf")}
    for e in envs.values():
        e.reset(seed=0)
    for _ in range(repeats):
        for infos, e in envs.items():
            t0 = time.thread_time()
            for _ in range(k):
                e.step(acts)
            best[infos] = min(best[infos], (time.thread_time() - t0) / k)
    return best[True], best[False]


def load() -> str:
    return " / ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "?"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    # Many short windows rather than a few long ones: on a shared machine the best of them
    # is more likely to be a stretch that other work did not disturb.
    p.add_argument("--seconds", type=float, default=0.2, help="length of one timed window (s)")
    p.add_argument("--repeats", type=int, default=10, help="timed windows per figure (best kept)")
    p.add_argument("--max-sync", type=int, default=256, help="largest SyncVectorEnv measured")
    p.add_argument("--sizes", type=int, nargs="*", default=SIZES)
    p.add_argument("--out", type=pathlib.Path, default=RESULTS)
    p.add_argument("--note", default="", help="a remark to print under the table's header")
    a = p.parse_args()
    # The no-op env gets TwoLinkVE-v0's wrappers, whichever build is measured.
    limit = gym.spec("TwoLinkVE-v0").max_episode_steps
    gym.register("BenchNoOp-v0", entry_point=NoOpEnv, max_episode_steps=limit)
    a.load_at_start = load()
    print(f"load average at the start: {a.load_at_start}")
    rows: list[Row] = []

    def add(kind: str, env: str, n: int, rate: float) -> None:
        rows.append(Row(kind, env, n, rate))
        print(f"{kind:7s} {env:38s} {n:6d} {rate:14,.0f} steps/s", flush=True)

    for name, env_id, kw in [
        ("TwoLinkVE-v0", "TwoLinkVE-v0", {}),
        ("TwoLinkVE-v0 (obs_mode=index)", "TwoLinkVE-v0", {"obs_mode": "index"}),
        ("Acrobot-v1", "Acrobot-v1", {}),
        ("no-op env, same wrappers", "BenchNoOp-v0", {}),
        (CONT, "TwoLinkVE-v0", CONTINUOUS),
        ("Pendulum-v1", "Pendulum-v1", {}),
    ]:
        add("single", name, 1, single(env_id, a.seconds, a.repeats, **kw))

    def vec(env_id: str, mode: str = "vector_entry_point", **kw: Any) -> Callable[[int], Any]:
        return lambda n: gym.make_vec(env_id, num_envs=n, vectorization_mode=mode, **kw)

    def native(copy: bool, infos: bool = True, **kw: Any) -> Callable[[int], Any]:
        return vec("TwoLinkVE-v0", copy=copy, infos=infos, **kw)

    def pool(n: int) -> Any:
        return envpool.make("Acrobot-v1", env_type="gymnasium", num_envs=n)

    sync = vec("Acrobot-v1", "sync")
    # Each vector env: its row, how to make it and its actions (0: torques, a Box).
    vectors = [
        ("TwoLinkVE-v0 native (copy=False)", native(False), 9),
        ("TwoLinkVE-v0 native (copy=False, infos=False)", native(False, infos=False), 9),
        ("TwoLinkVE-v0 native (copy=True)", native(True), 9),
        ("TwoLinkVE-v0 native (copy=False, continuous)", native(False, **CONTINUOUS), 0),
        ("Acrobot-v1 SyncVectorEnv", sync, 3),
        ("CartPole-v1 NumPy vector env", vec("CartPole-v1"), 2),
        *([("Acrobot-v1 EnvPool", pool, 3)] if envpool is not None else []),
    ]
    for n in a.sizes:
        for name, make, n_actions in vectors:
            if make is not sync or n <= a.max_sync:
                dtype = np.int32 if make is pool else np.int64
                add("vector", name, n, vector(make, n, n_actions, a.seconds, a.repeats, dtype))
    a.info_cost = info_cost()
    print(
        "CPU time per step at 4 096 sub-envs, with / without infos: "
        f"{a.info_cost[0] * 1e6:.1f} / {a.info_cost[1] * 1e6:.1f} µs",
        flush=True,
    )
    write(rows, a)


def write(rows: list[Row], a: argparse.Namespace) -> None:
    a.out.mkdir(parents=True, exist_ok=True)
    with open(a.out / "env_speed.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["kind", "env", "num_envs", "steps_per_s", "ns_per_step"])
        for r in rows:
            w.writerow([r.kind, r.env, r.num_envs, f"{r.steps_per_s:.0f}", f"{r.ns_per_step:.2f}"])

    def get(env: str, n: int = 1) -> float | None:
        return next((r.steps_per_s for r in rows if r.env == env and r.num_envs == n), None)

    fast = "TwoLinkVE-v0 native (copy=False)"
    about = {
        "cpu": cpu_model(),
        "cores": cores(),
        "os": platform.platform(),
        "load average at the start (1, 5, 15 min)": a.load_at_start,
        "load average at the end (1, 5, 15 min)": load(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "gymnasium": gym.__version__,
        "twolink_ve": twolink_ve.__version__,
        "envpool": envpool.__version__ if envpool is not None else "not installed",
    }
    lines = [
        "# Environment speed",
        "",
        f"Made by `benchmarks/bench_env.py` on {utc_now()}"
        f" (`{' '.join(sys.argv[1:]) or 'default arguments'}`): best of {a.repeats} windows of"
        f" {a.seconds} s per figure, all in one run.",
        "",
        *([a.note, ""] if a.note else []),
        *table_head("machine", ""),
        *[f"| {k} | {v} |" for k, v in about.items()],
        "",
        "## Targets",
        "",
        *table_head("target", "measured", "met"),
    ]

    def row(name: str, value: float | None, fmt: str, met: str = "–") -> None:
        """A measured figure's row; one not measured is left out."""
        if value is not None:
            lines.append(f"| {name} | {value:{fmt}} | {met} |")

    def target(name: str, value: float | None, goal: float, fmt: str) -> None:
        """A target's row: met at `goal` or more; one not measured says so."""
        if value is None:
            lines.append(f"| {name} | not measured | – |")
        else:
            row(name, value, fmt, "yes" if value >= goal else "no")

    def ratio(x: float | None, y: float | None) -> float | None:
        return x / y if x and y else None

    one, acro, noop = get("TwoLinkVE-v0"), get("Acrobot-v1"), get("no-op env, same wrappers")
    target("single env ≥ 25× Acrobot-v1", ratio(one, acro), 25, ".1f")
    target("single env ≥ 0.5× the no-op floor", ratio(one, noop), 0.5, ".2f")
    cont, pend = get(CONT), get("Pendulum-v1")
    row("continuous torques and state: single env ÷ Pendulum-v1", ratio(cont, pend), ".1f")
    v4096 = get(fast, 4096)
    target("vector env ≥ 50 M steps/s at 4 096 sub-envs", ratio(v4096, 1e6), 50, ".1f")
    pool = max((r.steps_per_s for r in rows if r.env == "Acrobot-v1 EnvPool"), default=None)
    vs_pool = ratio(v4096, pool)
    target("vector env at 4 096 ≥ 100× EnvPool Acrobot-v1 (its best size)", vs_pool, 100, ".0f")
    infos = ratio(v4096, get("TwoLinkVE-v0 native (copy=False, infos=False)", 4096))
    row("infos cost at 4 096 sub-envs (steps/s with ÷ without, same run; 1 = free)", infos, ".3f")
    with_infos, without = a.info_cost
    cpu = f"CPU time per step with ÷ without: {with_infos * 1e6:.1f} ÷ {without * 1e6:.1f} µs"
    row(
        f"infos cost at 4 096 sub-envs, one thread ({cpu})",
        with_infos / without,
        ".3f",
        "– (opt-out: `infos=False`)",
    )
    flat = ratio(v4096, get(fast, 65536))
    met = "yes" if flat and flat <= 1.25 else "no"
    row("cost per step flat from 4 096 to 65 536 (ratio of ns/step, ≤ 1.25)", flat, ".2f", met)
    lines += [
        "",
        "## Single env (through `gym.make`'s wrappers)",
        "",
        *table_head("env", "steps/s", "ns/step", right=2),
        *[
            f"| {r.env} | {r.steps_per_s:,.0f} | {r.ns_per_step:,.0f} |"
            for r in rows
            if r.kind == "single"
        ],
        "",
        "## Vector envs (steps/s summed over sub-envs)",
        "",
    ]
    envs = list(dict.fromkeys(r.env for r in rows if r.kind == "vector"))
    sizes = sorted({r.num_envs for r in rows if r.kind == "vector"})
    lines += table_head("num_envs", *envs, right=len(envs) + 1)
    for n in sizes:
        cells = (f"{v:,.0f}" if (v := get(e, n)) else "–" for e in envs)
        lines.append(f"| {n:,} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Native vector env: one native call per batch with the GIL released, batches of at"
        f" least {twolink_ve._core.PARALLEL_MIN:,} sub-envs shared between {cores()} threads;"
        " `threads`, `copy` and `infos` as `TwoLinkVEVectorEnv`'s docstring says.",
        "",
    ]
    (a.out / "env_speed.md").write_text("\n".join(lines))
    print(f"wrote {a.out / 'env_speed.md'} and env_speed.csv")


if __name__ == "__main__":
    main()
