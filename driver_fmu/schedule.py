"""Driver input schedules: piecewise signals of time, their JSON form and their table of Real parameters.

Standard library only: the driver-schedule FMU evaluates the same schedules
the orchestrator hands to the wheel units.
"""

from __future__ import annotations

import bisect
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import cached_property

from .path import Path
from .ports import INTERPOLATIONS, MAX_WHEELS, TABLE_POINTS, table_variable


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
        return self._at(t, bisect.bisect_right(self.times, t) - 1)

    def at_communication_point(self, t: float) -> float:
        """The value at ``t``, taking a switching instant within 1e-9 s (relative) ahead as reached:
        a unit's time t_k + h may fall an ulp short of the instant t_(k+1) it stands for."""
        return self._at(t, bisect.bisect_right(self.times, t + 1e-9 * max(1.0, abs(t))) - 1)

    def _at(self, t: float, i: int) -> float:
        """The value at ``t`` on segment ``i`` (the last point at or before it)."""
        if i < 0:
            return self.values[0]
        if self.interpolation == "hold" or i == len(self.times) - 1:
            return self.values[i]
        t0, t1 = self.times[i], self.times[i + 1]
        v0, v1 = self.values[i], self.values[i + 1]
        return v0 + (v1 - v0) * (min(max(t, t0), t1) - t0) / (t1 - t0)

    def integral(self, t: float) -> float:
        """The integral of the signal from 0 to ``t`` >= 0 (exact for both interpolations)."""
        edges = [0.0, *(x for x in self.times if 0.0 < x < t), max(t, 0.0)]
        total = 0.0
        for lo, hi in zip(edges, edges[1:]):
            total += (self(lo) if self.interpolation == "hold" else 0.5 * (self(lo) + self(hi))) * (hi - lo)
        return total

    def scaled(self, factor: float) -> Schedule:
        return Schedule(self.times, tuple(v * factor for v in self.values), self.interpolation)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Instants where the signal or its slope may jump."""
        return self.times

    def as_dict(self) -> dict:
        return {"times": list(self.times), "values": list(self.values), "interpolation": self.interpolation}

    @classmethod
    def from_dict(cls, data: dict) -> Schedule:
        return cls(tuple(float(t) for t in data["times"]), tuple(float(v) for v in data["values"]), data.get("interpolation", "hold"))


@dataclass(frozen=True)
class PathProgram:
    """A path to follow (:mod:`.path`) with the ``steering`` geometry of a rover whose wheels
    are at ``positions`` ((x, y) [m] in the chassis frame, wheel 1 first)."""

    path: Path
    steering: str
    positions: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class DriverProgram:
    """What the driver unit plays: per-wheel torque and steering, the speed-hold target and
    each wheel's share of its torque, the yaw-rate target and each wheel's side (+1 right,
    -1 left, 0 not driven) of its torque, and a path to follow. Without a yaw-rate target,
    a skid-steered path sets it."""

    torque: tuple[Schedule, ...] = ()
    steer: tuple[Schedule, ...] = ()
    speed: Schedule | None = None
    hold: tuple[Schedule, ...] = ()
    yaw_rate: Schedule | None = None
    side: tuple[Schedule, ...] = ()
    path: PathProgram | None = None
    speed_along_wheels: bool = False  # hold the speed along wheel 1's heading (crab steering), not v_x

    @property
    def yaw_hold(self) -> bool:
        return self.yaw_rate is not None or (self.path is not None and self.path.steering == "skid")

    @cached_property
    def breakpoints(self) -> tuple[float, ...]:
        """Every instant where one of the schedules may jump or bend, in order."""
        schedules = [*self.torque, *self.steer, *self.hold, *self.side, *(s for s in (self.speed, self.yaw_rate) if s is not None)]
        return tuple(sorted({t for s in schedules for t in s.breakpoints}))


def encode_schedules(torque: Sequence[Schedule], steer: Sequence[Schedule], *, speed: Schedule | None = None,
                     hold: Sequence[Schedule] = (), yaw_rate: Schedule | None = None, side: Sequence[Schedule] = (),
                     path: PathProgram | None = None, speed_along_wheels: bool = False) -> str:
    """The per-wheel torque [N m] and steering [rad] schedules as one JSON text; with
    ``speed``, the speed-hold target [m/s] and each wheel's share ``hold`` of its torque;
    with ``yaw_rate`` [rad/s] or a skid-steered ``path``, each wheel's ``side``;
    ``speed_along_wheels``: the speed held is along wheel 1's heading."""
    program = DriverProgram(tuple(torque), tuple(steer), speed, tuple(hold), yaw_rate, tuple(side), path, speed_along_wheels)
    if len(torque) != len(steer) or (hold and len(hold) != len(torque)) or (side and len(side) != len(torque)):
        raise ValueError("torque, steer (and hold, side) need one schedule per wheel each")
    if program.yaw_hold and not side:
        raise ValueError("a yaw-rate hold needs each wheel's side")
    wheels = []
    for i, (t, s) in enumerate(zip(torque, steer)):
        wheel = {"torque": t.as_dict(), "steer": s.as_dict()}
        if speed is not None and hold:
            wheel["hold"] = hold[i].as_dict()
        if program.yaw_hold:
            wheel["side"] = side[i].as_dict()
        wheels.append(wheel)
    data: dict = {"wheels": wheels}
    if speed is not None:
        data["speed"] = speed.as_dict()
        if speed_along_wheels:
            data["speed_along_wheels"] = True
    if yaw_rate is not None:
        data["yaw_rate"] = yaw_rate.as_dict()
    if path is not None:
        data["path"] = {"points": [list(p) for p in path.path.points], "steering": path.steering,
                        "positions": [list(p) for p in path.positions]}
    return json.dumps(data, separators=(",", ":"))


def decode_schedules(text: str) -> DriverProgram:
    """Inverse of :func:`encode_schedules`; an empty text means no wheel is driven or steered."""
    if not text.strip():
        return DriverProgram()
    data = json.loads(text)
    wheels = data["wheels"]
    speed = Schedule.from_dict(data["speed"]) if "speed" in data else None
    hold = tuple(Schedule.from_dict(w["hold"]) if "hold" in w else Schedule.constant(0.0) for w in wheels) if speed else ()
    path = None
    if "path" in data:
        p = data["path"]
        path = PathProgram(Path(tuple(tuple(q) for q in p["points"])), p["steering"], tuple((float(x), float(y)) for x, y in p["positions"]))
    yaw_rate = Schedule.from_dict(data["yaw_rate"]) if "yaw_rate" in data else None
    side = tuple(Schedule.from_dict(w["side"]) if "side" in w else Schedule.constant(0.0) for w in wheels)
    program = DriverProgram(tuple(Schedule.from_dict(w["torque"]) for w in wheels), tuple(Schedule.from_dict(w["steer"]) for w in wheels),
                            speed, hold, yaw_rate, (), path, bool(data.get("speed_along_wheels", False)))
    return replace(program, side=side) if program.yaw_hold else program


def program_from_table(values: Mapping[str, object]) -> DriverProgram:
    """The program of the schedules' Real-parameter form: ``values`` maps the driver's ``table.*``
    parameter names to their values (:data:`~.ports.PORTS`); ``table.points`` > 0 breakpoints are used."""
    points = values[table_variable("points")]
    if points not in range(1, TABLE_POINTS + 1):
        raise ValueError(f"{table_variable('points')} = {points:g}: expected a whole number 1 to {TABLE_POINTS} (0 plays 'schedule')")
    points = int(points)
    times = tuple(float(values[table_variable("time", point=k)]) for k in range(1, points + 1))
    for k, (before, t) in enumerate(zip((-math.inf, *times), times), start=1):
        if not (math.isfinite(t) and t >= before):
            raise ValueError(f"{table_variable('time', point=k)} = {t}: expected a finite time, not before the one ahead of it")

    def interpolation(name: str) -> str:
        code = values[name]
        if code not in (0, 1):
            raise ValueError(f"{name} = {code:g}: expected 0 (held) or 1 (linear)")
        return INTERPOLATIONS[int(code)]

    def schedule(signal: str, wheel: int | None, interpolation_name: str) -> Schedule:
        series = tuple(float(values[table_variable(signal, wheel, k)]) for k in range(1, points + 1))
        try:
            return Schedule(times, series, interpolation(interpolation_name))
        except ValueError as exc:
            raise ValueError(f"{table_variable(signal, wheel)}[1..{points}]: {exc}") from None

    wheels = range(1, MAX_WHEELS + 1)
    torque = tuple(schedule("torque", i, table_variable("torque_interpolation", i)) for i in wheels)
    steer = tuple(schedule("steer", i, table_variable("steer_interpolation", i)) for i in wheels)
    hold_on = values[table_variable("speed_hold")]
    if hold_on not in (0, 1):
        raise ValueError(f"{table_variable('speed_hold')} = {hold_on:g}: expected 0 (off) or 1 (on)")
    if not hold_on:
        return DriverProgram(torque, steer)
    shares = tuple(Schedule.constant(float(values[table_variable("hold_share", i)])) for i in wheels)
    return DriverProgram(torque, steer, schedule("speed", None, table_variable("speed_interpolation")), shares,
                         speed_along_wheels=bool(values[table_variable("speed_along_wheels")]))


def tabulate(program: DriverProgram) -> dict[str, float] | None:
    """The ``table.*`` parameter values that play ``program`` (as :func:`program_from_table` reads
    them), every schedule sampled at the union of their breakpoints; None when the table cannot hold
    it: a yaw-rate hold or a path, more than :data:`~.ports.MAX_WHEELS` wheels or
    :data:`~.ports.TABLE_POINTS` distinct breakpoints, a hold share that changes over time, or a
    linear schedule that jumps (a repeated time)."""
    if program.yaw_hold or program.path is not None or len(program.torque) > MAX_WHEELS:
        return None
    channels = [*program.torque, *program.steer, *((program.speed,) if program.speed is not None else ())]
    if any(s.interpolation == "linear" and len(set(s.times)) < len(s.times) for s in channels):
        return None
    if any(len(set(s.values)) > 1 for s in program.hold):
        return None
    times = sorted({t for s in channels for t in s.times})
    if len(times) > TABLE_POINTS:
        return None
    out: dict[str, float] = {table_variable("points"): float(len(times))}
    out.update({table_variable("time", point=k): t for k, t in enumerate(times, start=1)})

    def sampled(schedule: Schedule, signal: str, wheel: int | None, interpolation_name: str) -> None:
        out.update({table_variable(signal, wheel, k): schedule(t) for k, t in enumerate(times, start=1)})
        out[interpolation_name] = float(INTERPOLATIONS.index(schedule.interpolation))

    for i, (torque, steer) in enumerate(zip(program.torque, program.steer), start=1):
        sampled(torque, "torque", i, table_variable("torque_interpolation", i))
        sampled(steer, "steer", i, table_variable("steer_interpolation", i))
    if program.speed is not None:
        out[table_variable("speed_hold")] = 1.0
        sampled(program.speed, "speed", None, table_variable("speed_interpolation"))
        out[table_variable("speed_along_wheels")] = float(program.speed_along_wheels)
        out.update({table_variable("hold_share", i): share.values[0] for i, share in enumerate(program.hold, start=1)})
    return out
