"""RL-Zoo-style hyperparameter files: ``<algo>.yml``.

The package ships one file per algorithm (package data in
``twolink_ve/baselines/hyperparameters/``, read with :mod:`importlib.resources`, so an
installed wheel has them); ``--hyperparams DIR`` (``directory=``) reads ``DIR/<algo>.yml``
instead. A file holds one section per env id (``TwoLinkVE-v0``) and, optionally, sections
``TwoLinkVE-v0:<body>`` whose keys override the env's section for that body. Besides the
algorithm's constructor arguments a section may hold:

* ``n_envs`` (sub-envs of the native vector env), ``n_timesteps`` (the default budget),
  ``policy`` (``MlpPolicy``);
* ``policy_kwargs``: a mapping (``net_arch``, ``activation_fn`` by name: ``tanh``, ``relu``,
  ``elu``, ``leaky_relu``), not a Python string as RL-Zoo writes it (nothing is evaluated);
* ``env_kwargs``: keyword arguments of ``TwoLinkVE-v0``; those given on the command line win;
* ``noise_type`` (``normal`` or ``ornstein-uhlenbeck``) and ``noise_std`` for TD3/SAC;
* a learning rate or clip range written ``lin_<x>``: a linear schedule from x to 0.
"""

from __future__ import annotations

import inspect
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from twolink_ve._args import choice
from twolink_ve._core import InvalidParameterError

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

__all__ = ["ALGOS", "CONTINUOUS_ONLY", "DISCRETE_ONLY", "algo_class", "default_dir", "load"]

ALGOS = ("ppo", "a2c", "dqn", "sac", "td3")
"""Algorithms of ``train``, by their SB3 names in lower case."""
DISCRETE_ONLY = ("dqn",)
"""Algorithms that need a discrete action set (Table 8, Table 5 or none)."""
CONTINUOUS_ONLY = ("sac", "td3")
"""Algorithms that need ``actions="continuous"``."""

SPECIAL_KEYS = (
    "n_envs",
    "n_timesteps",
    "policy",
    "policy_kwargs",
    "env_kwargs",
    "noise_type",
    "noise_std",
)
_ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU"}
"""The ``activation_fn`` names a file may give, and their classes in ``torch.nn``."""


PACKAGED = "hyperparameters"


def default_dir() -> Traversable:
    """The hyperparameter files shipped inside the package (``<algo>.yml`` for every algo)."""
    return resources.files("twolink_ve.baselines").joinpath(PACKAGED)


def algo_class(algo: str) -> type:
    import stable_baselines3 as sb3

    return {a: getattr(sb3, a.upper()) for a in ALGOS}[algo]


def file_of(algo: str, directory: Path | None = None) -> Path | Traversable:
    """The hyperparameter file of ``algo``: ``<directory>/<algo>.yml``, or the packaged one."""
    if directory is not None:
        return Path(directory) / f"{algo}.yml"
    return default_dir().joinpath(f"{algo}.yml")


def load(algo: str, env_id: str, body: str | None = None, directory: Path | None = None) -> dict:
    """The merged section of ``<directory>/<algo>.yml`` (default: the packaged file) for
    ``env_id`` (and ``body``), checked against the algorithm's constructor. Raises
    ``InvalidParameterError``."""
    import yaml

    choice("algo", algo, ALGOS)
    path = file_of(algo, directory)
    if not path.is_file():
        raise InvalidParameterError(
            f"no hyperparameter file {path}: the folder given by --hyperparams must hold "
            f"{algo}.yml"
            if directory is not None
            else f"the installed package has no hyperparameter file {algo}.yml in "
            f"twolink_ve/baselines/{PACKAGED}/ (a broken install: reinstall twolink-ve); "
            f"or pass --hyperparams DIR holding {algo}.yml"
        )
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        raise InvalidParameterError(f"cannot read the hyperparameter file {path}: {e}") from None
    if not isinstance(data, dict) or env_id not in data:
        raise InvalidParameterError(f"{path} has no section {env_id!r}")

    def section(name: str) -> dict:
        s = data[name] or {}
        if not isinstance(s, dict):
            raise InvalidParameterError(
                f"{path} [{name}]: expected a mapping of hyperparameters, not {s!r}"
            )
        for k in ("policy_kwargs", "env_kwargs"):  # before a body's section is merged in
            if not isinstance(s.get(k, {}), dict):
                raise InvalidParameterError(f"{path}: `{k}` must be a mapping")
        return dict(s)

    params = section(env_id)
    key = f"{env_id}:{body}" if body else None
    if key is not None and key in data:
        override = section(key)
        for k in ("policy_kwargs", "env_kwargs"):
            if k in override and k in params:
                override[k] = {**params[k], **override[k]}
        params.update(override)
    accepted = set(inspect.signature(algo_class(algo).__init__).parameters) - {"self", "env"}
    unknown = sorted(set(params) - accepted - set(SPECIAL_KEYS))
    if unknown:
        raise InvalidParameterError(
            f"{path} [{key if key in data else env_id}]: unknown keys {unknown} for {algo}"
        )
    act = params.get("policy_kwargs", {}).get("activation_fn")
    if act is not None and not (isinstance(act, str) and act in _ACTIVATIONS):
        raise InvalidParameterError(
            f"{path}: activation_fn {act!r}: expected one of {', '.join(_ACTIVATIONS)}"
        )
    n_envs = params.get("n_envs", 1)
    if isinstance(n_envs, bool) or not isinstance(n_envs, int) or n_envs < 1:
        raise InvalidParameterError(f"{path}: n_envs = {n_envs!r}: expected an integer >= 1")
    if params.get("noise_type") not in (None, "normal", "ornstein-uhlenbeck"):
        raise InvalidParameterError(
            f"{path}: noise_type {params['noise_type']!r}: expected 'normal' or "
            "'ornstein-uhlenbeck'"
        )
    return params


def _linear(start: float):
    def schedule(progress_remaining: float) -> float:
        return progress_remaining * start

    return schedule


def constructor_kwargs(params: dict, n_actions: int | None) -> dict:
    """The algorithm's keyword arguments from a loaded section (schedules, activation
    functions and action noise built)."""
    import numpy as np
    import torch

    kwargs = {k: v for k, v in params.items() if k not in SPECIAL_KEYS}
    for k in ("learning_rate", "clip_range"):
        v = kwargs.get(k)
        if isinstance(v, str) and v.startswith("lin_"):
            kwargs[k] = _linear(float(v[4:]))
    pk = dict(params.get("policy_kwargs", {}))
    if "activation_fn" in pk:
        pk["activation_fn"] = getattr(torch.nn, _ACTIVATIONS[pk["activation_fn"]])
    if pk:
        kwargs["policy_kwargs"] = pk
    if params.get("noise_type") and n_actions:
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        cls = (
            NormalActionNoise if params["noise_type"] == "normal" else OrnsteinUhlenbeckActionNoise
        )
        std = float(params.get("noise_std", 0.1))
        kwargs["action_noise"] = cls(np.zeros(n_actions), std * np.ones(n_actions))
    return kwargs
