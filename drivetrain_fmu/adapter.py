"""What the motor's and the battery's FMI 2.0 adapters (pythonfmu) share.

Both units are algebraic at a communication point (their outputs are functions of the inputs set
there) and integrate their energies over a step on those inputs, held: the left-point rule on
the values the master exchanged, the same in every unit, so that the energy balance closes.
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

from fmu_common.held import HeldValues
from fmu_common.ports import Port
from fmu_common.slave import PortSlave


class AlgebraicUnit(HeldValues, PortSlave):
    """A unit whose outputs other than its energies are functions of its inputs and parameters, with the
    energies as its state. Every output is one of ``vector_outputs`` (all of the port table's), so that a
    master's read of several is one evaluation of :meth:`outputs`."""

    energies: tuple[str, ...] = ()

    def __init__(self, **kwargs: Any) -> None:
        self._energy = dict.fromkeys(self.energies, 0.0)
        super().__init__(**kwargs)

    def outputs(self, asked: Collection[str]) -> dict[str, float]:
        """The outputs in ``asked`` but the energies, at the inputs set (it may give more)."""
        raise NotImplementedError

    def output_values(self, places: list[int] | tuple[int, ...]) -> tuple[float, ...]:
        names = self.vector_outputs
        values = {**self.outputs({names[i] for i in places}), **self._energy}
        return tuple(values.get(name, 0.0) for name in names)

    def getter(self, port: Port):
        if port.causality != "output":
            return self.held_getter(port)
        index = self.vector_outputs.index(port.name)
        return lambda: self.output_values((index,))[index]

    def internal_state(self) -> dict[str, Any]:
        return {"energy": dict(self._energy)}

    def restore_internal_state(self, values: dict[str, Any]) -> None:
        self._energy = dict(values["energy"])
