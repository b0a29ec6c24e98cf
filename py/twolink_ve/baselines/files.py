"""The baselines' output files: written whole or not at all, into folders checked first."""

from __future__ import annotations

import os
from pathlib import Path

from twolink_ve._core import InvalidParameterError

__all__ = ["check_folder", "write_file"]


def write_file(path: Path, data: bytes) -> None:
    """Writes ``data`` to ``path`` whole or not at all: a kill leaves the old file."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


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
