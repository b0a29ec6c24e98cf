"""``compare``: the matrix of learners × bodies × seeds on one env-step budget.

Learners: the paper's tabular Q-learner (native, Rust: ``twolink_ve.learn``), PPO, A2C, DQN
and SAC (Stable-Baselines3 through :class:`NativeVecEnv`), and ``passive``: the body alone,
no torque, no learning. Every learner gets the same body, the four variables (q1, q2, q̇1,
q̇2) and the Table 8 actions (SAC: continuous torques in ±0.5 N·m); the tabular learner sees
the Table 4 bins, the deep learners the raw state.

Bodies (genes 4–7 of a genome: c1, c2, k1, k2):

* ``bare`` — k = c = 0: the paper's comparison task (section VII-4);
* ``paper-evolved`` — the body of the paper's best genome ``0007845`` (c = 0.7, 0.8
  N·m·s/rad; k = 0.4, 0.5 N·m/rad), here *with* sensors and the Table 8 actions;
* ``evolve-best`` — the body of ``best.json`` of an ``evolve`` run folder
  (``--evolve-run DIR``); without the flag, the paper's best, in which case it is the same
  body as ``paper-evolved`` and is not run twice.

Budgets: ``budget`` gives every run the same number of env steps at the paper's 1 ms control
step. For the deciding comparison give budgets in **arm time** instead (``arm_time``, seconds
of simulated time per run on the bare arm; ``arm_time_for`` per learner, e.g. DQN and SAC,
which cost more per step; ``evolved_arm_time`` on the evolved bodies) and the deep learners'
control steps (``frame_skips``: 1 is the paper's 1 ms, 10 a 10 ms step). A deep learner at
frame skip k is its own row, ``<learner>-fs<k>``, with budget arm_time / (k · 1 ms) env steps;
the tabular learner and the passive body act every 1 ms as in the paper.

Seeds: ``seeds`` per cell, seeds 0, 1, …; ``seeds_for`` gives some cells more (or fewer).
Files in the output folder: ``compare.json`` (the settings; a resumed compare must match
them, except that it may add seeds: cells are keyed by their seed, so the ones done stay
valid), ``cells/<body>__<learner>__<seed>.json`` (one finished cell each, written
atomically), ``runs/<body>/<env_id>__<algo>__<seed>__<timestamp>/`` (SB3 run folders, see
``train.py``), ``command.txt`` (every invocation), then ``report.md``,
``learning_curves.png`` and ``cells.csv`` (``report.py``). A killed compare resumes where it
stopped: finished cells are kept, an unfinished run folder is removed and its cell rerun;
the result is the same as an uninterrupted run's (same seeds, same code paths).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
import time
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from twolink_ve import ENV_ID
from twolink_ve._args import DEFAULTS
from twolink_ve._core import InvalidParameterError
from twolink_ve.baselines import metrics, native, train
from twolink_ve.baselines.files import check_folder, holds_nothing, remove_temporaries, write_json
from twolink_ve.baselines.provenance import command, provenance
from twolink_ve.trainers import Genome

__all__ = ["LEARNERS", "CompareConfig", "Plan", "bodies", "prepare", "run"]

SB3_LEARNERS = ("ppo", "a2c", "dqn", "sac")
LEARNERS = ("qlearning", *SB3_LEARNERS, "passive")
PAPER_BEST = "0007845"
TIMING_KEYS = ("wall_seconds", "eval_seconds", "env_steps_per_s", "run_dir")
"""Fields of a cell that depend on the machine, not on the computation."""

#: The paper's learner (Table 2): α, γ, ε-greedy, the core's defaults.
QLEARNING = {k: DEFAULTS[k] for k in ("alpha", "gamma", "epsilon")}


@dataclass
class CompareConfig:
    budget: int | None = None
    """Env steps per run (simulation steps of 1 ms, all sub-envs together)."""
    seeds: int = 3
    out: str = "compare"
    evolve_run: str | None = None
    learners: tuple[str, ...] = LEARNERS
    hyperparams: str | None = None
    eval_freq: int | None = None
    """Env steps between SB3 greedy evaluations; default budget / 5."""
    points: int = 50
    """Points of each learning curve."""
    max_time: float = DEFAULTS["max_time"]
    """Trial length T_max (s): a trial that neither succeeds nor fails is truncated then
    (default 10 s as in the paper)."""
    arm_time: float | None = None
    """Seconds of arm time per run on the bare arm (instead of ``budget``)."""
    arm_time_for: dict[str, float] = field(default_factory=dict)
    """Per-learner arm time on the bare arm (s), overriding ``arm_time``."""
    evolved_arm_time: float | None = None
    """Seconds of arm time per run on the evolved bodies (default: ``arm_time``)."""
    frame_skips: tuple[int, ...] = (1,)
    """Control steps of the deep learners, in 1 ms simulation steps."""
    seeds_for: dict[str, int] = field(default_factory=dict)
    """Seeds of some cells instead of ``seeds``, where the intervals ask for more: keyed by
    row (``ppo``, ``a2c-fs10``: on every body) or by body and row (``bare:ppo``)."""


DT = DEFAULTS["dt"]
"""The simulation step (s): the paper's 1 ms, the core's default."""


def variant(learner: str, frame_skip: int) -> str:
    """A learner's row name at a control step: ``ppo`` at 1 ms, ``ppo-fs10`` at 10 ms."""
    return learner if frame_skip == 1 else f"{learner}-fs{frame_skip}"


def split_variant(key: str) -> tuple[str, int]:
    """``ppo-fs10`` → (``ppo``, 10); ``ppo`` → (``ppo``, 1)."""
    learner, _, fs = key.partition("-fs")
    return learner, int(fs) if fs else 1


@dataclass
class Body:
    name: str
    genome: str
    stiffness: tuple[float, float]
    damping: tuple[float, float]
    source: str

    def env_kwargs(
        self, max_time: float = DEFAULTS["max_time"], frame_skip: int = DEFAULTS["frame_skip"]
    ) -> dict[str, Any]:
        kw = {"stiffness": list(self.stiffness), "damping": list(self.damping)}
        options = {"max_time": max_time, "frame_skip": frame_skip}
        return kw | {k: v for k, v in options.items() if v != DEFAULTS[k]}  # the defaults left out

    def native_learner(
        self, learner: str, max_time: float = DEFAULTS["max_time"]
    ) -> dict[str, Any]:
        """The arguments of ``twolink_ve.learn`` for a native row on this body: ``qlearning``
        or ``passive`` (no sensors, no torque), as the module doc says."""
        if learner == "passive":
            spec = {"observe": "none", "actions": "none"}
        else:
            spec = {"observe": "all", "actions": "table8", **QLEARNING}
        return {**spec, "stiffness": self.stiffness, "damping": self.damping, "max_time": max_time}


@dataclass
class Plan:
    cfg: CompareConfig
    bodies: list[Body]
    cells: list[tuple[str, str, int]] = field(default_factory=list)
    """(body, row, seed) of every cell; a row is a learner at a control step."""
    settings: dict[str, Any] = field(default_factory=dict)
    budgets: dict[tuple[str, str], int] = field(default_factory=dict)
    """Env steps per run of each (body, row)."""
    grown: bool = False
    """Resumes a folder with more seeds than it was started with."""

    def budget(self, body: str, row: str) -> int:
        return self.budgets[body, row]

    @property
    def out(self) -> Path:
        return Path(self.cfg.out)


def _body(name: str, genome: Any, source: str) -> Body:
    g = Genome.parse(genome)
    return Body(name, str(g), tuple(g.stiffness), tuple(g.damping), source)


def bodies(evolve_run: str | None) -> list[Body]:
    out = [
        Body("bare", "0000000", (0.0, 0.0), (0.0, 0.0), "the paper's comparison task (VII-4)"),
        _body("paper-evolved", PAPER_BEST, "the paper's best genome (Fig. 5, Table 7)"),
    ]
    if evolve_run is None:
        best = _body("evolve-best", PAPER_BEST, "no --evolve-run given: the paper's best")
    else:
        path = Path(evolve_run) / "best.json"
        try:
            data = json.loads(path.read_text())
            genome = data["genome"]
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise InvalidParameterError(
                f"invalid --evolve-run {evolve_run!r}: expected a folder with best.json "
                f"holding a 'genome' ({e})"
            ) from None
        best = _body("evolve-best", genome, f"best.json of the evolve run {evolve_run}")
    if (best.stiffness, best.damping) != (out[1].stiffness, out[1].damping):
        out.append(best)
    return out


def _seconds(name: str, value: Any) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float, np.integer, np.floating))
        or not math.isfinite(value)
        or value <= 0
    ):
        raise InvalidParameterError(
            f"invalid {name} {value!r}: expected a positive number of seconds of arm time"
        )
    return float(value)


def _budget(cfg: CompareConfig, body: str, row: str) -> int:
    """Env steps per run of (body, row), from the env-step or the arm-time budget."""
    if cfg.arm_time is None:
        return cfg.budget
    learner, fs = split_variant(row)
    seconds = cfg.arm_time_for.get(learner, cfg.arm_time)
    if body != "bare" and cfg.evolved_arm_time is not None:
        seconds = cfg.evolved_arm_time
    return max(1, round(seconds / (DT * fs)))


def seeds_of(settings: dict[str, Any], body: str, row: str) -> int:
    """How many seeds the cell (body, row) runs: one for the passive body (deterministic),
    else its ``seeds_for`` entry (by body and row, then by row), else ``seeds``."""
    if row == "passive":
        return 1
    more = settings.get("seeds_for", {})
    return int(more.get(f"{body}:{row}", more.get(row, settings["seeds"])))


def _seeds_for(cfg: CompareConfig, plan: Plan, rows: list[str]) -> dict[str, int]:
    names = [b.name for b in plan.bodies]
    known = [r for r in rows if r != "passive"]
    example = f", e.g. bare:{known[0]}" if known else ""
    out = {}
    for key, n in dict(cfg.seeds_for).items():
        body, _, row = str(key).rpartition(":")
        if row not in known or (body and body not in names):
            raise InvalidParameterError(
                f"invalid seeds_for key {key!r}: expected a row ({', '.join(known)}), or a "
                f"body ({', '.join(names)}), a colon and a row{example}"
            )
        out[str(key)] = train.check_int(f"seeds_for[{key}]", n, 1)
    return dict(sorted(out.items()))


GROWABLE = ("seeds", "seeds_for")
"""Settings a resumed compare may change, as long as no cell loses a seed."""


def _rows(cfg: CompareConfig) -> list[str]:
    """Every learner at each of its control steps: the deep learners at ``frame_skips``,
    the tabular learner and the passive body at the paper's 1 ms."""
    rows = []
    for fs in cfg.frame_skips:
        rows += [variant(x, fs) for x in cfg.learners if x in SB3_LEARNERS or fs == 1]
    return sorted(set(rows), key=rows.index)


def prepare(cfg: CompareConfig) -> Plan:
    """Checks every argument (and that a resumed folder was started with the same
    settings) before any work; raises ``InvalidParameterError``."""
    check_folder(cfg.out, "--out")
    if cfg.arm_time is None:
        train.check_int("budget", cfg.budget, 1, 2**63 - 1)
        if cfg.arm_time_for or cfg.evolved_arm_time is not None:
            raise InvalidParameterError(
                "arm_time_for and evolved_arm_time go with arm_time, not with an env-step budget"
            )
    else:
        if cfg.budget is not None:
            raise InvalidParameterError(
                "give the budget either in env steps (budget) or in arm time (arm_time), not both"
            )
        cfg.arm_time = _seconds("arm_time", cfg.arm_time)
        cfg.arm_time_for = {
            k: _seconds(f"arm_time_for[{k}]", v) for k, v in dict(cfg.arm_time_for).items()
        }
        bad = sorted(set(cfg.arm_time_for) - set(LEARNERS))
        if bad:
            raise InvalidParameterError(
                f"unknown learners {bad} in arm_time_for: expected some of {', '.join(LEARNERS)}"
            )
        if cfg.evolved_arm_time is not None:
            cfg.evolved_arm_time = _seconds("evolved_arm_time", cfg.evolved_arm_time)
    train.check_int("seeds", cfg.seeds, 1)
    train.check_int("points", cfg.points, 2)
    if cfg.eval_freq is not None:
        train.check_int("eval_freq", cfg.eval_freq, 0)
    frame_skips = tuple(cfg.frame_skips)
    if not frame_skips:
        raise InvalidParameterError("frame_skips is empty: expected control steps such as 1 10")
    cfg.frame_skips = tuple(sorted({train.check_int("frame skip", k, 1) for k in frame_skips}))
    learners = tuple(cfg.learners)
    bad = [x for x in learners if x not in LEARNERS]
    if bad or not learners:
        raise InvalidParameterError(
            f"unknown learners {bad}: expected some of {', '.join(LEARNERS)}"
        )
    cfg.learners = learners
    plan = Plan(cfg, bodies(cfg.evolve_run))
    rows = _rows(cfg)
    if not rows:
        raise InvalidParameterError(
            f"nothing to run: {' and '.join(learners)} run at frame skip 1 only, frame_skips"
            f" = {cfg.frame_skips}: expected 1 among the frame skips or a deep learner"
        )
    plan.budgets = {(b.name, r): _budget(cfg, b.name, r) for b in plan.bodies for r in rows}
    checked = {}
    for b in plan.bodies:
        for row in rows:
            algo, fs = split_variant(row)
            if algo not in SB3_LEARNERS:
                # The env checks the episode's settings (max_time) as it is made.
                gym.make(ENV_ID, **b.env_kwargs(cfg.max_time, fs)).close()
                continue
            # The body's section of the algo's hyperparameters, loaded and checked once.
            checked[algo, b.name] = train.prepare(_train_config(plan, b, row, 0, "check")).params
    cfg.max_time = float(cfg.max_time)  # a number: the envs just made refuse anything else
    seeds_for = _seeds_for(cfg, plan, rows)
    plan.settings = {
        "budget": cfg.budget,
        "seeds": cfg.seeds,
        "learners": list(learners),
        "bodies": [asdict(b) for b in plan.bodies],
        "eval_freq": _eval_freq(cfg),
        "points": cfg.points,
        "max_time": cfg.max_time,
        "success_window": metrics.WINDOW,
        "qlearning": QLEARNING,
        "hyperparams": {
            f"{a}:{b.name}": checked[a, b.name]
            for a in learners
            if a in SB3_LEARNERS
            for b in plan.bodies
        },
    }
    if cfg.arm_time is not None or cfg.frame_skips != (1,):
        # Only the comparisons that use them record these, so folders made before them
        # resume with the settings they were made with.
        plan.settings.update(
            rows=rows,
            frame_skips=list(cfg.frame_skips),
            arm_time=cfg.arm_time,
            arm_time_for=dict(sorted(cfg.arm_time_for.items())),
            evolved_arm_time=cfg.evolved_arm_time,
            dt=DT,
            budgets={f"{b}:{r}": n for (b, r), n in plan.budgets.items()},
        )
    if seeds_for:
        plan.settings["seeds_for"] = seeds_for  # only then: older folders resume as they were
    plan.cells = cells_of(plan.settings)
    saved = plan.out / "compare.json"
    if saved.exists():
        old = read_meta(plan.out)["settings"]
        old.setdefault("max_time", 10.0)  # folders from before the option: the paper's 10 s
        new = json.loads(json.dumps(plan.settings))
        diff = sorted(k for k in old.keys() | new.keys() if old.get(k) != new.get(k))
        fewer = [
            f"{b.name} × {r}: {seeds_of(old, b.name, r)} → {seeds_of(new, b.name, r)}"
            for b in plan.bodies
            for r in rows
            if seeds_of(new, b.name, r) < seeds_of(old, b.name, r)
        ]
        if diff and (not set(diff) <= set(GROWABLE) or fewer):
            why = f"fewer seeds ({'; '.join(fewer)})" if fewer else ", ".join(diff)
            raise InvalidParameterError(
                f"{plan.out} holds a compare with other settings ({why}); resume with the "
                "same arguments (more seeds may be added) or choose another --out"
            )
        plan.grown = bool(diff)
    elif plan.out.exists() and not holds_nothing(plan.out, own=(".lock", "cells")):
        # A compare stopped before its compare.json was in place leaves its lock and an
        # empty cells/: that folder is this command's to start again.
        raise InvalidParameterError(f"{plan.out} exists, is not empty and holds no compare.json")
    return plan


def _eval_freq(cfg: CompareConfig, budget: int | None = None) -> int | None:
    """Env steps between greedy evaluations: the given one, else a fifth of the run's
    budget (None for a comparison in arm time asked without a run: each run its own)."""
    if cfg.eval_freq is not None:
        return cfg.eval_freq
    steps = cfg.budget if budget is None else budget
    return None if steps is None else max(1, steps // 5)


def grid(budget: int, points: int) -> np.ndarray:
    return np.unique(np.linspace(budget / points, budget, points).round().astype(np.int64))


def cell_path(out: Path, body: str, learner: str, seed: int) -> Path:
    return out / "cells" / f"{body}__{learner}__{seed}.json"


def _native_cell(plan: Plan, body: Body, learner: str, seed: int) -> dict[str, Any]:
    spec = body.native_learner(learner, plan.cfg.max_time)
    budget = plan.budget(body.name, learner)
    # As SB3's runs: greedy trials every eval_freq steps (0: none) and one at the end.
    every = _eval_freq(plan.cfg, budget) or budget
    ep, info = native.run(spec, seed, budget, every)
    g = grid(budget, plan.cfg.points)
    return {
        **metrics.summary(ep, budget),
        **info,
        "eval_success_rate": info["evaluations"][-1]["success_rate"],
        "frame_skip": 1,
        "control_dt": DT,
        "budget": budget,
        "curve_steps": g.tolist(),
        "curve": metrics.curve(ep, g),
    }


def _train_config(plan: Plan, body: Body, row: str, seed: int, name: str) -> train.TrainConfig:
    """The training run of an SB3 cell, in the folder ``name`` under the body's runs."""
    algo, fs = split_variant(row)
    budget = plan.budget(body.name, row)
    return train.TrainConfig(
        algo=algo,
        timesteps=budget,
        seed=seed,
        env_kwargs=body.env_kwargs(plan.cfg.max_time, fs),
        body=body.name,
        hyperparams=plan.cfg.hyperparams,
        out=str(plan.out / "runs" / body.name),
        eval_freq=_eval_freq(plan.cfg, budget),
        run_name=name,
    )


def _sb3_cell(plan: Plan, body: Body, row: str, seed: int) -> dict[str, Any]:
    fs = split_variant(row)[1]
    budget = plan.budget(body.name, row)
    p = train.prepare(_train_config(plan, body, row, seed, train.run_name(row, seed)))
    result = train.run(p, quiet=True)
    s = result["summary"]
    ends, outcomes = result["episodes"]
    ep = metrics.Episodes.listed(ends, outcomes == 1)
    g = grid(budget, plan.cfg.points)
    n = ep.count_by(budget)
    return {
        **{k: v for k, v in s.items() if k not in ("algo", "seed", "budget")},
        "timeouts": int((outcomes[:n] == 0).sum()),
        "trials": n,
        "frame_skip": fs,
        "control_dt": DT * fs,
        "budget": budget,
        "evaluations": [{k: e[k] for k in ("env_steps", "success_rate")} for e in result["evals"]],
        "curve_steps": g.tolist(),
        "curve": metrics.curve(ep, g),
        "run_dir": str(p.run_dir.relative_to(plan.out)),
    }


def compute_cell(plan: Plan, body: str, row: str, seed: int) -> dict[str, Any]:
    """One cell, from scratch: an unfinished SB3 run folder of it is removed first."""
    the_body = {b.name: b for b in plan.bodies}[body]
    if split_variant(row)[0] in SB3_LEARNERS:
        for d in (plan.out / "runs" / body).glob(f"{ENV_ID}__{row}__{seed}__*"):
            if d.is_dir():
                shutil.rmtree(d)
        cell = _sb3_cell(plan, the_body, row, seed)
    else:
        cell = _native_cell(plan, the_body, row, seed)
    return {"body": body, "learner": row, "seed": seed, **cell}


@contextmanager
def _lock(out: Path) -> Iterator[None]:
    """An exclusive lock on the compare folder for the life of a run: a second compare
    into the same folder is refused before it writes anything."""
    import fcntl

    out.mkdir(parents=True, exist_ok=True)
    with (out / ".lock").open("a") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise InvalidParameterError(
                f"{out} is in use by another compare; wait for it to end or choose another --out"
            ) from None
        yield


def run(plan: Plan, *, jobs: int = 1, stop_after: int | None = None, log: Any = None) -> Path:
    """Runs every unfinished cell, ``jobs`` at a time in worker processes, then writes the
    report; returns the report's path. A cell's result depends on its seed alone, so the
    cells are the same with any number of jobs. ``stop_after`` (tests) stops after that many
    newly finished cells, as a kill would."""
    from twolink_ve.baselines import report

    train.check_int("jobs", jobs, 1)
    log = sys.stderr if log is None else log
    out = plan.out
    with _lock(out):
        if not (out / "cells").exists():
            (out / "cells").mkdir(parents=True)
        for folder in (out, out / "cells"):
            remove_temporaries(folder)  # of a compare killed before its renames
        load_cells(out, plan.settings)  # a damaged cell is refused now, not after the rest ran
        saved = out / "compare.json"
        if not saved.exists():
            write_json(saved, {"settings": plan.settings, **provenance()})
        elif plan.grown:
            # The new cells may run at another commit or with other versions: say which.
            meta = read_meta(out)
            grown = {k: plan.settings.get(k, {}) for k in GROWABLE}
            meta["added"] = [*meta.get("added", []), {**grown, **provenance()}]
            write_json(saved, {**meta, "settings": plan.settings})
        with (out / "command.txt").open("a") as f:
            f.write(f"{time.strftime('%Y-%m-%dT%H:%M:%S%z')}  {command()}\n")
        todo = [c for c in plan.cells if not cell_path(out, *c).exists()]
        done_before = len(plan.cells) - len(todo)
        if done_before:
            print(f"resuming: {done_before} of {len(plan.cells)} cells already done", file=log)
        t_start = time.perf_counter()

        def finished(k: int, cell: dict[str, Any]) -> None:
            write_json(cell_path(out, cell["body"], cell["learner"], cell["seed"]), cell)
            left = (time.perf_counter() - t_start) / (k + 1) * (len(todo) - k - 1)
            rate = cell["success_rate"]
            print(
                f"[{done_before + k + 1}/{len(plan.cells)}] {cell['body']} {cell['learner']} "
                f"seed {cell['seed']}: success rate {'-' if rate is None else f'{rate:.2f}'}, "
                f"{cell['episodes']} episodes, {cell['wall_seconds']:.0f} s; "
                f"about {left / 60:.0f} min left",
                file=log,
                flush=True,
            )

        def one_by_one() -> Iterator[dict[str, Any]]:
            for c in todo:
                print(f"{c[0]} {c[1]} seed {c[2]} ...", file=log, flush=True)
                yield compute_cell(plan, *c)

        with ExitStack() as stack:
            cells = one_by_one()
            if jobs > 1:
                import multiprocessing
                from concurrent.futures import ProcessPoolExecutor, as_completed

                ctx = multiprocessing.get_context("spawn")
                pool = stack.enter_context(
                    ProcessPoolExecutor(
                        jobs, mp_context=ctx, initializer=_end_with, initargs=(os.getpid(),)
                    )
                )
                # A cell that fails or a stop: the cells not started are not run.
                stack.callback(pool.shutdown, cancel_futures=True)
                futures = [pool.submit(compute_cell, plan, *c) for c in todo]
                cells = (f.result() for f in as_completed(futures))
            for k, cell in enumerate(cells):
                finished(k, cell)
                if stop_after is not None and k + 1 >= stop_after:
                    return out / "report.md"
        return report.write(out)


def _end_with(parent: int) -> None:
    """Run in each worker as it starts: the worker ends as soon as the compare that started
    it is gone. A compare killed outright cannot stop its workers, and they would go on
    training and writing into the folder with no lock held."""
    import threading

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.2)
        os._exit(1)

    threading.Thread(target=watch, name="end-with-the-compare", daemon=True).start()


def cells_of(settings: dict[str, Any]) -> list[tuple[str, str, int]]:
    """The cells (body, row, seed) of a compare's settings in the order they run: seed by
    seed, then body by body and row by row."""
    from twolink_ve.baselines.report import rows

    bodies, rs = [b["name"] for b in settings["bodies"]], rows(settings)
    most = max(seeds_of(settings, b, r) for b in bodies for r in rs)
    return [
        (b, r, seed)
        for seed in range(most)
        for b in bodies
        for r in rs
        if seed < seeds_of(settings, b, r)
    ]


def load_cells(out: Path, settings: dict[str, Any]) -> list[dict[str, Any]]:
    """The finished cells of the compare in ``out`` (in the order of their file names). A
    cell file that cannot be read, that is not the cell its name says, or that is not one
    of the compare's cells is refused, named, with what to do: it is never counted."""
    folder = out / "cells"
    if not folder.is_dir():
        raise InvalidParameterError(f"{folder} is not a folder: expected the compare's cells")
    planned = {cell_path(out, *c).name: c for c in cells_of(settings)}
    redo = "delete it and run the compare again to redo the cell"
    cells = []
    for p in sorted(folder.glob("*.json")):
        if p.name not in planned:
            raise InvalidParameterError(
                f"{p} is not a cell of the compare in {out} (its settings have no such body, "
                f"row or seed): move it out of {folder}"
            )
        try:
            cell = json.loads(p.read_text())
        except (OSError, ValueError) as e:
            raise InvalidParameterError(f"cannot read the cell {p}: {e}; {redo}") from None
        body, row, seed = planned[p.name]
        if not isinstance(cell, dict) or [cell.get(k) for k in KEYS] != [body, row, seed]:
            raise InvalidParameterError(
                f"{p} is not the cell its name says ({body}, {row}, seed {seed}); {redo}"
            )
        for key, (words, ok) in FIGURES.items():
            if key not in cell or not ok(cell[key]):
                raise InvalidParameterError(
                    f"{p} has an invalid `{key}` {cell.get(key, '(none)')!r}: expected "
                    f"{words}; {redo}"
                )
        cells.append(cell)
    return cells


KEYS = ("body", "learner", "seed")
"""What names a cell, in its file and its file's name."""


def _count(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool) and x >= 0


def _number(x: Any, hi: float = math.inf) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and 0 <= x <= hi


def _rate(x: Any) -> bool:
    return x is None or _number(x, 1.0)


FIGURES: dict[str, tuple[str, Any]] = {
    "episodes": ("a count", _count),
    "successes": ("a count", _count),
    "env_steps": ("a count", _count),
    "success_rate": ("a rate from 0 to 1, or null", _rate),
    "eval_success_rate": ("a rate from 0 to 1, or null", _rate),
    "steps_to_first_success": ("a count, or null", lambda x: x is None or _count(x)),
    "steps_to_90": ("a count, or null", lambda x: x is None or _count(x)),
    "wall_seconds": ("seconds", _number),
    "env_steps_per_s": ("a rate, or null", lambda x: x is None or _number(x)),
    "curve": (
        "a list of rates from 0 to 1 (null where none)",
        lambda x: isinstance(x, list) and all(_rate(v) for v in x),
    ),
}
"""The figures of a cell the report reads, and what each must be."""

SETTINGS = ("budget", "seeds", "learners", "bodies", "points", "max_time")
"""The settings every compare writes."""


def read_meta(out: Path) -> dict[str, Any]:
    """The ``compare.json`` of the folder ``out``: its settings and provenance; a folder
    without one, or with one that is not a compare's, is refused with the file named."""
    path = Path(out) / "compare.json"
    try:
        meta = json.loads(path.read_text())
    except (FileNotFoundError, NotADirectoryError):
        raise InvalidParameterError(
            f"{out} holds no compare.json: expected a folder written by `compare`"
        ) from None
    except (OSError, ValueError) as e:
        raise InvalidParameterError(f"cannot read {path}: {e}") from None
    if not isinstance(meta, dict) or not isinstance(meta.get("settings"), dict):
        raise InvalidParameterError(
            f"invalid {path}: expected a JSON object with the compare's `settings`"
        )
    settings = meta["settings"]
    lacking = [k for k in SETTINGS if k not in settings]
    bodies_ok = isinstance(settings.get("bodies"), list) and all(
        isinstance(b, dict) and isinstance(b.get("name"), str) for b in settings["bodies"]
    )
    if lacking or not bodies_ok or not _count(settings.get("seeds")):
        what = f"lack {', '.join(lacking)}" if lacking else "are damaged"
        raise InvalidParameterError(
            f"invalid {path}: its settings {what}; expected the settings a compare writes"
        )
    return meta
