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
        self._names = [v.name for v in self.vars.values()]
        self._types = [{Integer: "Integer", String: "String"}.get(type(v), "Real") for v in self.vars.values()]
        self._by_type = {kind: frozenset(vr for vr, t in enumerate(self._types) if t == kind) for kind in ("Real", "Integer", "Boolean", "String")}

    @staticmethod
    def _read_only(name: str) -> Callable[[float], None]:
        def refuse(_value: float) -> None:
            raise TypeError(f"{name} is an output and cannot be set")

        return refuse

    # pythonfmu's own getters and setters look every variable up and check its
    # type on each call; the port table fixes both, so the checks are one set
    # test per call and the values are indexed straight in.
    #
    # No exception may leave these methods: pythonfmu 0.7.0 turns any Python
    # exception into fmi2Fatal, and its C++ error path corrupts reference counts
    # (the process crashes later, in the garbage collector). It has no way for
    # Python to return fmi2Error either. So a failure, a wrong type or an unknown
    # value reference is logged with status Error, naming the variable; getters
    # return NaN, 0, False or "", setters change nothing, and the unit
    # refuses its next step (do_step returns False: fmi2Discard), which the
    # master reports.
    def _typed(self, call: str, kind: str, vrs: list[int]) -> bool:
        """Whether every value reference in ``vrs`` is a variable of type ``kind``; logs the others."""
        if self._by_type[kind].issuperset(vrs):
            return True
        for vr in vrs:
            if vr not in self._by_type[kind]:
                what = (f"{self._names[vr]!r} is of type {self._types[vr]}" if 0 <= vr < len(self._names)
                        else f"value reference {vr} is no variable of this FMU")
                self._refuse(f"fmi2{call}: {what}, not {kind}")
        return False

    def _refuse(self, message: str) -> None:
        self._failed = True
        self.log(f"{self.instance_name}: {message}", Fmi2Status.error)

    def _get(self, call: str, kind: str, vrs: list[int], missing: Any) -> list[Any]:
        if not self._typed(call, kind, vrs):
            return [missing] * len(vrs)
        getters = self._getters
        try:
            return [getters[vr]() for vr in vrs]
        except Exception as exc:
            self._fail(call, exc)
            return [missing] * len(vrs)

    def _set(self, call: str, kind: str, vrs: list[int], values: list[Any]) -> None:
        if not self._typed(call, kind, vrs):
            return  # a call naming a wrong variable changes nothing
        setters = self._setters
        try:
            for vr, value in zip(vrs, values):
                setters[vr](value)
        except Exception as exc:
            self._fail(call, exc)

    def get_real(self, vrs: list[int]) -> list[float]:
        return self._get("GetReal", "Real", vrs, math.nan)

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        self._set("SetReal", "Real", vrs, values)

    def get_integer(self, vrs: list[int]) -> list[int]:
        return self._get("GetInteger", "Integer", vrs, 0)

    def set_integer(self, vrs: list[int], values: list[int]) -> None:
        self._set("SetInteger", "Integer", vrs, values)

    def get_boolean(self, vrs: list[int]) -> list[bool]:
        return self._get("GetBoolean", "Boolean", vrs, False)

    def set_boolean(self, vrs: list[int], values: list[bool]) -> None:
        self._set("SetBoolean", "Boolean", vrs, values)

    def get_string(self, vrs: list[int]) -> list[str]:
        return self._get("GetString", "String", vrs, "")

    def set_string(self, vrs: list[int], values: list[str]) -> None:
        self._set("SetString", "String", vrs, values)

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
