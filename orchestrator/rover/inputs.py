"""Driver inputs: per-wheel torque [N m] and steering [rad] as functions of time,
the speed hold (model §8) and the yaw-rate hold that add closed-loop torques on
top, and a path the driver follows by steering.

The piecewise :class:`Schedule` lives with the driver unit, which evaluates
the same schedules inside an FMU (for tools that replay the inputs).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from driver_fmu.holds import PIGains
from driver_fmu.path import Path
from driver_fmu.ports import DEFAULT_HEADING_GAIN
from driver_fmu.schedule import Schedule
from driver_fmu.traction import TractionControl


@dataclass(frozen=True)
class SpeedHold:
    """Hold the chassis speed at ``target`` [m/s]: each wheel adds ``share[i]`` times the
    PI torque (0: not held, e.g. a failed motor); the integral starts at ``torque0`` [N m].
    ``along_wheels``: the speed along wheel 1's heading (crab steering), else v_x."""

    target: Schedule
    gains: PIGains
    share: tuple[Schedule, ...]
    torque0: float = 0.0
    along_wheels: bool = False


@dataclass(frozen=True)
class YawRateHold:
    """Hold the chassis yaw rate at ``target`` [rad/s] (None: at the one a skid-steered path
    asks for), raised by ``heading_gain`` [1/s] times the heading error to the target's
    integral: each wheel adds ``side[i]`` times the PI torque (+1 right, -1 left, 0 none)."""

    target: Schedule | None
    gains: PIGains
    side: tuple[Schedule, ...]
    heading_gain: float = DEFAULT_HEADING_GAIN


@dataclass(frozen=True)
class PathFollowing:
    """Follow ``path`` by pure pursuit with ``steering`` (a geometry of
    :mod:`driver_fmu.steering`), looking ``lookahead`` [m] ahead, commanding at most
    ``max_steer`` [rad]."""

    path: Path
    steering: str
    lookahead: float
    max_steer: float


@dataclass(frozen=True)
class DriveInputs:
    """Torque and steering schedules of every wheel (index 0 is wheel 1), and optional speed
    and yaw-rate holds, a path to follow and a traction control."""

    torque: tuple[Schedule, ...]
    steer: tuple[Schedule, ...]
    terrain_z: tuple[Schedule, ...] = field(default=())
    speed_hold: SpeedHold | None = None
    yaw_hold: YawRateHold | None = None
    path: PathFollowing | None = None
    traction: TractionControl | None = None

    def __post_init__(self) -> None:
        if len(self.torque) != len(self.steer):
            raise ValueError("torque and steer need one schedule per wheel each")
        if not self.terrain_z:
            object.__setattr__(self, "terrain_z", tuple(Schedule.constant(0.0) for _ in self.torque))
        if self.speed_hold is not None and len(self.speed_hold.share) != len(self.torque):
            raise ValueError("the speed hold needs one share schedule per wheel")
        if self.yaw_hold is not None and len(self.yaw_hold.side) != len(self.torque):
            raise ValueError("the yaw-rate hold needs one side schedule per wheel")
        if self.yaw_hold is not None and self.yaw_hold.target is None and (self.path is None or self.path.steering != "skid"):
            raise ValueError("a yaw-rate hold without a target needs a skid-steered path to set it")
        if self.path is not None:
            self.path.path.check_lookahead(self.path.lookahead)

    @property
    def holds(self) -> bool:
        """Whether the driver adds a hold's torque (speed or yaw rate) to the schedules'."""
        return self.speed_hold is not None or self.yaw_hold is not None

    @property
    def closes_torque(self) -> bool:
        """Whether the wheels get the driver's closed-loop ``drive_torque``: with a hold or the traction control."""
        return self.holds or self.traction is not None

    @property
    def closed_loop(self) -> tuple[str, ...]:
        """The chassis outputs the driver's closed loops read (names of model §5)."""
        names = []
        if self.speed_hold is not None:
            names += ["vx", "vy"] if self.speed_hold.along_wheels else ["vx"]
        if self.yaw_hold is not None:
            names += ["yaw_rate", "yaw"] if self.yaw_hold.target is not None else ["yaw_rate"]
        if self.path is not None:
            names += ["X", "Y", *(["yaw"] if "yaw" not in names else [])]
            names += ["vx"] if self.path.steering == "skid" and "vx" not in names else []
        return tuple(names)

    @property
    def n_wheels(self) -> int:
        return len(self.torque)

    def breakpoints(self, t_start: float, t_end: float) -> list[float]:
        """Sorted switching instants strictly inside (t_start, t_end)."""
        schedules = [*self.torque, *self.steer, *self.terrain_z]
        if self.speed_hold is not None:
            schedules += [self.speed_hold.target, *self.speed_hold.share]
        if self.yaw_hold is not None:
            schedules += [*([self.yaw_hold.target] if self.yaw_hold.target is not None else []), *self.yaw_hold.side]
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
