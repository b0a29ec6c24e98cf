"""What the benchmarks share (standard library only, so that they run with any Python 3)."""

from __future__ import annotations

import csv
import datetime as dt
import json
import os
import platform
import shutil
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TypeVar

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
EVOLVE = ROOT / "target" / "release" / "evolve"
T = TypeVar("T")


def cpu_model() -> str:
    """The CPU's model name, from /proc/cpuinfo where there is one."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def cores() -> int:
    """The cores this process may run on (as the native code's thread pools count them)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def utc_now() -> str:
    """Now, as the results files say when they were made: `2025-01-31 12:34 UTC`."""
    return f"{dt.datetime.now(dt.timezone.utc):%Y-%m-%d %H:%M} UTC"


def load_span(start: Sequence[float], end: Sequence[float]) -> str:
    """The 1-minute load average at the start and the end, from two `os.getloadavg()`."""
    return f"load average (1 min) {start[0]:.2f} at the start and {end[0]:.2f} at the end"


def table_head(*columns: str, right: int = 0) -> list[str]:
    """The header and rule lines of a Markdown table, the last `right` columns aligned right;
    an empty heading is written `| |`."""
    head = "|" + "".join(f" {c} |" if c else " |" for c in columns)
    return [head, "|---" * (len(columns) - right) + "|---:" * right + "|"]


def stopwatch(fn: Callable[..., T], *args, **kw) -> tuple[float, T]:
    """The wall time of `fn(*args, **kw)` in seconds, and what it returned."""
    t0 = time.perf_counter()
    out = fn(*args, **kw)
    return time.perf_counter() - t0, out


def in_turns(items: Sequence[T], k: int) -> list[T]:
    """The order of round `k` when rounds take turns: `items` rotated by `k`, so that drift
    of a shared machine's speed falls on all."""
    k %= len(items)
    return [*items[k:], *items[:k]]


def write_whole(path: Path, text: str) -> None:
    """Writes `text` to `path` through a temporary file beside it: whole or not at all."""
    tmp = path.with_suffix(".tmp")
    tmp.write_text(text)
    tmp.replace(path)


def output(*cmd: str, **kw) -> str:
    """The stdout of `cmd` run in the repository; raises when it fails (unless `check=False`)."""
    return subprocess.run(
        cmd, **{"check": True, "capture_output": True, "text": True, "cwd": ROOT, **kw}
    ).stdout


def version(*cmd: str, **kw) -> str:
    """What `cmd` prints (run as `output` runs it), stripped; "unknown" when it cannot run:
    a tool's version line, for a results file."""
    try:
        return output(*cmd, **kw).strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def commit() -> str:
    """The tree's commit, short, with "-dirty" when the tree has changes, for a results file
    ("unknown" outside a git checkout)."""
    return version("git", "describe", "--always", "--dirty")


def cargo(*args: str, **kw) -> subprocess.CompletedProcess:
    """Runs `cargo ARGS` in the repository; raises when it fails."""
    return subprocess.run(["cargo", *args], cwd=ROOT, check=True, **kw)


def example(name: str, *args: str, **kw) -> subprocess.CompletedProcess:
    """Runs the app crate's example `name` (release build) with `args`."""
    return cargo(
        "run", "-q", "--release", "-p", "twolink-ve-app", "--example", name, "--", *args, **kw
    )


def generations(run: Path) -> list[dict]:
    with open(run / "generations.csv", newline="") as f:
        return list(csv.DictReader(f))


def without_seconds(run: Path) -> list[str]:
    """The lines of a run folder's `generations.csv` without their last column, `seconds`:
    what two runs of the same settings must give alike."""
    return [ln.rsplit(",", 1)[0] for ln in (run / "generations.csv").read_text().splitlines()]


def evolve_into(evolve: Path, run: Path, start: list[str], threads: int, want: dict) -> None:
    """Makes or continues one run folder: a folder with a checkpoint is continued with
    `evolve --resume` (a finished run finishes at once and only redraws its figures) when its
    settings are `want` (by the flag that sets each: `seed`, `population`, `generations`,
    `trials`, `learning`), else the script stops; any other is started anew with the flags
    `start`."""
    if (run / "checkpoint.json").exists():
        cfg = json.loads((run / "checkpoint.json").read_text())["settings"]
        have = {
            "seed": cfg["seed"],
            "population": cfg["ga"]["population"],
            "generations": cfg["ga"]["generations"],
            "trials": cfg["learning"]["trials"],
            "learning": cfg["ga"].get("learning", "free"),
        }
        have = {k: have[k] for k in want}
        if have != want:
            sys.exit(f"{run} holds a run of other settings ({have}, wanted {want}): move it away")
        cmd = [str(evolve), "--resume", str(run)]
    else:
        if run.exists():
            shutil.rmtree(run)  # died before its first checkpoint: nothing to keep
        cmd = [str(evolve), *start, "--out", str(run)]
    cmd += ["--threads", str(threads), "--quiet"]
    print(" ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)
