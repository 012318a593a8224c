"""FMI 2.0 co-simulation adapter of the driver (pythonfmu).

Its outputs at time t are the schedules evaluated at t, so a tool that knows
nothing of scenario files replays a maneuver's torque and steering inputs.
The closed loops act on the inputs set at t:

- with a target speed, ``wheel<i>.drive_torque`` adds each wheel's share of
  the speed hold's torque (model §8), the PI controller at ``vx`` (crab
  steering: at the speed along the wheels, from ``vx`` and ``vy``);
- with a target yaw rate (or a skid-steered path), it adds each wheel's side
  of the yaw-rate hold's torque, the PI controller at ``yaw_rate``; a
  scheduled rate's target is raised by the heading error to the rate's
  integral from the start heading (``yaw``);
- with a path, ``wheel<i>.drive_steer`` is pure pursuit's steering at the
  pose ``X``, ``Y``, ``yaw`` (:mod:`.path`);
- with ``traction_control`` = 1, ``wheel<i>.drive_torque`` is cut by the
  fraction :mod:`.traction` finds from the slip ``wheel<i>.slip`` and the
  spin ``wheel<i>.omega``.

The hold integrals advance in ``do_step`` by the midpoint rule, the rate
extrapolated to the middle of the step from its values at t and at the
communication point before; the place on the path is searched from where it
was found at the communication point before. ``next_event_time`` is the
schedules' next breakpoint after the current communication point, for a
master with variable steps to end a step there.
"""

from __future__ import annotations

import bisect
import math
from typing import Any

from fmu_common.held import HeldValues
from fmu_common.ports import Port
from fmu_common.slave import PortSlave

from .holds import PIGains, advance_integral, drive_torque, hold_torque, speed_along, yaw_rate_command
from .path import Pursuit, pursue
from .ports import (
    MAX_WHEELS,
    NEXT_EVENT,
    NO_EVENT,
    PATH_PARAMETERS,
    PORTS,
    SPEED_HOLD_PARAMETERS,
    TRACTION_PARAMETERS,
    YAW_HOLD_PARAMETERS,
    table_variable,
)
from .schedule import DriverProgram, decode_schedules, program_from_table
from .steering import wheel_angles
from .traction import TractionControl

_NO_PATH = Pursuit(0.0, 0.0, 0.0, 0.0, 0.0)
# each wheel's (slip, spin) input names, built once: the traction control reads them at every get and step
_TRACTION_INPUTS = tuple((f"wheel{i}.slip", f"wheel{i}.omega") for i in range(1, MAX_WHEELS + 1))


class _Hold:
    """A PI hold's integral over the run, and its torque cached per communication point."""

    def __init__(self) -> None:
        self.integral: float | None = None  # None until the first step
        self.previous: float | None = None  # the rate at the communication point before
        self.previous_step = 0.0  # the step that ended there [s]
        self._cache: tuple[tuple[float, ...], float] | None = None

    def value(self, integral0: float) -> float:
        return integral0 if self.integral is None else self.integral

    def torque(self, gains: PIGains, integral0: float, time: float, target: float, rate: float) -> float:
        key = (time, target, rate, self.value(integral0))
        if self._cache is None or self._cache[0] != key:
            self._cache = (key, hold_torque(gains, key[3], target, rate))
        return self._cache[1]

    def advance(self, gains: PIGains, integral0: float, target: float, rate: float, h: float) -> None:
        if self.previous is None:
            mid = rate
        elif h == self.previous_step:
            mid = 1.5 * rate - 0.5 * self.previous
        else:  # the slope of the step before, over half this one
            mid = rate + 0.5 * h / self.previous_step * (rate - self.previous)
        self.integral = advance_integral(gains, self.value(integral0), target, mid, h)
        self.previous, self.previous_step = rate, h

    def state(self) -> tuple[float | None, float | None, float]:
        return self.integral, self.previous, self.previous_step

    def restore(self, state: tuple[float | None, float | None, float]) -> None:
        self.integral, self.previous, self.previous_step = state


class DriverSchedule(HeldValues, PortSlave):
    """Torque and steering of every wheel over time, from a JSON schedule parameter or its table of
    Real parameters, with optional speed and yaw-rate holds and a path follower."""

    description = (f"Driver of a lunar rover with up to {MAX_WHEELS} wheels: per-wheel torque and steering schedules,"
                   " speed hold (model §8), yaw-rate hold, traction control and pure-pursuit path following")
    ports = PORTS

    def __init__(self, **kwargs: Any) -> None:
        self._program: DriverProgram | None = None
        self._time = 0.0
        self._stop_time = NO_EVENT
        self._speed_hold = _Hold()
        self._yaw_hold = _Hold()
        self._progress = 0.0  # [m] along the path, at the communication point before
        self._start: tuple[float, float] | None = None  # (time, heading) of the first step
        self._gains_cache: dict[str, PIGains] = {}
        self._pursuit_cache: tuple[tuple[float, ...], Pursuit, list[float]] | None = None
        self._target_cache: tuple[tuple[Any, ...], float] | None = None  # (time, yaw, start), scheduled yaw-rate target
        self._traction: TractionControl | None = None
        self._cuts = [0.0] * MAX_WHEELS  # the traction control's, a fraction of each wheel's command
        super().__init__(**kwargs)

    def getter(self, port: Port):
        name = port.name
        if port.causality != "output":
            return self.held_getter(port)
        if name == NEXT_EVENT:
            return self._next_event_time
        if not name.startswith("wheel"):
            field = {"cross_track_error": "cross_track", "heading_error": "heading_error", "path_progress": "progress"}.get(name)
            if field is None:
                return self._yaw_rate_target
            return lambda: getattr(self._pursuit()[0], field)
        wheel, signal = name.split(".")
        index = int(wheel[5:]) - 1
        if signal == "steer":
            return lambda: self._steer(index)
        if signal == "drive_steer":
            return lambda: self._drive_steer(index)
        return lambda: self._torque(index, closed_loop=signal == "drive_torque")

    def changed(self, port: Port) -> None:
        name = port.name
        if name == "schedule" or name.startswith("table."):
            self._program = None
        if port.causality == "parameter":
            self._target_cache = None
        if name in (*SPEED_HOLD_PARAMETERS, *YAW_HOLD_PARAMETERS):
            self._gains_cache.clear()
        if name in TRACTION_PARAMETERS:
            self._traction = None

    @property
    def program(self) -> DriverProgram:
        if self._program is None:
            if self._values[table_variable("points")] == 0:
                self._program = decode_schedules(self._values["schedule"])
            elif self._values["schedule"].strip():
                raise ValueError(f"both the String parameter 'schedule' and {table_variable('points')} > 0 are set: set one form")
            else:
                self._program = program_from_table(self._values)
            if self._program.path is not None:
                self._program.path.path.check_lookahead(self._values["lookahead"])
        return self._program

    @property
    def traction(self) -> TractionControl | None:
        """The traction control the parameters set, None when off."""
        v = self._values
        if v["traction_control"] == 0:
            return None
        if self._traction is None:
            self._traction = TractionControl(*(v[n] for n in TRACTION_PARAMETERS[1:]))
        return self._traction

    def initialized(self) -> None:
        _ = self.traction  # a bad traction-control setting fails here, named, not at the first step

    def _gains(self, which: str) -> PIGains:
        if which not in self._gains_cache:
            names = SPEED_HOLD_PARAMETERS[:2] if which == "speed" else YAW_HOLD_PARAMETERS[:2]
            self._gains_cache[which] = PIGains(*(self._values[n] for n in names), self._values["torque_limit"])
        return self._gains_cache[which]

    def _pursuit(self) -> tuple[Pursuit, list[float]]:
        """Pure pursuit at the pose set for the communication point, and the wheel angles it asks for."""
        path = self.program.path
        if path is None:
            return _NO_PATH, []
        v = self._values
        key = (self._time, v["X"], v["Y"], v["yaw"], v["vx"], self._progress)
        if self._pursuit_cache is None or self._pursuit_cache[0] != key:
            lookahead, max_steer = (v[n] for n in PATH_PARAMETERS)
            pursuit = pursue(path.path, path.steering, path.positions, lookahead, max_steer, key[1:4], key[4], self._progress)
            self._pursuit_cache = (key, pursuit, wheel_angles(path.steering, pursuit.command, path.positions))
        return self._pursuit_cache[1], self._pursuit_cache[2]

    def _yaw_rate_target(self) -> float:
        program = self.program
        if program.yaw_rate is None:
            return self._pursuit()[0].yaw_rate
        v = self._values
        key = (self._time, v["yaw"], self._start)  # every driven wheel asks for it at each point
        if self._target_cache is None or self._target_cache[0] != key:
            t0, heading0 = self._start if self._start is not None else (self._time, v["yaw"])
            commanded = heading0 + program.yaw_rate.integral(self._time) - program.yaw_rate.integral(t0)
            target = yaw_rate_command(program.yaw_rate.at_communication_point(self._time), commanded, v["yaw"], v["heading_gain"])
            self._target_cache = (key, target)
        return self._target_cache[1]

    def _next_event_time(self) -> float:
        times = self.program.breakpoints
        i = bisect.bisect_right(times, self._time + 1e-9 * max(1.0, abs(self._time)))
        return times[i] if i < len(times) else self._stop_time

    def _held_speed(self) -> float:
        """The speed the speed hold holds [m/s]."""
        v = self._values
        return speed_along(v["vx"], v["vy"], self._drive_steer(0)) if self.program.speed_along_wheels else v["vx"]

    def _steer(self, wheel: int) -> float:
        program = self.program
        return program.steer[wheel].at_communication_point(self._time) if wheel < len(program.steer) else 0.0

    def _drive_steer(self, wheel: int) -> float:
        if self.program.path is None:
            return self._steer(wheel)
        angles = self._pursuit()[1]
        return angles[wheel] if wheel < len(angles) else 0.0

    def _torque(self, wheel: int, *, closed_loop: bool) -> float:
        torque = self._command(wheel, closed_loop=closed_loop)
        traction = self.traction
        if not closed_loop or traction is None:
            return torque
        slip, omega = _TRACTION_INPUTS[wheel]
        return traction.torque(torque, self._cuts[wheel], self._values[slip], self._values[omega])

    def _command(self, wheel: int, *, closed_loop: bool) -> float:
        """The schedule's torque, with the holds' when ``closed_loop``, before any traction control."""
        program = self.program
        if wheel >= len(program.torque):
            return 0.0
        t = self._time
        torque = program.torque[wheel].at_communication_point(t)
        if not closed_loop:
            return torque
        share = program.hold[wheel].at_communication_point(t) if program.speed is not None else 0.0
        side = program.side[wheel].at_communication_point(t) if program.yaw_hold else 0.0
        if share == 0.0 and side == 0.0:
            return torque
        v = self._values
        speed_hold = 0.0 if share == 0.0 else self._speed_hold.torque(
            self._gains("speed"), v["hold_torque0"], t, program.speed.at_communication_point(t), self._held_speed())
        yaw_hold = 0.0 if side == 0.0 else self._yaw_hold.torque(self._gains("yaw"), 0.0, t, self._yaw_rate_target(), v["yaw_rate"])
        return drive_torque(torque, share, speed_hold, v["torque_limit"], side, yaw_hold)

    def setup_experiment(self, start_time: float, stop_time: float | None = None, tolerance: float | None = None) -> None:
        self._time = start_time
        self._stop_time = NO_EVENT if stop_time is None or not math.isfinite(stop_time) else stop_time

    def step(self, current_time: float, step_size: float) -> bool:
        program = self.program
        v = self._values
        if self._start is None:
            self._start = (current_time, v["yaw"])
        traction = self.traction
        if traction is not None:  # on the command at the communication point, before the holds move on
            for i in range(len(program.torque)):
                command = self._command(i, closed_loop=True)
                slip, omega = _TRACTION_INPUTS[i]
                self._cuts[i] = traction.advance(self._cuts[i], command, v[slip], v[omega], step_size)
        if program.speed is not None:
            target = program.speed.at_communication_point(current_time)
            self._speed_hold.advance(self._gains("speed"), v["hold_torque0"], target, self._held_speed(), step_size)
        if program.yaw_hold:
            self._yaw_hold.advance(self._gains("yaw"), 0.0, self._yaw_rate_target(), v["yaw_rate"], step_size)
        if program.path is not None:
            self._progress = self._pursuit()[0].progress
        self._time = current_time + step_size
        return True

    def internal_state(self) -> dict[str, Any]:
        return {"time": self._time, "speed": self._speed_hold.state(), "yaw": self._yaw_hold.state(), "progress": self._progress,
                "start": self._start, "cuts": list(self._cuts)}

    def restore_internal_state(self, values: dict[str, Any]) -> None:
        self._time = values["time"]
        self._speed_hold.restore(tuple(values["speed"]))
        self._yaw_hold.restore(tuple(values["yaw"]))
        self._progress = values["progress"]
        self._start = None if values["start"] is None else tuple(values["start"])
        self._cuts = list(values["cuts"])
