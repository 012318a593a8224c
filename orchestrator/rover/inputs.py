"""Driver inputs: per-wheel torque [N m] and steering [rad] as functions of time,
and the speed hold (SPEC §8) that adds a closed-loop torque on top.

The piecewise :class:`Schedule` lives with the driver unit, which evaluates
the same schedules inside an FMU (for tools that replay the inputs).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from driver_fmu.schedule import Schedule
from driver_fmu.speed_hold import SpeedHoldGains


@dataclass(frozen=True)
class SpeedHold:
    """Hold the chassis speed at ``target`` [m/s]: each wheel adds ``share[i]`` times the
    PI torque (0: not held, e.g. a failed motor); the integral starts at ``torque0`` [N m]."""

    target: Schedule
    gains: SpeedHoldGains
    share: tuple[Schedule, ...]
    torque0: float = 0.0


@dataclass(frozen=True)
class DriveInputs:
    """Torque and steering schedules of every wheel (index 0 is wheel 1), and an optional speed hold."""

    torque: tuple[Schedule, ...]
    steer: tuple[Schedule, ...]
    terrain_z: tuple[Schedule, ...] = field(default=())
    speed_hold: SpeedHold | None = None

    def __post_init__(self) -> None:
        if len(self.torque) != len(self.steer):
            raise ValueError("torque and steer need one schedule per wheel each")
        if not self.terrain_z:
            object.__setattr__(self, "terrain_z", tuple(Schedule.constant(0.0) for _ in self.torque))
        if self.speed_hold is not None and len(self.speed_hold.share) != len(self.torque):
            raise ValueError("the speed hold needs one share schedule per wheel")

    @property
    def n_wheels(self) -> int:
        return len(self.torque)

    def breakpoints(self, t_start: float, t_end: float) -> list[float]:
        """Sorted switching instants strictly inside (t_start, t_end)."""
        schedules = [*self.torque, *self.steer, *self.terrain_z]
        if self.speed_hold is not None:
            schedules += [self.speed_hold.target, *self.speed_hold.share]
        points = {t for s in schedules for t in s.breakpoints}
        return sorted(t for t in points if t_start < t < t_end)

    def at(self, t: float) -> tuple[list[float], list[float], list[float]]:
        """Open-loop torque, steering and terrain height of every wheel at ``t``."""
        return [s(t) for s in self.torque], [s(t) for s in self.steer], [s(t) for s in self.terrain_z]


def uniform(n_wheels: int, schedule: Schedule, wheels: Sequence[int] | None = None) -> tuple[Schedule, ...]:
    """``schedule`` on the given 1-based wheels (all by default), zero elsewhere."""
    chosen = set(range(1, n_wheels + 1) if wheels is None else wheels)
    zero = Schedule.constant(0.0)
    return tuple(schedule if i in chosen else zero for i in range(1, n_wheels + 1))
