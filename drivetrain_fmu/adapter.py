"""What the motor's and the battery's FMI 2.0 adapters (pythonfmu) share.

Both units are algebraic at a communication point (their outputs are functions of the inputs set
there) and integrate their energies over a step on those inputs, held: the left-point rule on
the values the master exchanged, the same in every unit, so that the energy balance closes.
"""

from __future__ import annotations

from typing import Any

from fmu_common.ports import Port
from fmu_common.slave import PortSlave


class AlgebraicUnit(PortSlave):
    """A unit whose non-energy outputs are functions of its inputs and parameters, with energies as its state."""

    energies: tuple[str, ...] = ()

    def __init__(self, **kwargs: Any) -> None:
        self._values: dict[str, Any] = {p.name: p.start for p in self.ports if p.causality != "output"}
        self._energy = dict.fromkeys(self.energies, 0.0)
        super().__init__(**kwargs)

    def setter(self, port: Port):
        if port.causality == "output":
            return None
        name = port.name

        def set_value(value: Any) -> None:
            self._values[name] = value
            self.changed(port)

        return set_value

    def changed(self, port: Port) -> None:
        """A parameter or an input was set."""

    def internal_state(self) -> dict[str, Any]:
        return {"energy": dict(self._energy)}

    def restore_internal_state(self, values: dict[str, Any]) -> None:
        self._energy = dict(values["energy"])


