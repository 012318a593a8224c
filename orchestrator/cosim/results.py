"""Time series of a run: ``time`` plus named signals (``unit.variable``, or the system's own names)."""

from __future__ import annotations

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
        path = Path(path)
        with path.open() as f:
            header = f.readline().strip().split(",")
            has_rows = bool(f.readline().strip())
        if header[0] != "time":
            raise ValueError(f"{path}: the first column must be 'time', found {header[0]!r}")
        if not has_rows:  # a run that failed before its first recorded step
            data = np.empty((0, len(header)))
        else:
            data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        return cls(data[:, 0].copy(), {name: data[:, i].copy() for i, name in enumerate(header[1:], start=1)})

    def to_csv(self, path: str | Path) -> None:
        names = self.names()
        table = np.column_stack([self.time, *[self.signals[n] for n in names]])
        np.savetxt(path, table, delimiter=",", header=",".join(["time", *names]), comments="", fmt="%.17g")
