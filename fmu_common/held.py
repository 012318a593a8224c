"""Inputs and parameters held as a master sets them: what the rover's stateless-at-a-point units share.

:class:`HeldValues` is mixed in before the slave base (``class Unit(HeldValues, PortSlave)``): it
keeps every input and parameter of the port table in ``self._values`` from its start value on,
gives them their setters and getters, and calls :meth:`changed` after each set, where a unit drops
what it derived from the value (a law, a program, a cache).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from .ports import Port


class HeldValues:
    """``self._values``: every non-output variable of ``self.ports`` as last set (see the module's text)."""

    ports: list[Port] = []

    def __init__(self, **kwargs: Any) -> None:
        self._values: dict[str, Any] = {p.name: p.start for p in self.ports if p.causality != "output"}
        super().__init__(**kwargs)

    def held_getter(self, port: Port) -> Callable[[], Any]:
        name = port.name
        return lambda: self._values[name]

    def setter(self, port: Port) -> Callable[[Any], None] | None:
        if port.causality == "output":
            return None
        name = port.name

        def set_value(value: Any) -> None:
            self._values[name] = value
            self.changed(port)

        return set_value

    def changed(self, port: Port) -> None:
        """``port``, an input or a parameter, was just set."""
