"""The generation loop of a run driven from Python: ask the native run which genomes it does
not know yet, have an executor learn them, tell the run, save the folder."""

from __future__ import annotations

import time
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


def progress_line(row: dict[str, Any], total: int) -> str:
    """The log line of a generation, as the native ``evolve`` prints it off a terminal."""
    return (
        f"generation {row['generation']}/{total}: mean {row['mean_fitness']:.0f}  "
        f"best {row['best_fitness']} ({row['best_genome']})  learners {row['learners']}  "
        f"learning runs {row['learning_runs']}  ({row['seconds']:.2f} s)"
    )


def drive(
    evolution: Evolution,
    run: RunDir,
    executor: Executor,
    *,
    log: Callable[[str], None] = lambda _msg: None,
) -> dict[str, Any]:
    """Runs every generation left, saving the checkpoint and ``generations.csv`` after
    each, then writes the final files; returns the figures of ``best.json``. A failure
    stops the run with the folder as it was after the last generation done."""
    total = evolution.generations
    settings = evolution.settings_toml
    while not evolution.finished:
        start = time.perf_counter()
        genomes = evolution.ask()
        parts = executor.evaluate(genomes, settings, evolution.generation) if len(genomes) else []
        row = evolution.tell(merge_evaluations(parts), seconds=time.perf_counter() - start)
        run.save_generation(evolution)
        log(progress_line(row, total))
    return run.finish(evolution)
