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

Files in the output folder: ``compare.json`` (the settings; a resumed compare must match
them), ``cells/<body>__<learner>__<seed>.json`` (one finished cell each, written
atomically), ``runs/<body>/<env_id>__<algo>__<seed>__<timestamp>/`` (SB3 run folders, see
``train.py``), ``command.txt`` (every invocation), then ``report.md``,
``learning_curves.png`` and ``cells.csv`` (``report.py``). A killed compare resumes where it
stopped: finished cells are kept, an unfinished run folder is removed and its cell rerun;
the result is the same as an uninterrupted run's (same seeds, same code paths).
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from twolink_ve import ENV_ID
from twolink_ve._core import InvalidParameterError
from twolink_ve.baselines import hyperparams as hp
from twolink_ve.baselines import metrics, native
from twolink_ve.baselines.provenance import command, provenance
from twolink_ve.trainers import Genome

__all__ = ["LEARNERS", "CompareConfig", "Plan", "bodies", "prepare", "run"]

SB3_LEARNERS = ("ppo", "a2c", "dqn", "sac")
LEARNERS = ("qlearning", *SB3_LEARNERS, "passive")
PAPER_BEST = "0007845"
TIMING_KEYS = ("wall_seconds", "eval_seconds", "env_steps_per_s", "run_dir")
"""Fields of a cell that depend on the machine, not on the computation."""

#: The paper's learner (Table 2): α, γ, ε-greedy.
QLEARNING = {"alpha": 0.5, "gamma": 0.9999, "epsilon": 0.01}


@dataclass
class CompareConfig:
    budget: int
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
    max_time: float = 10.0
    """Trial length T_max (s): a trial that neither succeeds nor fails is truncated then
    (SPEC A4; default 10 s as in the paper)."""


@dataclass
class Body:
    name: str
    genome: str
    stiffness: tuple[float, float]
    damping: tuple[float, float]
    source: str

    def env_kwargs(self, max_time: float = 10.0) -> dict[str, Any]:
        kw: dict[str, Any] = {"stiffness": list(self.stiffness), "damping": list(self.damping)}
        if max_time != 10.0:
            kw["max_time"] = max_time
        return kw


@dataclass
class Plan:
    cfg: CompareConfig
    bodies: list[Body]
    cells: list[tuple[str, str, int]] = field(default_factory=list)
    settings: dict[str, Any] = field(default_factory=dict)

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


def _int(name: str, value: Any, lo: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
        raise InvalidParameterError(f"invalid {name} {value!r}: expected an integer >= {lo}")
    return int(value)


def prepare(cfg: CompareConfig) -> Plan:
    """Checks every argument (and that a resumed folder was started with the same
    settings) before any work; raises ``InvalidParameterError``."""
    from twolink_ve.baselines.train import TrainConfig
    from twolink_ve.baselines.train import prepare as prepare_train

    _int("budget", cfg.budget, 1)
    _int("seeds", cfg.seeds, 1)
    _int("points", cfg.points, 2)
    if isinstance(cfg.max_time, bool) or not isinstance(cfg.max_time, (int, float)):
        raise InvalidParameterError(f"invalid max_time {cfg.max_time!r}: expected seconds")
    cfg.max_time = float(cfg.max_time)
    if cfg.eval_freq is not None:
        _int("eval_freq", cfg.eval_freq, 0)
    learners = tuple(cfg.learners)
    bad = [x for x in learners if x not in LEARNERS]
    if bad or not learners:
        raise InvalidParameterError(
            f"unknown learners {bad}: expected some of {', '.join(LEARNERS)}"
        )
    cfg.learners = learners
    plan = Plan(cfg, bodies(cfg.evolve_run))
    for b in plan.bodies:
        for algo in (x for x in learners if x in SB3_LEARNERS):
            prepare_train(
                TrainConfig(
                    algo=algo,
                    timesteps=cfg.budget,
                    env_kwargs=b.env_kwargs(cfg.max_time),
                    body=b.name,
                    hyperparams=cfg.hyperparams,
                    out=str(Path(cfg.out) / "runs" / b.name),
                    run_name="check",
                )
            )
    for seed in range(cfg.seeds):
        for b in plan.bodies:
            for learner in learners:
                if learner == "passive" and seed > 0:
                    continue  # deterministic: nothing to vary
                plan.cells.append((b.name, learner, seed))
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
            f"{a}:{b.name}": hp.load(
                a, ENV_ID, b.name, Path(cfg.hyperparams) if cfg.hyperparams else None
            )
            for a in learners
            if a in SB3_LEARNERS
            for b in plan.bodies
        },
    }
    saved = plan.out / "compare.json"
    if saved.exists():
        old = json.loads(saved.read_text())["settings"]
        old.setdefault("max_time", 10.0)  # folders from before the option: the paper's 10 s
        if old != json.loads(json.dumps(plan.settings)):
            diff = sorted(k for k in plan.settings if old.get(k) != plan.settings[k])
            raise InvalidParameterError(
                f"{plan.out} holds a compare with other settings ({', '.join(diff)}); "
                "resume with the same arguments or choose another --out"
            )
    elif plan.out.exists() and any(plan.out.iterdir()):
        raise InvalidParameterError(f"{plan.out} exists, is not empty and holds no compare.json")
    return plan


def _eval_freq(cfg: CompareConfig) -> int:
    return cfg.eval_freq if cfg.eval_freq is not None else max(1, cfg.budget // 5)


def grid(budget: int, points: int) -> np.ndarray:
    return np.unique(np.linspace(budget / points, budget, points).round().astype(np.int64))


def cell_path(out: Path, body: str, learner: str, seed: int) -> Path:
    return out / "cells" / f"{body}__{learner}__{seed}.json"


def _native_cell(plan: Plan, body: Body, learner: str, seed: int) -> dict[str, Any]:
    if learner == "passive":
        spec = {"observe": "none", "actions": "none"}
    else:
        spec = {"observe": "all", "actions": "table8", **QLEARNING}
    spec.update(stiffness=body.stiffness, damping=body.damping, max_time=plan.cfg.max_time)
    budget = plan.cfg.budget
    ep, info = native.run(spec, seed, budget)
    g = grid(budget, plan.cfg.points)
    return {
        **metrics.summary(ep, budget),
        **info,
        "eval_success_rate": None,
        "curve_steps": g.tolist(),
        "curve": metrics.curve(ep, g),
    }


def _sb3_cell(plan: Plan, body: Body, algo: str, seed: int) -> dict[str, Any]:
    from twolink_ve.baselines.train import TrainConfig, run_name
    from twolink_ve.baselines.train import prepare as prepare_train
    from twolink_ve.baselines.train import run as run_train

    runs = plan.out / "runs" / body.name
    p = prepare_train(
        TrainConfig(
            algo=algo,
            timesteps=plan.cfg.budget,
            seed=seed,
            env_kwargs=body.env_kwargs(plan.cfg.max_time),
            body=body.name,
            hyperparams=plan.cfg.hyperparams,
            out=str(runs),
            eval_freq=_eval_freq(plan.cfg),
            run_name=run_name(algo, seed),
        )
    )
    result = run_train(p, quiet=True)
    s = result["summary"]
    ends, outcomes = result["episodes"]
    ep = metrics.Episodes.listed(ends, outcomes == 1)
    g = grid(plan.cfg.budget, plan.cfg.points)
    n = ep.count_by(plan.cfg.budget)
    return {
        **{k: v for k, v in s.items() if k not in ("algo", "seed", "budget")},
        "timeouts": int((outcomes[:n] == 0).sum()),
        "trials": n,
        "evaluations": [{k: e[k] for k in ("env_steps", "success_rate")} for e in result["evals"]],
        "curve_steps": g.tolist(),
        "curve": metrics.curve(ep, g),
        "run_dir": str(p.run_dir.relative_to(plan.out)),
    }


def _clean_unfinished(plan: Plan, body: str, algo: str, seed: int) -> None:
    runs = plan.out / "runs" / body
    if not runs.is_dir():
        return
    for d in runs.glob(f"{ENV_ID}__{algo}__{seed}__*"):
        if d.is_dir():
            shutil.rmtree(d)


def run(plan: Plan, *, stop_after: int | None = None, log: Any = None) -> Path:
    """Runs every unfinished cell, then writes the report; returns the report's path.
    ``stop_after`` (tests) stops after that many newly finished cells, as a kill would."""
    from twolink_ve.baselines import report

    log = sys.stderr if log is None else log
    out = plan.out
    (out / "cells").mkdir(parents=True, exist_ok=True)
    if not (out / "compare.json").exists():
        _write_json(out / "compare.json", {"settings": plan.settings, **provenance()})
    with (out / "command.txt").open("a") as f:
        f.write(f"{time.strftime('%Y-%m-%dT%H:%M:%S%z')}  {command()}\n")
    body_of = {b.name: b for b in plan.bodies}
    todo = [c for c in plan.cells if not cell_path(out, *c).exists()]
    done_before = len(plan.cells) - len(todo)
    if done_before:
        print(f"resuming: {done_before} of {len(plan.cells)} cells already done", file=log)
    t_start = time.perf_counter()
    for k, (body, learner, seed) in enumerate(todo):
        i = done_before + k + 1
        print(f"[{i}/{len(plan.cells)}] {body} {learner} seed {seed} ...", file=log, flush=True)
        t0 = time.perf_counter()
        if learner in SB3_LEARNERS:
            _clean_unfinished(plan, body, learner, seed)
            cell = _sb3_cell(plan, body_of[body], learner, seed)
        else:
            cell = _native_cell(plan, body_of[body], learner, seed)
        cell = {"body": body, "learner": learner, "seed": seed, **cell}
        _write_json(cell_path(out, body, learner, seed), cell)
        spent = time.perf_counter() - t_start
        left = spent / (k + 1) * (len(todo) - k - 1)
        rate = cell["success_rate"]
        print(
            f"    success rate {'-' if rate is None else f'{rate:.2f}'}, "
            f"{cell['episodes']} episodes, "
            f"{time.perf_counter() - t0:.0f} s; about {left / 60:.0f} min left",
            file=log,
            flush=True,
        )
        if stop_after is not None and k + 1 >= stop_after:
            return out / "report.md"
    return report.write(out)


def load_cells(out: Path) -> list[dict[str, Any]]:
    return [json.loads(p.read_text()) for p in sorted((out / "cells").glob("*.json"))]


def _write_json(path: Path, data: Any) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=1, default=_jsonable) + "\n")
    os.replace(tmp, path)


def _jsonable(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, tuple):
        return list(x)
    raise TypeError(f"not JSON serialisable: {type(x)}")
