"""A small direct FMI 2 driver for testing one FMU at a time."""

from __future__ import annotations

from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


class Driven:
    def __init__(self, path: Path, name: str = "unit", parameters: dict | None = None, unzipdir: str | None = None) -> None:
        self.md = read_model_description(str(path))
        self.unzipdir = unzipdir or extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir, modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.initialize(parameters or {})
        self.t = 0.0

    def initialize(self, parameters: dict) -> None:
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.set(**parameters)
        self.fmu.exitInitializationMode()
        self.t = 0.0

    def set(self, **values: float | str) -> None:
        ints = {k: v for k, v in values.items() if self.types[k] == "Integer"}
        strings = {k: v for k, v in values.items() if self.types[k] == "String"}
        reals = {k: v for k, v in values.items() if k not in ints and k not in strings}
        if strings:
            self.fmu.setString([self.vr[k] for k in strings], list(strings.values()))
        if reals:
            self.fmu.setReal([self.vr[k] for k in reals], list(reals.values()))
        if ints:
            self.fmu.setInteger([self.vr[k] for k in ints], [int(v) for v in ints.values()])

    def get(self, *names: str) -> list[float]:
        return self.fmu.getReal([self.vr[n] for n in names])

    def step(self, h: float) -> None:
        self.fmu.doStep(self.t, h)
        self.t += h

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.fmi2FreeInstance(self.fmu.component)
