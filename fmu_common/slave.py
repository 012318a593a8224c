"""A pythonfmu slave driven by a port table.

Each unit declares its FMI variables once, as :class:`~fmu_common.ports.Port`
rows (name, causality, SI unit, description, start value and, for outputs, the
inputs they depend on directly). The slave registers them with explicit
getters and setters, and ``build-fmus`` writes units, descriptions and the
output dependencies into the model description from the same table.
"""

from __future__ import annotations

import math
from typing import Any

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Integer, Real, String

from .access import PortAccess
from .ports import variability


class PortSlave(PortAccess, Fmi2Slave):
    """Base of the rover's units: registers ``self.ports`` and captures exact FMU states.

    Subclasses provide ``ports``, ``getter(port)``, ``setter(port)`` (None for
    outputs) and the internal state as JSON-able values through
    ``internal_state()`` / ``restore_internal_state(values)``.
    """

    ERROR = Fmi2Status.error
    author = "rover-cosim"
    # the thesis' maneuvers: 30 s at the default 5 ms step
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=30.0, step_size=0.005)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        for port in self.ports:
            kind = {"Integer": Integer, "String": String}.get(port.type, Real)
            self.register_variable(
                kind(
                    port.name,
                    causality=getattr(Fmi2Causality, port.causality),
                    variability=getattr(Fmi2Variability, variability(port)),
                    description=port.description,
                    getter=self.getter(port),
                    setter=self.setter(port),
                ),
                nested=False,
            )
        self._index([{Integer: "Integer", String: "String"}.get(type(v), "Real") for v in self.vars.values()])


    def get_real(self, vrs: list[int]) -> list[float]:
        return self._get("fmi2GetReal", "Real", vrs, math.nan)

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        self._set("fmi2SetReal", "Real", vrs, values)

    def get_integer(self, vrs: list[int]) -> list[int]:
        return self._get("fmi2GetInteger", "Integer", vrs, 0)

    def set_integer(self, vrs: list[int], values: list[int]) -> None:
        self._set("fmi2SetInteger", "Integer", vrs, values)

    def get_boolean(self, vrs: list[int]) -> list[bool]:
        return self._get("fmi2GetBoolean", "Boolean", vrs, False)

    def set_boolean(self, vrs: list[int], values: list[bool]) -> None:
        self._set("fmi2SetBoolean", "Boolean", vrs, values)

    def get_string(self, vrs: list[int]) -> list[str]:
        return self._get("fmi2GetString", "String", vrs, "")

    def set_string(self, vrs: list[int], values: list[str]) -> None:
        self._set("fmi2SetString", "String", vrs, values)
