"""The battery's FMI 2.0 co-simulation adapter (pythonfmu): ``Battery.fmu`` (model §13).

When the state of charge reaches 0 the battery asks to end the simulation (its step returns
False: fmi2Discard with fmi2Terminated); the run ends there, complete, as "battery empty".
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

from fmu_common.ports import Port

from .adapter import AlgebraicUnit
from .battery import Battery as BatteryParams
from .battery import bus_step, torque_scale
from .motor import PowerDemand
from .ports import BATTERY_ENERGIES, BATTERY_PARAMETERS, BATTERY_PORTS, DEMANDS, MAX_MOTORS

PORTS = BATTERY_PORTS
_TERMINAL = frozenset(("bus_power", "brake_power", "current", "voltage"))


class Battery(AlgebraicUnit):
    """The battery, its bus and the hotel load (model §13)."""

    description = f"Battery and bus for up to {MAX_MOTORS} motors: state of charge, limits, common torque scale (model §13)"
    ports = BATTERY_PORTS
    energies = tuple(BATTERY_ENERGIES)
    vector_outputs = tuple(p.name for p in PORTS if p.causality == "output")

    def __init__(self, **kwargs: Any) -> None:
        self._battery: BatteryParams | None = None
        self._soc: float | None = None  # None until initialized: the initial_soc parameter
        super().__init__(**kwargs)

    @property
    def battery(self) -> BatteryParams:
        if self._battery is None:
            values = {n: float(self._values[n]) for n in BATTERY_PARAMETERS if n != "capacity"}
            self._battery = BatteryParams(capacity_ah=float(self._values["capacity"]) / 3600.0, **values)
        return self._battery

    @property
    def soc(self) -> float:
        return self.battery.initial_soc if self._soc is None else self._soc

    def changed(self, port: Port) -> None:
        if port.causality == "parameter":
            self._battery = None

    def motor_power(self) -> float:
        return sum(float(self._values[f"motor{i}.power"]) for i in range(1, MAX_MOTORS + 1))

    def outputs(self, asked: Collection[str]) -> dict[str, float]:
        """The state of charge and the energy left, and the torque scale and the terminal's values where asked."""
        battery, soc = self.battery, self.soc
        values = {"soc": soc, "energy_left": battery.energy_left(soc)}
        if "torque_scale" in asked:
            v = self._values
            demands = [PowerDemand(*(float(v[f"motor{i}.demand.{d}"]) for d in DEMANDS)) for i in range(1, MAX_MOTORS + 1)]
            values["torque_scale"] = torque_scale(demands, battery.hotel_load, battery.deliverable_power(soc))
        if not _TERMINAL.isdisjoint(asked):  # only then: before the motors' powers are set they need not have a current
            power, brake = battery.terminal_power(self.motor_power())
            current = battery.current(power, soc)
            values.update(bus_power=power, brake_power=brake, current=current,
                          voltage=battery.open_circuit_voltage(soc) - battery.internal_resistance * current)
        return values

    def initialized(self) -> None:
        problems = self.battery.problems()
        if problems:
            raise ValueError("; ".join(problems))
        self._soc = self.battery.initial_soc

    def step(self, current_time: float, step_size: float) -> bool:
        s = bus_step(self.battery, self.motor_power(), self.soc, step_size)
        e = self._energy
        e["battery_energy"] += s.cell_power * step_size
        e["bus_energy"] += s.terminal_power * step_size
        e["hotel_energy"] += self.battery.hotel_load * step_size
        e["brake_energy"] += s.brake_power * step_size
        e["resistive_loss_energy"] += s.resistive_loss * step_size
        self._soc = max(s.soc, 0.0)
        return s.soc > 0.0  # empty: the run ends here (pythonfmu reports fmi2Discard, fmi2Terminated)

    def internal_state(self) -> dict[str, Any]:
        return {**super().internal_state(), "soc": self._soc}

    def restore_internal_state(self, values: dict[str, Any]) -> None:
        super().restore_internal_state(values)
        self._soc = values["soc"]
