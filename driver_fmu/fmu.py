"""FMI 2.0 co-simulation adapter of the driver (pythonfmu).

Its outputs at time t are the schedules evaluated at t, so a tool that knows
nothing of scenario files replays a maneuver's torque and steering inputs.
With a target speed in the schedule, ``wheel<i>.drive_torque`` adds each
wheel's share of the speed hold's torque (SPEC §8), the continuous PI
controller at the ``vx`` set at t. Its integral advances in ``do_step`` by
the midpoint rule, with ``vx`` extrapolated to the middle of the step from
its values at t and at the communication point before.
"""

from __future__ import annotations

from typing import Any

from fmu_common.ports import Port
from fmu_common.slave import PortSlave

from .ports import MAX_WHEELS, PORTS, SPEED_HOLD_PARAMETERS
from .schedule import DriverProgram, decode_schedules
from .speed_hold import SpeedHoldGains, advance_integral, drive_torque, hold_torque


class DriverSchedule(PortSlave):
    """Torque and steering of every wheel over time, from a JSON schedule parameter, with an optional speed hold."""

    description = f"Driver of a lunar rover with up to {MAX_WHEELS} wheels: per-wheel torque and steering schedules, speed hold (SPEC §8)"
    ports = PORTS

    def __init__(self, **kwargs: Any) -> None:
        self._values: dict[str, Any] = {p.name: p.start for p in PORTS if p.causality != "output"}
        self._program: DriverProgram | None = None
        self._time = 0.0
        self._integral: float | None = None  # speed hold; None until the first step
        self._previous: float | None = None  # vx at the communication point before
        self._gains_cache: SpeedHoldGains | None = None
        self._hold_cache: tuple[tuple[float, float, float], float] | None = None  # ((t, vx, integral), hold torque)
        super().__init__(**kwargs)

    def getter(self, port: Port):
        name = port.name
        if port.causality != "output":
            return lambda: self._values[name]
        wheel, signal = name.split(".")
        index = int(wheel[5:]) - 1
        if signal == "steer":
            return lambda: self._steer(index)
        return lambda: self._torque(index, with_hold=signal == "drive_torque")

    def setter(self, port: Port):
        if port.causality == "output":
            return None
        name = port.name

        def set_value(value: Any) -> None:
            self._values[name] = value
            if name == "schedule":
                self._program = None
            if name in SPEED_HOLD_PARAMETERS:
                self._gains_cache = None

        return set_value

    @property
    def program(self) -> DriverProgram:
        if self._program is None:
            self._program = decode_schedules(self._values["schedule"])
        return self._program

    def _gains(self) -> SpeedHoldGains:
        if self._gains_cache is None:
            kp, ki, limit, _ = (self._values[n] for n in SPEED_HOLD_PARAMETERS)
            self._gains_cache = SpeedHoldGains(kp, ki, limit)
        return self._gains_cache

    def _hold(self) -> float:
        """The speed hold's torque at the communication point, computed once for all wheels."""
        key = (self._time, self._values["vx"], self._held())
        if self._hold_cache is None or self._hold_cache[0] != key:
            target = self.program.speed.at_communication_point(self._time)
            self._hold_cache = (key, hold_torque(self._gains(), key[2], target, key[1]))
        return self._hold_cache[1]

    def _held(self) -> float:
        return self._values["hold_torque0"] if self._integral is None else self._integral

    def _mid_step(self) -> float:
        """vx extrapolated to the middle of the coming step."""
        vx = self._values["vx"]
        return vx if self._previous is None else 1.5 * vx - 0.5 * self._previous

    def _steer(self, wheel: int) -> float:
        program = self.program
        return program.steer[wheel].at_communication_point(self._time) if wheel < len(program.steer) else 0.0

    def _torque(self, wheel: int, *, with_hold: bool) -> float:
        program = self.program
        if wheel >= len(program.torque):
            return 0.0
        t = self._time
        torque = program.torque[wheel].at_communication_point(t)
        if not with_hold or program.speed is None:
            return torque
        share = program.hold[wheel].at_communication_point(t)
        if share == 0.0:
            return torque
        return drive_torque(torque, share, self._hold(), self._gains().torque_limit)

    def setup_experiment(self, start_time: float, stop_time: float | None, tolerance: float | None) -> None:
        self._time = start_time

    def step(self, current_time: float, step_size: float) -> bool:
        program = self.program
        if program.speed is not None:
            target = program.speed.at_communication_point(current_time)
            self._integral = advance_integral(self._gains(), self._held(), target, self._mid_step(), step_size)
            self._previous = self._values["vx"]
        self._time = current_time + step_size
        return True

    def internal_state(self) -> dict[str, Any]:
        return {"time": self._time, "integral": self._integral, "previous": self._previous}

    def restore_internal_state(self, values: dict[str, Any]) -> None:
        self._time = values["time"]
        self._integral = values["integral"]
        self._previous = values["previous"]
