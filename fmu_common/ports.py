"""Port tables: how a unit declares its FMI variables once, and SI unit symbols."""

from __future__ import annotations

from typing import NamedTuple


class Port(NamedTuple):
    name: str
    causality: str  # "input", "output" or "parameter"
    unit: str  # SI unit symbol, "1" for dimensionless
    description: str
    start: float | None = None
    depends_on: tuple[str, ...] = ()  # outputs: inputs with direct feedthrough
    variability: str = ""  # default: continuous for signals, tunable for parameters
    type: str = "Real"
    nominal: float | None = None  # a Real's typical magnitude: the scale a master's step control judges the input on


def inputs(ports: list[Port]) -> list[Port]:
    return [p for p in ports if p.causality == "input"]


def outputs(ports: list[Port]) -> list[Port]:
    return [p for p in ports if p.causality == "output"]


def parameters(ports: list[Port]) -> list[Port]:
    return [p for p in ports if p.causality == "parameter"]


def variability(port: Port) -> str:
    if port.variability:
        return port.variability
    return "tunable" if port.causality == "parameter" else "continuous"


# SI base-unit exponents of every unit symbol the ports use (FMI 2 BaseUnit attributes).
BASE_UNITS: dict[str, dict[str, int]] = {
    "1": {},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "s": {"s": 1},
    "1/s": {"s": -1},
    "Hz": {"s": -1},
    "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.s": {"kg": 1, "m": 1, "s": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "N/m2": {"kg": 1, "m": -1, "s": -2},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "N/m3": {"kg": 1, "m": -2, "s": -2},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "W": {"kg": 1, "m": 2, "s": -3},
    "J": {"kg": 1, "m": 2, "s": -2},
    "W.s/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
    "A": {"A": 1},
    "A.s": {"s": 1, "A": 1},
    "Ohm": {"kg": 1, "m": 2, "s": -3, "A": -2},
    "N.m/A": {"kg": 1, "m": 2, "s": -2, "A": -1},
}
