"""A pythonfmu slave driven by a port table.

Each unit declares its FMI variables once, as :class:`~fmu_common.ports.Port`
rows (name, causality, SI unit, description, start value and, for outputs, the
inputs they depend on directly). The slave registers them with explicit
getters and setters, and ``build-fmus`` writes units, descriptions and the
output dependencies into the model description from the same table.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Integer, Real, String

from .ports import Port, variability


class PortSlave(Fmi2Slave):
    """Base of the rover's units: registers ``self.ports`` and captures exact FMU states.

    Subclasses provide ``ports``, ``getter(port)``, ``setter(port)`` (None for
    outputs) and the internal state as JSON-able values through
    ``internal_state()`` / ``restore_internal_state(values)``.
    """

    ports: list[Port] = []
    author = "rover-cosim"
    # the thesis' maneuvers: 30 s at the default 5 ms step
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=30.0, step_size=0.005)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._failed = False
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
        self._getters = [v.getter for v in self.vars.values()]
        self._setters = [v.setter or self._read_only(v.name) for v in self.vars.values()]

    @staticmethod
    def _read_only(name: str) -> Callable[[float], None]:
        def refuse(_value: float) -> None:
            raise TypeError(f"{name} is an output and cannot be set")

        return refuse

    # pythonfmu's own get_real/set_real look every variable up and check its
    # type on each call; the port table fixes both, so index straight in.
    #
    # No exception may leave these methods: pythonfmu 0.7.0's C++ error path
    # corrupts reference counts (the process crashes later, in the garbage
    # collector). A failure is logged with status Error instead; getters then
    # return NaN and do_step returns False, which the master reports.
    def get_string(self, vrs: list[int]) -> list[str]:
        getters = self._getters
        return [getters[vr]() for vr in vrs]

    def set_string(self, vrs: list[int], values: list[str]) -> None:
        setters = self._setters
        for vr, value in zip(vrs, values):
            setters[vr](value)

    def get_real(self, vrs: list[int]) -> list[float]:
        getters = self._getters
        try:
            return [getters[vr]() for vr in vrs]
        except Exception as exc:
            self._fail("get_real", exc)
            return [math.nan] * len(vrs)

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        setters = self._setters
        try:
            for vr, value in zip(vrs, values):
                setters[vr](value)
        except Exception as exc:
            self._fail("set_real", exc)

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._failed:
            return False
        try:
            return self.step(current_time, step_size)
        except Exception as exc:
            self._fail("do_step", exc)
            return False

    def exit_initialization_mode(self) -> None:
        try:
            self.initialized()
        except Exception as exc:
            self._fail("exit_initialization_mode", exc)

    def _fail(self, where: str, exc: Exception) -> None:
        self._failed = True
        self.log(f"{self.instance_name}: {where} failed: {type(exc).__name__}: {exc}", Fmi2Status.error)

    def step(self, current_time: float, step_size: float) -> bool:
        raise NotImplementedError

    def initialized(self) -> None:
        """Called when initialization ends."""

    def getter(self, port: Port) -> Callable[[], float]:
        raise NotImplementedError

    def setter(self, port: Port) -> Callable[[float], None] | None:
        raise NotImplementedError

    def internal_state(self) -> dict[str, Any]:
        raise NotImplementedError

    def restore_internal_state(self, values: dict[str, Any]) -> None:
        raise NotImplementedError

    # pythonfmu captures registered variables only; the integrator's states,
    # the time and the caches must be part of the FMU state for an exact restore.
    def _get_fmu_state(self) -> dict[str, Any]:
        state = {p.name: self.vars_by_name[p.name].getter() for p in self.ports if p.causality != "output"}
        return {"variables": state, "internal": self.internal_state()}

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        for name, value in state["variables"].items():
            self.vars_by_name[name].setter(value)
        self.restore_internal_state(state["internal"])

    @property
    def vars_by_name(self) -> dict[str, Any]:
        cache = self.__dict__.get("_vars_by_name")
        if cache is None:
            cache = self.__dict__["_vars_by_name"] = {v.name: v for v in self.vars.values()}
        return cache
