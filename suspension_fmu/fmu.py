"""FMI 2.0 co-simulation adapter of the suspension controller (pythonfmu).

The semi-active laws are stateless: each wheel's damping command is :func:`~.laws.damping_command`
at the speeds set for the communication point, held until the next one. The active laws
(:mod:`.active`) command each actuator from the body's motion and attitude set for the point; the
levelling's integral of the attitude error is the unit's state, advanced over each step at the
error of its start.
"""

from __future__ import annotations

from typing import Any

from fmu_common.held import HeldValues
from fmu_common.ports import Port
from fmu_common.slave import PortSlave

from .active import ActiveLaw, BodyModes, BodyMotion, actuator_commands, integral_rate
from .laws import LAWS, DampingLaw, damping_command
from .ports import ACTIVE_PARAMETERS, BODY_INPUTS, LAW_NAMES, LAW_PARAMETERS, MAX_WHEELS, PORTS


class SuspensionController(HeldValues, PortSlave):
    """Semi-active damping and active actuator commands for up to MAX_WHEELS suspensions."""

    description = (f"Suspension controller for up to {MAX_WHEELS} wheels: passive, skyhook, groundhook, hybrid dampers (model §9);"
                   " active skyhook and attitude levelling actuators (model §14)")
    ports = PORTS

    def __init__(self, **kwargs: Any) -> None:
        self._law: DampingLaw | None = None
        self._active: tuple[ActiveLaw, BodyModes] | None = None
        self._integral = (0.0, 0.0)
        self._commands: list[float] | None = None
        super().__init__(**kwargs)

    def _law_index(self) -> int:
        index = int(self._values["law"])
        if not 0 <= index < len(LAW_NAMES):
            raise ValueError(f"law must be 0..{len(LAW_NAMES) - 1} ({', '.join(LAW_NAMES)}), got {index}")
        return index

    @property
    def law(self) -> DampingLaw:
        """The dampers' law (passive under an active law: the actuators do the work)."""
        if self._law is None:
            name = LAW_NAMES[self._law_index()]
            self._law = DampingLaw(name if name in LAWS else "passive", *(float(self._values[n]) for n in LAW_PARAMETERS))
        return self._law

    @property
    def active(self) -> tuple[ActiveLaw, BodyModes] | None:
        name = LAW_NAMES[self._law_index()]
        if name in LAWS:
            return None
        if self._active is None:
            v = self._values
            wheels = range(1, int(v["n_wheels"]) + 1)
            body = BodyModes(tuple(float(v[f"wheel{i}.x"]) for i in wheels), tuple(float(v[f"wheel{i}.y"]) for i in wheels),
                             tuple(float(v[f"wheel{i}.stiffness"]) for i in wheels), tuple(float(v[f"wheel{i}.passive_damping"]) for i in wheels),
                             float(v["sprung_mass"]), float(v["I_xx"]), float(v["I_yy"]))
            self._active = (ActiveLaw(name, *(float(v[n]) for n in ACTIVE_PARAMETERS)), body)
        return self._active

    def _motion(self) -> BodyMotion:
        v = self._values
        wheels = range(1, int(v["n_wheels"]) + 1)
        return BodyMotion(*(float(v[name]) for name in BODY_INPUTS), *(tuple(float(v[f"wheel{i}.{s}"]) for i in wheels)
                                                                       for s in ("hub_vz", "vz_unsprung", "compression")))

    def _actuator_commands(self) -> list[float]:
        if self._commands is None:
            active = self.active
            if active is None:
                self._commands = [0.0] * MAX_WHEELS
            else:
                self._commands = actuator_commands(active[0], active[1], self._motion(), self._integral)
        return self._commands

    def getter(self, port: Port):
        if port.causality != "output":
            return self.held_getter(port)
        wheel, _, name = port.name.partition(".")
        if name == "actuator_command":
            index = int(wheel[5:]) - 1
            return lambda: self._actuator_commands()[index] if index < int(self._values["n_wheels"]) else 0.0
        return lambda: damping_command(self.law, self._values[f"{wheel}.passive_damping"], self._values[f"{wheel}.hub_vz"],
                                       self._values[f"{wheel}.vz_unsprung"])

    def changed(self, port: Port) -> None:
        self._commands = None
        if port.causality == "parameter":
            self._law = None
            self._active = None

    def initialized(self) -> None:
        self.law  # a bad law or bounds fail the initialization, not the first step  # noqa: B018
        self.active  # noqa: B018

    def step(self, current_time: float, step_size: float) -> bool:
        active = self.active
        if active is not None and active[0].levelling:
            rate = integral_rate(active[0], self._motion(), self._actuator_commands())
            self._integral = (self._integral[0] + step_size * rate[0], self._integral[1] + step_size * rate[1])
            self._commands = None
        return True

    def internal_state(self) -> dict[str, Any]:
        return {"integral": list(self._integral)}

    def restore_internal_state(self, values: dict[str, Any]) -> None:
        self._integral = tuple(values.get("integral", (0.0, 0.0)))
        self._commands = None
