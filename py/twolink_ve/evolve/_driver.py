"""The run of :mod:`twolink_ve.evolve`: :func:`drive`."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from twolink_ve.trainers import Evolution, RunDir, merge_evaluations


class Executor(Protocol):
    """Learns the genomes of one generation; see ``_executors``."""

    name: str

    def describe(self) -> str: ...

    def evaluate(self, genomes: np.ndarray, settings: str, generation: int) -> list[dict]: ...

    def close(self) -> None: ...


def drive(
    evolution: Evolution,
    run: RunDir,
    executor: Executor,
    *,
    log: Callable[[str], None] = lambda _msg: None,
) -> dict[str, Any]:
    """Runs every generation left through :meth:`Evolution.run`, the executor learning the
    genomes and the folder saved after each; then writes the final files and returns the
    figures of ``best.json``. A failure stops the run with the folder as it was after the
    last generation done."""
    settings = evolution.settings_toml

    def evaluate(genomes: np.ndarray, generation: int) -> dict[str, np.ndarray]:
        return merge_evaluations(executor.evaluate(genomes, settings, generation))

    evolution.run(evaluate, run_dir=run, log=log)
    return run.finish(evolution)
