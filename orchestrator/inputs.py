"""Driver inputs: per-wheel torque [N m] and steering [rad] as functions of time."""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Schedule:
    """A piecewise signal through the points (times[i], values[i]).

    ``hold``: values[i] from times[i] until times[i+1] (piecewise constant,
    switching at the stated instants). ``linear``: straight lines between the
    points. Before the first point and after the last one the signal is flat.
    """

    times: tuple[float, ...] = (0.0,)
    values: tuple[float, ...] = (0.0,)
    interpolation: str = "hold"

    def __post_init__(self) -> None:
        if len(self.times) != len(self.values) or not self.times:
            raise ValueError("a schedule needs as many times as values, at least one")
        if any(b < a for a, b in zip(self.times, self.times[1:])):
            raise ValueError(f"schedule times must not decrease: {self.times}")
        if self.interpolation not in ("hold", "linear"):
            raise ValueError(f"interpolation must be 'hold' or 'linear', got {self.interpolation!r}")
        if not all(math.isfinite(v) for v in (*self.times, *self.values)):
            raise ValueError("schedule times and values must be finite")

    @classmethod
    def constant(cls, value: float) -> Schedule:
        return cls((0.0,), (float(value),))

    def __call__(self, t: float) -> float:
        i = bisect.bisect_right(self.times, t) - 1
        if i < 0:
            return self.values[0]
        if self.interpolation == "hold" or i == len(self.times) - 1:
            return self.values[i]
        t0, t1 = self.times[i], self.times[i + 1]
        v0, v1 = self.values[i], self.values[i + 1]
        return v0 + (v1 - v0) * (t - t0) / (t1 - t0)

    def scaled(self, factor: float) -> Schedule:
        return Schedule(self.times, tuple(v * factor for v in self.values), self.interpolation)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Instants where the signal or its slope may jump."""
        return self.times


@dataclass(frozen=True)
class DriveInputs:
    """Torque and steering schedules of every wheel (index 0 is wheel 1)."""

    torque: tuple[Schedule, ...]
    steer: tuple[Schedule, ...]
    terrain_z: tuple[Schedule, ...] = field(default=())

    def __post_init__(self) -> None:
        if len(self.torque) != len(self.steer):
            raise ValueError("torque and steer need one schedule per wheel each")
        if not self.terrain_z:
            object.__setattr__(self, "terrain_z", tuple(Schedule.constant(0.0) for _ in self.torque))

    @property
    def n_wheels(self) -> int:
        return len(self.torque)

    def breakpoints(self, t_start: float, t_end: float) -> list[float]:
        """Sorted switching instants strictly inside (t_start, t_end)."""
        points = {t for s in (*self.torque, *self.steer, *self.terrain_z) for t in s.breakpoints}
        return sorted(t for t in points if t_start < t < t_end)

    def at(self, t: float) -> tuple[list[float], list[float], list[float]]:
        return [s(t) for s in self.torque], [s(t) for s in self.steer], [s(t) for s in self.terrain_z]


def uniform(n_wheels: int, schedule: Schedule, wheels: Sequence[int] | None = None) -> tuple[Schedule, ...]:
    """``schedule`` on the given 1-based wheels (all by default), zero elsewhere."""
    chosen = set(range(1, n_wheels + 1) if wheels is None else wheels)
    zero = Schedule.constant(0.0)
    return tuple(schedule if i in chosen else zero for i in range(1, n_wheels + 1))
