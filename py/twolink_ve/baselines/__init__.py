"""Stable-Baselines3 baselines on ``TwoLinkVE-v0`` and the comparison study.

``python -m twolink_ve.baselines train|compare|report`` (see ``--help``). Needs the
``baselines`` extra: ``pip install "twolink-ve[baselines]"``. Modules: ``vec_env``
(:class:`NativeVecEnv`), ``train`` and ``hyperparams`` (one SB3 run), ``native`` (the
paper's Q-learner), ``metrics`` and ``stats``, ``compare`` and ``report`` (the matrix).
"""

from __future__ import annotations

#: The modules of the ``[baselines]`` extra that the commands import (the report's figures
#: are optional and say so themselves).
EXTRA_MODULES = ("stable_baselines3", "torch", "yaml")


def missing_extra(e: ModuleNotFoundError, who: str) -> str | None:
    """What to tell the user when ``who`` (a command, a module) could not import a module of
    the extra: the module and how to install it; None for any other missing module."""
    root = (e.name or "").partition(".")[0]
    if root not in EXTRA_MODULES:
        return None
    return (
        f"{who} needs the `{root}` module, part of the [baselines] extra: "
        'pip install "twolink-ve[baselines]"'
    )
