"""Time series of a run: ``time`` plus named signals (``unit.variable``, or the system's own names)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass
class RunResult:
    time: np.ndarray
    signals: dict[str, np.ndarray]
    metadata: dict = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no signal {name!r}; recorded: {', '.join(sorted(self.signals))}") from None

    def at(self, name: str, t: float) -> float:
        """Linearly interpolated value of signal ``name`` at time ``t``."""
        return float(np.interp(t, self.time, self[name]))

    def names(self) -> list[str]:
        return list(self.signals)

    @classmethod
    def from_csv(cls, path: str | Path) -> RunResult:
        return cls.from_file(path)

    @classmethod
    def from_file(cls, path: str | Path, *, max_points: int | None = None) -> RunResult:
        """A results file (.csv or .parquet) read back, in chunks.

        With ``max_points``, a longer run is decimated as it is read so that
        memory stays bounded: consecutive samples are taken in buckets of
        ``k = ceil(2 n / max_points)``, and each bucket becomes two samples,
        the minimum of every signal over the bucket at its first time and the
        maximum at its last, so peaks survive in a figure.
        """
        path = Path(path)
        names, chunks, n_rows = _chunks(path)
        k = 1 if max_points is None or n_rows <= max_points else math.ceil(2 * n_rows / max_points)
        kept: list[np.ndarray] = []
        pending = np.empty((0, len(names)))
        for chunk in chunks:
            if k == 1:
                kept.append(chunk)
                continue
            pending = np.vstack([pending, chunk])
            whole = len(pending) // k * k
            if whole:
                kept.append(_envelope(pending[:whole], k))
                pending = pending[whole:]
        if k > 1 and len(pending):
            kept.append(_envelope(pending, len(pending)))
        data = np.vstack(kept) if kept else np.empty((0, len(names)))
        return cls(data[:, 0].copy(), {name: data[:, i].copy() for i, name in enumerate(names[1:], start=1)})

    def to_csv(self, path: str | Path) -> None:
        names = self.names()
        table = np.column_stack([self.time, *[self.signals[n] for n in names]])
        np.savetxt(path, table, delimiter=",", header=",".join(["time", *names]), comments="", fmt="%.17g")


_CHUNK_ROWS = 1024  # small blocks: fewer large transient strings, so the heap does not grow with the file


def _chunks(path: Path):
    """(column names, an iterator of row blocks, the number of rows) of a results file."""
    if not path.is_file():
        raise ValueError(f"{path}: no such results file")
    if path.suffix == ".parquet":
        try:
            import pyarrow.parquet as pq
        except ImportError:
            raise ValueError(f"{path}: reading parquet needs pyarrow: pip install 'rover-cosim[parquet]'") from None
        file = pq.ParquetFile(str(path))
        names = file.schema_arrow.names
        blocks = (np.column_stack([batch.column(i).to_numpy() for i in range(len(names))]) for batch in file.iter_batches(_CHUNK_ROWS))
        n_rows = file.metadata.num_rows
    else:
        with path.open("rb") as f:
            n_rows = max(sum(block.count(b"\n") for block in iter(lambda: f.read(1 << 20), b"")) - 1, 0)
        with path.open() as f:
            names = f.readline().strip().split(",")

        def blocks_of_csv():
            with path.open() as f:
                f.readline()
                while True:
                    lines = [line for _, line in zip(range(_CHUNK_ROWS), f) if line.strip()]
                    if not lines:
                        return
                    yield np.loadtxt(lines, delimiter=",", ndmin=2)

        blocks = blocks_of_csv()
    if not names or names[0] != "time":
        raise ValueError(f"{path}: the first column must be 'time', found {names[0] if names else None!r}")
    return names, blocks, n_rows


def _envelope(rows: np.ndarray, k: int) -> np.ndarray:
    """Buckets of ``k`` rows -> (minimum at the first time, maximum at the last) per bucket."""
    buckets = rows.reshape(-1, k, rows.shape[1])
    low, high = buckets.min(axis=1), buckets.max(axis=1)
    low[:, 0], high[:, 0] = buckets[:, 0, 0], buckets[:, -1, 0]
    return np.stack([low, high], axis=1).reshape(-1, rows.shape[1])
