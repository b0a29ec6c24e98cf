"""``train``: one Stable-Baselines3 agent on ``TwoLinkVE-v0``.

A run folder ``{out}/{env_id}__{algo}__{seed}__{timestamp}`` (then ``…-2``, ``…-3`` for
runs of the same name, started in the same second) receives:

* ``config.yml`` — everything the run was made from: algorithm, hyperparameters (as
  loaded), env kwargs, seed, budget, evaluation settings, versions, machine, command;
* ``monitor.csv`` — SB3's ``VecMonitor`` log, one row per training episode (r, l, t);
* ``episodes.csv`` — the same episodes with the env-step count at their end and outcome;
* ``evaluations.csv`` — the periodic greedy evaluation on a separate env: env steps,
  success rate, mean return and length;
* ``model.zip`` — the trained model; ``tb/`` — TensorBoard logs with ``--tensorboard``;
* ``summary.json`` — written last: the run's measures (``metrics.py``), wall time, env
  steps/s. A folder without it is an unfinished run.
"""

from __future__ import annotations

import itertools
import json
import sys
import time
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from twolink_ve import ENV_ID
from twolink_ve._args import choice
from twolink_ve._core import InvalidParameterError
from twolink_ve.baselines import hyperparams as hp
from twolink_ve.baselines import metrics
from twolink_ve.baselines.files import check_folder, write_csv, write_file, write_json
from twolink_ve.baselines.provenance import command, provenance

__all__ = ["TrainConfig", "prepare", "run", "run_name"]

#: Env kwargs the genome sets itself; hyperparameter files' values for them are dropped
#: when the command line gives a genome.
GENOME_SETS = ("stiffness", "damping", "observe", "actions")


@dataclass
class TrainConfig:
    """Arguments of one training run (the CLI's flags)."""

    algo: str
    timesteps: int | None = None
    """Env-step budget (all sub-envs together); default: the file's ``n_timesteps``."""
    seed: int = 0
    out: str = "runs"
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    body: str | None = None
    """Name of the body, for the ``TwoLinkVE-v0:<body>`` section of the hyperparameters."""
    hyperparams: str | None = None
    """Folder of ``<algo>.yml`` files; default: the files shipped inside the package."""
    n_envs: int | None = None
    eval_freq: int = 50_000
    """Env steps between greedy evaluations (0: only at the end)."""
    eval_episodes: int = 1
    """Episodes per evaluation. The start state and the physics are deterministic, so with
    ``start_noise=0`` every greedy episode is the same and one suffices."""
    tensorboard: bool = False
    save_model: bool = True
    torch_threads: int = 1
    vec_env: str = "native"
    """``native`` (:class:`NativeVecEnv`) or ``dummy`` (SB3's ``DummyVecEnv``)."""
    run_name: str | None = None
    """Folder name; default ``{env_id}__{algo}__{seed}__{timestamp}``."""


@dataclass
class Prepared:
    cfg: TrainConfig
    params: dict[str, Any]
    env_kwargs: dict[str, Any]
    timesteps: int
    n_envs: int
    run_dir: Path
    stem: Path | None = None
    """The time-stamped name of an unnamed run, which ``run_dir`` numbers if it is taken."""


def run_name(algo: str, seed: int, timestamp: int | None = None) -> str:
    return f"{ENV_ID}__{algo}__{seed}__{int(time.time()) if timestamp is None else timestamp}"


def check_int(name: str, value: Any, lo: int, hi: int | None = None) -> int:
    """An integer from ``lo`` (to ``hi``), or an error naming the value and the range."""
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, np.integer))
        or value < lo
        or (hi is not None and value > hi)
    ):
        expected = f">= {lo}" if hi is None else f"from {lo} to {hi}"
        raise InvalidParameterError(f"invalid {name} {value!r}: expected an integer {expected}")
    return int(value)


def check_actions(algo: str, action_space: Any, env_kwargs: dict[str, Any]) -> None:
    from gymnasium import spaces

    discrete = isinstance(action_space, spaces.Discrete)
    where = (
        f"genome {env_kwargs['genome']!r} sets the actions"
        if env_kwargs.get("genome") is not None
        else f"actions={env_kwargs.get('actions', 'table8')!r}"
    )
    if algo in hp.DISCRETE_ONLY and not discrete:
        raise InvalidParameterError(
            f"{algo} needs a discrete action set ('table8', 'table5' or 'none'), but {where}"
        )
    if algo in hp.CONTINUOUS_ONLY and discrete:
        raise InvalidParameterError(
            f"{algo} needs actions='continuous', but {where}; give the body by stiffness= and "
            "damping= instead of a genome"
        )


def prepare(cfg: TrainConfig) -> Prepared:
    """Checks every argument and builds nothing that lasts; raises ``InvalidParameterError``
    (a ``ValueError``) on the first bad one."""
    # SB3 seeds NumPy's global generator, which takes 32 bits.
    seed = check_int("seed", cfg.seed, 0, 2**32 - 1)
    if not isinstance(cfg.env_kwargs, dict):
        raise InvalidParameterError(f"invalid env kwargs {cfg.env_kwargs!r}: expected a mapping")
    choice("vec_env", cfg.vec_env, ("native", "dummy"))
    check_int("eval_freq", cfg.eval_freq, 0)
    check_int("eval_episodes", cfg.eval_episodes, 1)
    check_int("torch_threads", cfg.torch_threads, 1)
    directory = Path(cfg.hyperparams) if cfg.hyperparams else None
    params = hp.load(cfg.algo, ENV_ID, cfg.body, directory)  # the algo is checked here
    timesteps = check_int(
        "timesteps (env-step budget)",
        cfg.timesteps if cfg.timesteps is not None else params.get("n_timesteps", 1_000_000),
        1,
    )
    n_envs = check_int(
        "n_envs", cfg.n_envs if cfg.n_envs is not None else params.get("n_envs", 1), 1
    )
    env_kwargs = dict(params.get("env_kwargs", {}))
    if cfg.env_kwargs.get("genome") is not None:
        for k in GENOME_SETS:
            env_kwargs.pop(k, None)
    env_kwargs.update(cfg.env_kwargs)
    from twolink_ve.baselines.vec_env import check_env_kwargs

    # A key TwoLinkVE-v0 does not take would end the run with a TypeError from Gymnasium;
    # the render mode is not a training argument.
    check_env_kwargs(env_kwargs, exclude=("render_mode",))
    if cfg.algo in hp.CONTINUOUS_ONLY and env_kwargs.get("genome") is None:
        env_kwargs.setdefault("actions", "continuous")
    _check_model(cfg, params, n_envs, env_kwargs, directory)
    if cfg.tensorboard:
        try:
            import tensorboard  # noqa: F401
        except ImportError:
            raise InvalidParameterError(
                "--tensorboard needs the tensorboard package (pip install tensorboard)"
            ) from None
    check_folder(cfg.out, "--out")
    stem = None if cfg.run_name else Path(cfg.out) / run_name(cfg.algo, seed)
    run_dir = next(_numbered(stem)) if stem else Path(cfg.out) / str(cfg.run_name)
    if _taken(run_dir):
        raise InvalidParameterError(f"run folder {run_dir} exists and is not empty")
    return Prepared(cfg, params, env_kwargs, timesteps, n_envs, run_dir, stem)


def _taken(d: Path) -> bool:
    return d.exists() and any(d.iterdir())


def _numbered(first: Path) -> Iterator[Path]:
    """``first`` and then ``first-2``, ``first-3`` … (as the evolve binary numbers its
    runs), those not taken."""
    for k in itertools.count(1):
        d = first if k == 1 else first.with_name(f"{first.name}-{k}")
        if not _taken(d):
            yield d


def _claim(p: Prepared) -> Path:
    """The run folder made this run's alone by creating its ``config.yml`` exclusively, so
    that two runs never write into one. A run named by time (two of one algorithm and seed
    may start in the same second) moves on to the next free name; a named one is refused."""
    for d in _numbered(p.stem) if p.stem else [p.run_dir]:
        d.mkdir(parents=True, exist_ok=True)
        try:
            if not _taken(d):
                (d / "config.yml").open("x").close()
                return d
        except FileExistsError:
            pass
    raise InvalidParameterError(f"run folder {p.run_dir} exists and is not empty")


def make_agent(algo: str, params: dict[str, Any], venv: Any, **kwargs: Any) -> Any:
    """The SB3 agent of ``algo`` on ``venv``, with the section's hyperparameters. Without
    TensorBoard it logs nowhere: SB3's default logger would make an empty folder in the temp
    directory for every agent."""
    from stable_baselines3.common.logger import Logger

    n_actions = int(np.prod(venv.action_space.shape)) if venv.action_space.shape else None
    model = hp.algo_class(algo)(
        params.get("policy", "MlpPolicy"),
        venv,
        verbose=0,
        device="cpu",
        **kwargs,
        **hp.constructor_kwargs(params, n_actions),
    )
    if kwargs.get("tensorboard_log") is None:
        model.set_logger(Logger(folder=None, output_formats=[]))
    return model


def _check_model(
    cfg: TrainConfig,
    params: dict[str, Any],
    n_envs: int,
    env_kwargs: dict[str, Any],
    directory: Path | None,
) -> None:
    """Builds the vector env and the agent once and drops them: SB3 checks the values of its
    hyperparameters (with asserts) only when an agent is built, and the vector env every env
    argument and its number of sub-envs, all of which would otherwise fail after the run
    folder exists."""
    import torch

    venv = make_vec(cfg.vec_env, n_envs, env_kwargs)  # a TwoLinkError names the bad value
    try:
        check_actions(cfg.algo, venv.action_space, env_kwargs)
        with torch.random.fork_rng(devices=[]):  # the caller's torch RNG is left as it was
            make_agent(cfg.algo, params, venv)
    except InvalidParameterError:
        raise
    except (AssertionError, ValueError, TypeError) as e:
        path = hp.file_of(cfg.algo, directory)
        raise InvalidParameterError(
            f"{path}: {cfg.algo} refuses these hyperparameters: {e}"
        ) from None
    finally:
        venv.close()


def make_vec(kind: str, n: int, env_kwargs: dict[str, Any]):
    """``n`` sub-envs of ``TwoLinkVE-v0`` as a ``native`` (:class:`NativeVecEnv`) or a
    ``dummy`` (SB3's ``DummyVecEnv``) vector env."""
    from twolink_ve.baselines.vec_env import NativeVecEnv, make_dummy_vec_env

    return NativeVecEnv(n, env_kwargs) if kind == "native" else make_dummy_vec_env(n, env_kwargs)


def _recorder(p: Prepared, eval_env: Any):
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.evaluation import evaluate_policy

    cfg = p.cfg

    class Record(BaseCallback):
        """Logs each finished training episode with the env-step count at its end, and
        evaluates the greedy policy every ``eval_freq`` env steps."""

        def __init__(self) -> None:
            super().__init__()
            self.next_eval = cfg.eval_freq if cfg.eval_freq > 0 else None
            self.episodes: list[tuple[int, int, float, int]] = []
            self.evals: list[dict[str, Any]] = []
            self.eval_seconds = 0.0

        def evaluate(self) -> None:
            t0 = time.perf_counter()
            returns, lengths = evaluate_policy(
                self.model,
                eval_env,
                n_eval_episodes=cfg.eval_episodes,
                deterministic=True,
                return_episode_rewards=True,
                warn=False,
            )
            dt = time.perf_counter() - t0
            self.eval_seconds += dt
            r = np.asarray(returns)
            self.evals.append(
                {
                    "env_steps": int(self.num_timesteps),
                    "success_rate": float((r > 0).mean()),
                    "mean_return": float(r.mean()),
                    "mean_length": float(np.mean(lengths)),
                    "seconds": dt,
                }
            )

        def _on_step(self) -> bool:
            for i, done in enumerate(self.locals["dones"]):
                if done:
                    e = self.locals["infos"][i]["episode"]
                    # Rewards are 0 except the terminal +100 (success) or −100 (failure).
                    outcome = 1 if e["r"] > 0 else (2 if e["r"] < 0 else 0)
                    self.episodes.append((int(self.num_timesteps), outcome, e["r"], e["l"]))
            if self.next_eval is not None and self.num_timesteps >= self.next_eval:
                self.evaluate()
                while self.next_eval <= self.num_timesteps:
                    self.next_eval += cfg.eval_freq
            return True

        def _on_training_end(self) -> None:
            if not self.evals or self.evals[-1]["env_steps"] != self.num_timesteps:
                self.evaluate()

    return Record()


def run(p: Prepared, *, quiet: bool = False) -> dict[str, Any]:
    """Trains, writes the run folder (see the module doc) and returns the summary."""
    import torch
    import yaml
    from stable_baselines3.common.vec_env import VecMonitor

    cfg = p.cfg
    torch.set_num_threads(cfg.torch_threads)
    p.run_dir = _claim(p)
    if not quiet:
        print(f"run folder: {p.run_dir}", file=sys.stderr)
    config = {
        "env_id": ENV_ID,
        "algo": cfg.algo,
        "seed": cfg.seed,
        "timesteps": p.timesteps,
        "n_envs": p.n_envs,
        "body": cfg.body,
        "env_kwargs": p.env_kwargs,
        "hyperparams": p.params,
        "train_config": asdict(cfg),
        "command": command(),
        "success_window": metrics.WINDOW,
        **provenance(),
    }
    text = yaml.safe_dump(_plain(config), sort_keys=False, allow_unicode=True)
    write_file(p.run_dir / "config.yml", text.encode())

    venv = VecMonitor(
        make_vec(cfg.vec_env, p.n_envs, p.env_kwargs), str(p.run_dir / "monitor.csv")
    )
    eval_env = make_vec(cfg.vec_env, 1, p.env_kwargs)
    eval_env.seed(cfg.seed + 1_000_000)
    model = make_agent(
        cfg.algo,
        p.params,
        venv,
        seed=cfg.seed,
        tensorboard_log=str(p.run_dir / "tb") if cfg.tensorboard else None,
    )
    rec = _recorder(p, eval_env)
    t0 = time.perf_counter()
    model.learn(total_timesteps=p.timesteps, callback=rec)
    wall = time.perf_counter() - t0
    if cfg.save_model:
        model.save(p.run_dir / "model.zip")
    venv.close()
    eval_env.close()

    named = ("timeout", "success", "failure")
    episodes = [
        {"env_steps": end, "outcome": named[o], "return": r, "length": n}
        for end, o, r, n in rec.episodes
    ]
    write_csv(p.run_dir / "episodes.csv", ["env_steps", "outcome", "return", "length"], episodes)
    fields = ["env_steps", "success_rate", "mean_return", "mean_length", "seconds"]
    write_csv(p.run_dir / "evaluations.csv", fields, rec.evals)

    ends = np.array([e[0] for e in rec.episodes], dtype=np.int64)
    outcomes = np.array([e[1] for e in rec.episodes], dtype=np.int64)
    ep = metrics.Episodes.listed(ends, outcomes == 1)
    train_seconds = wall - rec.eval_seconds
    summary = {
        "algo": cfg.algo,
        "seed": cfg.seed,
        "budget": p.timesteps,
        "env_steps": int(model.num_timesteps),
        **metrics.summary(ep, p.timesteps),
        "failures": int((outcomes[: ep.count_by(p.timesteps)] == 2).sum()),
        "eval_success_rate": rec.evals[-1]["success_rate"],
        "wall_seconds": wall,
        "eval_seconds": rec.eval_seconds,
        "env_steps_per_s": model.num_timesteps / train_seconds if train_seconds > 0 else None,
    }
    write_json(p.run_dir / "summary.json", summary, indent=2)
    if not quiet:
        print(json.dumps(summary, indent=2))
    return {"summary": summary, "episodes": (ends, outcomes), "evals": rec.evals}


def _plain(x: Any) -> Any:
    """Plain YAML-safe data (tuples as lists, NumPy scalars as numbers)."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    return x
