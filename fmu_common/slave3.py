"""A pythonfmu3 (FMI 3.0) slave driven by a port table: the FMI 3.0 twin of :mod:`.slave`.

``build-fmus --fmi-version 3`` bundles the units with this module in place of
:mod:`.slave`, so every unit runs the same code under either standard. Reals are
Float64, Integers Int32; value reference 0 is the independent variable ``time``
that FMI 3.0 requires, the ports follow in table order.
"""

from __future__ import annotations

import math
from typing import Any

from pythonfmu3 import DefaultExperiment, Fmi3Causality, Fmi3Slave, Fmi3Variability
from pythonfmu3.enums import Fmi3Status
from pythonfmu3.variables import Float64, Int32, String

from .access import PortAccess
from .ports import variability

_TYPES = {"Real": (Float64, "Float64"), "Integer": (Int32, "Int32"), "String": (String, "String")}


class PortSlave(PortAccess, Fmi3Slave):
    """Base of the rover's units over pythonfmu3 (see :class:`fmu_common.slave.PortSlave`)."""

    ERROR = Fmi3Status.error
    author = "rover-cosim"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=30.0, step_size=0.005)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.time = 0.0
        self.register_variable(Float64("time", causality=Fmi3Causality.independent, variability=Fmi3Variability.continuous,
                                       getter=lambda: self.time), nested=False)
        types = ["Float64"]
        for port in self.ports:
            kind, name = _TYPES[port.type]
            self.register_variable(
                kind(
                    port.name,
                    causality=getattr(Fmi3Causality, port.causality),
                    variability=getattr(Fmi3Variability, variability(port)),
                    description=port.description,
                    getter=self.getter(port),
                    setter=self.setter(port),
                ),
                nested=False,
            )
            types.append(name)
        self._index(types)

    def do_step(self, current_time: float, step_size: float) -> bool:
        done = super().do_step(current_time, step_size)
        if done:
            self.time = current_time + step_size
        return done

    def _get_fmu_state(self) -> dict[str, Any]:
        return {**super()._get_fmu_state(), "time": self.time}

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        super()._set_fmu_state(state)
        self.time = state["time"]

    def get_float64(self, vrs: list[int]) -> list[float]:
        return self._get("fmi3GetFloat64", "Float64", vrs, math.nan)

    def set_float64(self, vrs: list[int], values: list[float]) -> None:
        self._set("fmi3SetFloat64", "Float64", vrs, values)

    def get_int32(self, vrs: list[int]) -> list[int]:
        return self._get("fmi3GetInt32", "Int32", vrs, 0)

    def set_int32(self, vrs: list[int], values: list[int]) -> None:
        self._set("fmi3SetInt32", "Int32", vrs, values)

    def get_boolean(self, vrs: list[int]) -> list[bool]:
        return self._get("fmi3GetBoolean", "Boolean", vrs, False)

    def set_boolean(self, vrs: list[int], values: list[bool]) -> None:
        self._set("fmi3SetBoolean", "Boolean", vrs, values)

    def get_string(self, vrs: list[int]) -> list[str]:
        return self._get("fmi3GetString", "String", vrs, "")

    def set_string(self, vrs: list[int], values: list[str]) -> None:
        self._set("fmi3SetString", "String", vrs, values)
