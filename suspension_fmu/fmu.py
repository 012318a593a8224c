"""FMI 2.0 co-simulation adapter of the suspension controller (pythonfmu).

Stateless: the command of each wheel is :func:`~.laws.damping_command` at the
speeds set for the communication point, held until the next one.
"""

from __future__ import annotations

from typing import Any

from fmu_common.held import HeldValues
from fmu_common.ports import Port
from fmu_common.slave import PortSlave

from .laws import LAWS, DampingLaw, damping_command
from .ports import LAW_PARAMETERS, MAX_WHEELS, PORTS


class SuspensionController(HeldValues, PortSlave):
    """Semi-active damping commands for up to MAX_WHEELS suspensions."""

    description = f"Semi-active suspension controller for up to {MAX_WHEELS} wheels: passive, skyhook, groundhook, hybrid (model §9)"
    ports = PORTS

    def __init__(self, **kwargs: Any) -> None:
        self._law: DampingLaw | None = None
        super().__init__(**kwargs)

    @property
    def law(self) -> DampingLaw:
        if self._law is None:
            index = int(self._values["law"])
            if not 0 <= index < len(LAWS):
                raise ValueError(f"law must be 0..{len(LAWS) - 1} ({', '.join(LAWS)}), got {index}")
            self._law = DampingLaw(LAWS[index], *(float(self._values[n]) for n in LAW_PARAMETERS))
        return self._law

    def getter(self, port: Port):
        if port.causality != "output":
            return self.held_getter(port)
        wheel = port.name.split(".")[0]
        return lambda: damping_command(self.law, self._values[f"{wheel}.passive_damping"], self._values[f"{wheel}.hub_vz"],
                                       self._values[f"{wheel}.vz_unsprung"])

    def changed(self, port: Port) -> None:
        if port.causality == "parameter":
            self._law = None

    def initialized(self) -> None:
        self.law  # a bad law or bounds fail the initialization, not the first step  # noqa: B018

    def step(self, current_time: float, step_size: float) -> bool:
        return True

    def internal_state(self) -> dict[str, Any]:
        return {}

    def restore_internal_state(self, values: dict[str, Any]) -> None:
        pass
