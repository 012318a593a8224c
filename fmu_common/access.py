"""What the rover's units share over either pythonfmu: typed variable access through the port
table, failures logged instead of raised, and exact FMU states.

:class:`PortAccess` is mixed into the FMI 2.0 slave (:mod:`.slave`, pythonfmu) and the FMI 3.0
one (:mod:`.slave3`, pythonfmu3). It needs ``_getters``, ``_setters``, ``_names``, ``_types``
and ``_by_type`` (per value reference) from :meth:`PortAccess._index`, and ``ERROR``, the
library's error status. Types are named as the FMI version names them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from .ports import Port

TYPES = ("Real", "Integer", "Boolean", "String", "Float64", "Int32")  # FMI 2.0's and FMI 3.0's names


class PortAccess:
    """Shared behaviour of the rover's FMU slaves (see the module's text)."""

    ports: list[Port] = []
    ERROR: Any = None
    vector_outputs: tuple[str, ...] = ()  # names of the values output_values() returns, in its order
    vector_inputs: tuple[str, ...] = ()  # names of the inputs set_inputs() takes by their place in it

    def output_values(self, places: list[int]) -> tuple[Any, ...]:
        """The values of ``vector_outputs``, of which those at ``places`` are asked for (the others may be left 0)."""
        raise NotImplementedError

    def set_inputs(self, places: list[int], values: list[Any]) -> None:
        """Set the ``vector_inputs`` at ``places`` to ``values``, in one call."""
        raise NotImplementedError

    def vector_input_setter(self, name: str) -> Callable[[Any], None]:
        """The setter of one of the ``vector_inputs`` alone (an FMU state's restore sets them one by one)."""
        index = self.vector_inputs.index(name)
        return lambda value: self.set_inputs([index], [value])

    def _index(self, types: list[str]) -> None:
        """Tables per value reference, from the registered variables (``self.vars``) and their ``types``."""
        self._failed = False
        self._getters = [v.getter for v in self.vars.values()]
        self._setters = [v.setter or self._read_only(v.name) for v in self.vars.values()]
        self._names = [v.name for v in self.vars.values()]
        self._types = types
        self._by_type = {kind: frozenset(vr for vr, t in enumerate(types) if t == kind) for kind in TYPES}
        # outputs that one call computes together (``output_values()``, in the order of ``vector_outputs``)
        # are read by their place in it, not each through its getter
        place = {name: i for i, name in enumerate(self.vector_outputs)}
        self._vector_place = [place.get(v.name, -1) for v in self.vars.values()] if place else None
        place = {name: i for i, name in enumerate(self.vector_inputs)}  # likewise inputs set together
        self._vector_input_place = [place.get(v.name, -1) for v in self.vars.values()] if place else None
        held = {p.name for p in self.ports if p.causality != "output"}  # what an FMU state holds besides the internals
        self._state_getters = [(v.name, v.getter) for v in self.vars.values() if v.name in held]
        self._state_setters = {v.name: v.setter for v in self.vars.values() if v.name in held}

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
    # refuses its next step (do_step returns False: Discard), which the
    # master reports. ``call`` is the FMI function's name. In an FMI 2.0 FMU
    # built on Linux a wrong type or value reference never gets here: the C
    # type guard in front of pythonfmu (fmi2_guard.c) answers it with fmi2Error.
    def _typed(self, call: str, kind: str, vrs: list[int]) -> bool:
        """Whether every value reference in ``vrs`` is a variable of type ``kind``; logs the others."""
        if self._by_type[kind].issuperset(vrs):
            return True
        for vr in vrs:
            if vr not in self._by_type[kind]:
                what = (f"{self._names[vr]!r} is of type {self._types[vr]}" if 0 <= vr < len(self._names)
                        else f"value reference {vr} is no variable of this FMU")
                self._refuse(f"{call}: {what}, not {kind}")
        return False

    def _refuse(self, message: str) -> None:
        self._failed = True
        self.log(f"{self.instance_name}: {message}", self.ERROR)

    def _get(self, call: str, kind: str, vrs: list[int], missing: Any) -> list[Any]:
        if not self._typed(call, kind, vrs):
            return [missing] * len(vrs)
        getters = self._getters
        try:
            if self._vector_place is not None:
                places = [self._vector_place[vr] for vr in vrs]
                if min(places, default=-1) >= 0:
                    values = self.output_values(places)
                    return [values[i] for i in places]
            return [getters[vr]() for vr in vrs]
        except Exception as exc:
            self._fail(call, exc)
            return [missing] * len(vrs)

    def _set(self, call: str, kind: str, vrs: list[int], values: list[Any]) -> None:
        if not self._typed(call, kind, vrs):
            return  # a call naming a wrong variable changes nothing
        setters = self._setters
        try:
            if self._vector_input_place is not None:
                places = [self._vector_input_place[vr] for vr in vrs]
                if min(places, default=-1) >= 0:
                    self.set_inputs(places, values)
                    return
            for vr, value in zip(vrs, values):
                setters[vr](value)
        except Exception as exc:
            self._fail(call, exc)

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
        self.log(f"{self.instance_name}: {where} failed: {type(exc).__name__}: {exc}", self.ERROR)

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
        return {"variables": {name: get() for name, get in self._state_getters}, "internal": self.internal_state()}

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        setters = self._state_setters
        for name, value in state["variables"].items():
            setters[name](value)
        self.restore_internal_state(state["internal"])
