"""The baselines' output files: written whole or not at all, into folders checked first."""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from twolink_ve._core import InvalidParameterError

__all__ = [
    "check_folder",
    "holds_nothing",
    "remove_temporaries",
    "write_csv",
    "write_file",
    "write_json",
]


#: The ending of a file being written (``.NAME.PID.tmp`` beside ``NAME``): a kill may leave one.
TEMPORARY = ".tmp"


def write_file(path: Path, data: bytes) -> None:
    """Writes ``data`` to ``path`` whole or not at all: a kill, a full disk or a power cut
    leaves the old file. The temporary file is this process's own and is flushed to disk
    before it is renamed into place."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}{TEMPORARY}")
    try:
        with tmp.open("wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_json(path: Path, data: Any, indent: int = 1) -> None:
    """``data`` as indented JSON and a newline (NumPy scalars and arrays as numbers and
    lists), written by :func:`write_file`."""
    write_file(path, (json.dumps(data, indent=indent, default=_jsonable) + "\n").encode())


def _jsonable(x: Any) -> Any:
    if isinstance(x, (np.generic, np.ndarray)):
        return x.tolist()
    raise TypeError(f"not JSON serialisable: {type(x)}")


def write_csv(path: Path, fields: list[str], rows: Iterable[dict[str, Any]]) -> None:
    """``rows`` as CSV under the header ``fields`` (a row's other keys left out), written
    by :func:`write_file`."""
    with io.StringIO(newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
        write_file(path, f.getvalue().encode())


def remove_temporaries(folder: Path) -> None:
    """Removes the temporary files in ``folder`` that writers killed before their rename
    left (``.NAME.PID.tmp`` of a process that no longer runs); another's live writes stay."""
    for p in folder.glob(f".*{TEMPORARY}"):
        pid = p.name[: -len(TEMPORARY)].rpartition(".")[2]
        if not pid.isdigit() or not p.is_file() or p.is_symlink():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            p.unlink(missing_ok=True)
        except (PermissionError, OverflowError, ValueError):
            pass  # alive, another user's, or no process number


def holds_nothing(folder: Path, own: tuple[str, ...] = ()) -> bool:
    """Whether ``folder`` holds nothing but the names in ``own`` (files, or folders that hold
    nothing) and temporary files a killed writer left."""
    return all(
        (p.name.startswith(".") and p.name.endswith(TEMPORARY))
        or (p.name in own and (p.is_file() or (p.is_dir() and holds_nothing(p))))
        for p in folder.iterdir()
    )


def check_folder(path: Path | str, name: str) -> None:
    """Refuses ``path`` as a folder to write into, before any work, when it or the nearest
    of its parents that exists is not a folder this process may write into."""
    p = Path(path).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    if not p.is_dir():
        raise InvalidParameterError(f"invalid {name} {path}: {p} is not a folder")
    if not os.access(p, os.W_OK | os.X_OK):
        raise InvalidParameterError(f"invalid {name} {path}: the folder {p} is not writable")
