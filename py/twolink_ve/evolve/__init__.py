"""The ``evolve`` binary's GA run driven from Python, its fitness learned in this process or
on a Ray cluster::

    python -m twolink_ve.evolve --executor local --generations 10 --out runs/a
    python -m twolink_ve.evolve --executor ray --address auto --out runs/b
    python -m twolink_ve.evolve --executor ray --resume runs/b
    python -m twolink_ve.evolve eval --genome 0,0,0,7,8,4,5   # the binary's other commands

The same flags, run folder and files as the native ``evolve``, byte for byte but for the
wall-time ``seconds`` column. :func:`drive` runs the native loop
(:meth:`twolink_ve.trainers.Evolution.run`): each generation, the genomes the run does not
know yet go to an executor (:class:`LocalExecutor`, :class:`RayExecutor`), whose answers,
keyed by genome, make the result independent of the number of workers and of the order of
the answers. A failure leaves the last checkpoint as it was, and ``--resume`` continues
from it with either executor. :func:`main` is the command line.
"""

from __future__ import annotations

from twolink_ve.evolve._cli import main, parser
from twolink_ve.evolve._driver import drive
from twolink_ve.evolve._executors import (
    INSTALL_HINT,
    BatchLostError,
    LocalExecutor,
    RayExecutor,
    RayMissingError,
    RayUnreachableError,
    Retry,
    split,
)

__all__ = [
    "INSTALL_HINT",
    "BatchLostError",
    "LocalExecutor",
    "RayExecutor",
    "RayMissingError",
    "RayUnreachableError",
    "Retry",
    "drive",
    "main",
    "parser",
    "split",
]
