"""Runs shared by several test modules, computed once per session."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from orchestrator.maneuvers import thesis_maneuver
from orchestrator.master import run_cosimulation
from orchestrator.reference import simulate_reference
from orchestrator.results import RunResult
from orchestrator.rover import Rover
from orchestrator.system import SystemSpec


@functools.cache
def reference(name: str, n: int, output_interval: float = 0.05, rtol: float = 1e-8, atol: float = 1e-9) -> RunResult:
    rover = Rover.default(n)
    m = thesis_maneuver(name, rover)
    return simulate_reference(
        rover, m.inputs, initial_speed=m.initial_speed, stop_time=m.duration, output_interval=output_interval, rtol=rtol, atol=atol
    )


@functools.cache
def cosim(name: str, n: int, fmu_dir: Path, **options) -> RunResult:
    rover = Rover.default(n)
    m = thesis_maneuver(name, rover)
    system = SystemSpec(rover, initial_speed=m.initial_speed, fmu_dir=fmu_dir)
    return run_cosimulation(system, m.inputs, stop_time=m.duration, **options)


def relative_error(result: RunResult, ref: RunResult, name: str) -> float | None:
    """Largest deviation from the reference over the run, as a fraction of the
    reference's range; None when the signal stays at zero (range < 1e-6)."""
    span = float(np.ptp(ref[name]))
    if span < 1e-6:
        return None
    return float(np.abs(np.interp(ref.time, result.time, result[name]) - ref[name]).max() / span)
