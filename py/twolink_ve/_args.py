"""The arguments only Python checks: the envs' ``observe``, ``genome`` (and what it may not
be combined with), seeds, flags and reset options, and the CLIs' integers. The native side
reads and checks every other argument; one left out takes the core's default (``DEFAULTS``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from numbers import Integral
from typing import Any

import numpy as np

from twolink_ve._core import InvalidParameterError, defaults, genome_phenotype

DEFAULTS = defaults()

OBSERVE = {
    "all": (True, True),
    "angles": (True, False),
    "rates": (False, True),
    "none": (False, False),
}


def cli_integer(text: str, lo: int = 0) -> int:
    """A command-line integer of at least ``lo`` (argparse's ``type=``): the two CLIs'
    rule, with the value in the message."""
    import argparse

    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: expected an integer") from None
    if v < lo:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: expected an integer >= {lo}")
    return v


def cli_positive(text: str) -> int:
    return cli_integer(text, 1)


def choice(name: str, value: Any, allowed: Sequence[str]) -> str:
    if not isinstance(value, str) or value not in allowed:
        names = ", ".join(repr(a) for a in allowed)
        raise InvalidParameterError(f"invalid {name} {value!r}: expected one of {names}")
    return value


def flag(name: str, value: Any) -> bool:
    """True or False (a NumPy bool too); anything else, even 1 or "no", is refused."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise InvalidParameterError(f"invalid parameter `{name}` = {value!r}: expected True or False")


def seed(value: Any) -> int | None:
    """A reset's seed: None, or an integer >= 0 (a NumPy one too) as the Python ``int``
    Gymnasium's seeding takes. Anything else (a bool, a float, a string) is refused."""
    if value is None:
        return None
    if isinstance(value, Integral) and not isinstance(value, bool) and value >= 0:
        return int(value)
    raise InvalidParameterError(f"invalid seed {value!r}: expected None or an integer >= 0")


def init_state(options: Any, taken: tuple[str, ...] = ("init_state",)) -> Any:
    """The ``init_state`` of ``reset(options=...)``, or None: ``options`` is a dict of the
    options ``taken`` (the single env's, or the vector env's with ``reset_mask``) or None."""
    if options is None:
        return None
    if not isinstance(options, Mapping):
        raise InvalidParameterError(f"invalid reset options {options!r}: expected a dict or None")
    unknown = set(options) - set(taken)
    if unknown:
        names = " and ".join(repr(t) for t in taken)
        raise InvalidParameterError(
            f"unknown reset options {sorted(unknown)}: expected only {names}"
        )
    return options.get("init_state")


def learner(
    *, stiffness: Any, damping: Any, genome: Any, observe: str | None, actions: Any
) -> tuple[dict[str, Any], tuple[int, ...] | None]:
    """Body, observed variables and actions of the native constructor — the genome's, or as
    given (None: the core's default) — and the genome's genes, if one was given."""
    if genome is None:
        angles, rates = OBSERVE[choice("observe", "all" if observe is None else observe, OBSERVE)]
        body = {"stiffness": stiffness, "damping": damping, "actions": actions}
        return {"angles": angles, "rates": rates, **body}, None
    given = {"stiffness": stiffness, "damping": damping, "observe": observe, "actions": actions}
    clash = [n for n, v in given.items() if v is not None]
    if clash:
        raise InvalidParameterError(
            f"`genome` sets body, observed variables and actions; do not also pass {clash}"
        )
    g, angles, rates, act, k, c = genome_phenotype(genome)
    kwargs = {"angles": angles, "rates": rates, "actions": act, "stiffness": k, "damping": c}
    return kwargs, tuple(g)
