"""Streaming CSV of a run: ``time`` first, then one column per signal.

Rows are buffered and flushed at least every ``flush_interval`` seconds of
wall time, so a run that dies keeps what it computed; values are written with
17 significant digits, so the file holds the exact doubles.
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Sequence
from pathlib import Path


class CsvRecorder:
    def __init__(self, path: str | Path, names: Sequence[str], *, flush_interval: float = 1.0) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = self.path.open("w", newline="")
        self._file.write(",".join(["time", *names]) + "\n")
        self._buffer: list[str] = []
        self._flush_interval = flush_interval
        self._last_flush = wallclock.monotonic()

    def write(self, t: float, values: Sequence[float]) -> None:
        self._buffer.append(",".join(map(repr, (t, *values))))
        if len(self._buffer) >= 256:
            now = wallclock.monotonic()
            if now - self._last_flush >= self._flush_interval:
                self.flush()
                self._last_flush = now

    def flush(self) -> None:
        if self._buffer:
            self._file.write("\n".join(self._buffer) + "\n")
            self._buffer.clear()
        self._file.flush()

    def close(self) -> None:
        if not self._file.closed:
            self.flush()
            self._file.close()
