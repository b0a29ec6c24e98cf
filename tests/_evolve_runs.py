"""Helpers of the evolve tests: small settings and run-folder comparisons."""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SMALL = ["--seed", "3", "--population", "12", "--generations", "3", "--trials", "30"]
SAME_BYTES = ("config.toml", "best.json", "response.csv", "response.png", "fitness.png")


def generations_without_time(run: Path) -> list[str]:
    return [line.rsplit(",", 1)[0] for line in (run / "generations.csv").read_text().splitlines()]


def checkpoint_without_time(run: Path) -> dict:
    cp = json.loads((run / "checkpoint.json").read_text())
    for row in cp["history"]:
        row.pop("seconds")
    return cp


def assert_same_run(a: Path, b: Path) -> None:
    """Two run folders hold the same run: every file equal, the wall times aside."""
    assert generations_without_time(a) == generations_without_time(b)
    assert checkpoint_without_time(a) == checkpoint_without_time(b)
    for name in SAME_BYTES:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert sorted(p.name for p in a.iterdir()) == sorted(p.name for p in b.iterdir())
