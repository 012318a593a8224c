"""``[inputs.path]`` of a scenario: the waypoints a driver follows, given inline or as a file.

    [inputs.path]
    points = [[0.0, 0.0], [20.0, 0.0], [35.0, 15.0]]   # (X, Y) [m], world frame; or
    file = "paths/slalom.csv"                         # two columns X, Y [m], an optional header line
    lookahead = 4.0                                   # [m], pure pursuit's look-ahead distance

The rover starts at X = Y = 0 heading along +X; a path is followed past its
ends along its first and last segments.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path as FilePath

from driver_fmu.path import Path, PathError
from driver_fmu.ports import DEFAULT_LOOKAHEAD

from .tables import ScenarioError, Table


def _points_from_file(table: Table, file: FilePath) -> list[tuple[float, float]]:
    key = table.key("file")
    if not file.is_file():
        why = "is not a file" if file.exists() else "does not exist"
        raise ScenarioError(table.file, key, f"expected a path file (CSV of X, Y), {file} {why}")
    points: list[tuple[float, float]] = []
    header_allowed = True
    with file.open(newline="") as handle:
        for line, row in enumerate(csv.reader(handle), start=1):
            if not row or row[0].lstrip().startswith("#"):
                continue
            try:
                values = [float(v) for v in row]
            except ValueError:
                if header_allowed:
                    header_allowed = False
                    continue
                raise ScenarioError(table.file, key, f"{file}, line {line}: expected two numbers X, Y, got {row!r}") from None
            header_allowed = False
            if len(values) != 2 or not all(math.isfinite(v) for v in values):
                raise ScenarioError(table.file, key, f"{file}, line {line}: expected two finite numbers X, Y, got {row!r}")
            points.append((values[0], values[1]))
    return points


def read_path(table: Table) -> tuple[Path, float] | None:
    """The path and look-ahead [m] of ``[inputs.path]``, or None without one."""
    if not table.data:
        return None
    if table.has("points") == table.has("file"):
        raise table.error("points", "expected the waypoints as points = [[X, Y], ...] or as file = \"path.csv\" (one of them)")
    if table.has("points"):
        points = table.vectors("points", 2, "a pair of finite numbers [X, Y]", count=(0, 1 << 30))
        key = table.key("points")
    else:
        name = table.string("file", required=True)
        file = FilePath(name) if FilePath(name).is_absolute() else table.file.parent / name
        points = _points_from_file(table, file)
        key = table.key("file")
    lookahead = table.number("lookahead", DEFAULT_LOOKAHEAD, positive=True)
    table.done()
    try:
        path = Path(tuple(points))
        path.check_lookahead(lookahead)
    except PathError as exc:
        raise ScenarioError(table.file, key, str(exc)) from None
    return path, lookahead
