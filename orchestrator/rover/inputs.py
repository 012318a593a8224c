"""Driver inputs: per-wheel torque [N m] and steering [rad] as functions of time.

The piecewise :class:`Schedule` lives with the driver-schedule unit, which
evaluates the same schedules inside an FMU (for tools that replay the inputs).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from driver_fmu.schedule import Schedule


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
