"""The GA run of the ``evolve`` binary driven from Python, its fitness evaluations in this
process or on a Ray cluster::

    python -m twolink_ve.evolve --executor local --generations 10 --out runs/a
    python -m twolink_ve.evolve --executor ray --address auto --out runs/b
    python -m twolink_ve.evolve --executor ray --resume runs/b
    python -m twolink_ve.evolve eval --genome 0,0,0,7,8,4,5   # the binary's other commands

Same flags, same run folder and the same files as the native ``evolve``, byte for byte but
for the wall-time ``seconds`` column. The driver asks the native run for the genomes it does
not know yet, has them learned (here, with the GIL released; or dealt into batches, each a
Ray task that learns its batch on the node's cores), and tells the run the evaluations,
keyed by genome: the result does not depend on the number of workers or on the order in
which answers come back. A task whose worker dies is sent again (``--max-retries``) and
reported; the checkpoint written after every generation is untouched by a failure, and
``--resume`` continues from it with either executor.

In Python: :func:`main` (the command line), :func:`drive` (the run, through the native loop
:meth:`twolink_ve.trainers.Evolution.run`), and the executors
:class:`LocalExecutor` and :class:`RayExecutor`. The run itself is
:class:`twolink_ve.trainers.Evolution`.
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
