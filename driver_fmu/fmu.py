"""FMI 2.0 co-simulation adapter of the driver schedule (pythonfmu).

Its outputs at time t are the schedules evaluated at t, so a tool that knows
nothing of scenario files replays a maneuver's torque and steering inputs.
"""

from __future__ import annotations

from typing import Any

from fmu_common.ports import Port
from fmu_common.slave import PortSlave

from .ports import MAX_WHEELS, OUTPUT_NAMES, PORTS
from .schedule import Schedule, decode_schedules


class DriverSchedule(PortSlave):
    """Torque and steering of every wheel over time, from a JSON schedule parameter."""

    description = f"Driver inputs of a lunar rover with up to {MAX_WHEELS} wheels: per-wheel torque and steering schedules"
    ports = PORTS

    def __init__(self, **kwargs: Any) -> None:
        self._text = ""
        self._schedules: list[Schedule] | None = None
        self._time = 0.0
        super().__init__(**kwargs)

    def getter(self, port: Port):
        if port.name == "schedule":
            return lambda: self._text
        index = OUTPUT_NAMES.index(port.name)
        return lambda: self._value(index)

    def setter(self, port: Port):
        if port.name != "schedule":
            return None

        def set_schedule(text: str) -> None:
            self._text = text
            self._schedules = None

        return set_schedule

    def _value(self, index: int) -> float:
        if self._schedules is None:
            torque, steer = decode_schedules(self._text)
            self._schedules = [s for pair in zip(torque, steer) for s in pair]
        return self._schedules[index].at_communication_point(self._time) if index < len(self._schedules) else 0.0

    def setup_experiment(self, start_time: float, stop_time: float | None, tolerance: float | None) -> None:
        self._time = start_time

    def step(self, current_time: float, step_size: float) -> bool:
        self._time = current_time + step_size
        return True

    def internal_state(self) -> dict[str, Any]:
        return {"time": self._time}

    def restore_internal_state(self, values: dict[str, Any]) -> None:
        self._time = values["time"]
