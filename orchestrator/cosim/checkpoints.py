"""Checkpoint files: a run's whole state on the disk, written so that a kill at any instant leaves
either the previous checkpoint or the new one, never a torn file.

A checkpoint holds the execution's :class:`~.execution.Checkpoint` (every unit's
serialized FMU state, the master's buffers, the manipulators' progress), the
recorder's (how much of the results file belongs to the run so far, the
consumers' attributes), the run's settings and FMU hashes (checked on resume),
and whatever the caller stored with it. It is a pickle: resume only your own runs'.
"""

from __future__ import annotations

import os
import pickle
from pathlib import Path
from typing import Any

FORMAT = "rover-cosim checkpoint 1"


class CheckpointError(ValueError):
    """A checkpoint file that is missing, unreadable, or of another run."""


def write_checkpoint(path: str | Path, data: dict[str, Any]) -> None:
    """Write ``data`` to ``path`` atomically and durably (a temporary file, fsync, rename, fsync of the folder)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".part")
    with tmp.open("wb") as f:
        pickle.dump({"format": FORMAT, **data}, f, protocol=pickle.HIGHEST_PROTOCOL)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    folder = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(folder)
    finally:
        os.close(folder)


def read_checkpoint(path: str | Path) -> dict[str, Any]:
    """The data of a checkpoint file; :class:`CheckpointError` naming the file if it is not one."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no checkpoint there (was the run started with a checkpoint interval?)")
    try:
        with path.open("rb") as f:
            data = pickle.load(f)
    except Exception as exc:
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(exc).__name__}: {exc})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not a checkpoint of this version (expected {FORMAT!r})")
    return data
